# Tests of the SocketCAN part of the can layer (can/socketcan.cmake).
airbrake_test(test_can_err SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_can_err.c
  LIBS airbrake_socketcan)
airbrake_test(test_can_transport SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_can_transport.c
  LIBS airbrake_can_transport)
set_tests_properties(test_can_err test_can_transport PROPERTIES TIMEOUT 60)

# socketcan.c against faked syscalls and libsocketcan (no CAN in this kernel).
set(_can_wraps socket ioctl setsockopt bind close recvmsg send if_nametoindex
    can_get_state can_get_bittiming can_do_restart)
list(TRANSFORM _can_wraps PREPEND "-Wl,--wrap=")
airbrake_test(test_socketcan_wrap SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_socketcan_wrap.c
  LIBS airbrake_socketcan)
target_link_options(test_socketcan_wrap PRIVATE ${_can_wraps})
set_tests_properties(test_socketcan_wrap PROPERTIES TIMEOUT 60)
