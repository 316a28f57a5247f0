# SocketCAN part of the can layer: raw CAN sockets, error frames, link state
# (libsocketcan), the transport vtable the rt loop uses, and canerr-inject.
# Static libraries on purpose: the unit tests replace syscalls with the
# linker's --wrap, which only redirects references inside the linked objects.
find_library(SOCKETCAN_LIBRARY socketcan REQUIRED)
find_path(SOCKETCAN_INCLUDE_DIR libsocketcan.h REQUIRED)

add_library(airbrake_socketcan STATIC
  ${CMAKE_CURRENT_LIST_DIR}/socketcan.c
  ${CMAKE_CURRENT_LIST_DIR}/socketcan_err.c)
target_include_directories(airbrake_socketcan PUBLIC ${CMAKE_CURRENT_LIST_DIR})
target_include_directories(airbrake_socketcan PRIVATE ${SOCKETCAN_INCLUDE_DIR})
target_link_libraries(airbrake_socketcan PUBLIC ${SOCKETCAN_LIBRARY})

add_library(airbrake_can_transport STATIC ${CMAKE_CURRENT_LIST_DIR}/transport.c)
target_link_libraries(airbrake_can_transport PUBLIC airbrake_socketcan)

# canerr-inject: send error frames on a vcan interface (Debian 12's can-utils
# has no canerrsim). Lives in tools/ but is built here, so tools/CMakeLists.txt
# stays the lead's.
add_executable(canerr-inject ${PROJECT_SOURCE_DIR}/tools/canerr_inject.c)
target_link_libraries(canerr-inject PRIVATE airbrake_socketcan)
set_target_properties(canerr-inject PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# abs-ecu: the vcan bench's "ABS ECU" (the reference client bench/abs_ref.h on
# a real bus, issue 14). Lives in tools/ and is built here for the same reason.
add_executable(abs-ecu ${PROJECT_SOURCE_DIR}/tools/abs_ecu.c)
target_link_libraries(abs-ecu PRIVATE airbrake_socketcan airbrake_tools airbrake_dbc airbrake_abs_ref)
set_target_properties(abs-ecu PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
