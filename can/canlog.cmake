# CAN log files behind one interface: candump -L (canlog.c; the allocation-free
# writer the real-time loop records with), Vector ASC and python-can CSV
# (canlog_fmt.c).
add_library(airbrake_canlog STATIC ${CMAKE_CURRENT_LIST_DIR}/canlog.c ${CMAKE_CURRENT_LIST_DIR}/canlog_fmt.c)
target_include_directories(airbrake_canlog PUBLIC ${CMAKE_CURRENT_LIST_DIR})
