# Tests of the SocketCAN part of the can layer (can/socketcan.cmake).
airbrake_test(test_can_err SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_can_err.c
  LIBS airbrake_socketcan)
airbrake_test(test_can_transport SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_can_transport.c
  LIBS airbrake_can_transport)
set_tests_properties(test_can_err test_can_transport PROPERTIES TIMEOUT 60)
