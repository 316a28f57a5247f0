# candump log files (candump -L / canplayer format): reader and allocation-free writer.
add_library(airbrake_canlog STATIC ${CMAKE_CURRENT_LIST_DIR}/canlog.c)
target_include_directories(airbrake_canlog PUBLIC ${CMAKE_CURRENT_LIST_DIR})
