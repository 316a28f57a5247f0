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

# No heap in the receive/send paths: counts every malloc of the process, so it
# cannot run under ASan (which replaces malloc itself).
if(NOT AIRBRAKE_SANITIZE)
  airbrake_test(test_can_noheap SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_can_noheap.c
    LIBS airbrake_can_transport alloc_count)
  set_tests_properties(test_can_noheap PROPERTIES TIMEOUT 60 LABELS no-sanitize)
endif()

# canerr-inject command line: usage and argument errors (exit status checked
# through sh, since PASS_REGULAR_EXPRESSION alone ignores it). Sending needs a
# kernel with CAN and is left to the vcan bench.
function(canerr_cli name args regex)
  add_test(NAME ${name}
    COMMAND sh -c "\"$0\" ${args} 2>&1; echo \"rc=$?\"" $<TARGET_FILE:canerr-inject>)
  set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}" TIMEOUT 30)
endfunction()
canerr_cli(canerr_inject_help "-h" "Usage: canerr-inject \\[options\\] <ifname> <kind>.*rc=0")
canerr_cli(canerr_inject_list "-l" "^bus-off\npassive\nwarning\nactive\nrestarted\nlostarb\nprot\ntrx\nack\ntx-timeout\nrx-overflow\nrc=0")
canerr_cli(canerr_inject_no_args "" "need an interface and at least one kind.*rc=2")
canerr_cli(canerr_inject_bad_count "-n 0 vcan0 bus-off" "bad count '-n 0': expected an integer 1..1000000\nrc=2")
canerr_cli(canerr_inject_bad_gap "-g 5x vcan0 bus-off" "bad gap '-g 5x': expected milliseconds 0..60000\nrc=2")
canerr_cli(canerr_inject_bad_bit "-a 256 vcan0 lostarb" "bad bit number '-a 256': expected 0..255\nrc=2")
canerr_cli(canerr_inject_bad_kind "vcan0 bus-off busoff" "unknown kind 'busoff' \\(argument 3\\); valid: bus-off passive .*rx-overflow\nrc=2")
canerr_cli(canerr_inject_no_iface "nosuchcan9 bus-off" "canerr-inject: nosuchcan9: no such network interface \\(if_nametoindex\\)\nrc=1")

# abs-ecu (the bench's ABS ECU, tools/abs_ecu.c) command line and database
# errors; its loop on a real bus is the vcan bench's abs scenario.
function(abs_ecu_cli name args regex)
  add_test(NAME ${name}
    COMMAND sh -c "\"$0\" ${args} 2>&1; echo \"rc=$?\"" $<TARGET_FILE:abs-ecu>)
  set_tests_properties(${name} PROPERTIES PASS_REGULAR_EXPRESSION "${regex}" TIMEOUT 30)
endfunction()
set(ecu_dbc ${PROJECT_SOURCE_DIR}/dbc/airbrake_ecu.dbc)
abs_ecu_cli(abs_ecu_help "-h" "usage: abs-ecu --iface IFACE --dbc FILE.*rc=0")
abs_ecu_cli(abs_ecu_no_args "" "--iface and --dbc are required.*rc=2")
abs_ecu_cli(abs_ecu_bad_duration "--iface vcan0 --dbc ${ecu_dbc} --duration 0" "--duration '0': expected seconds, 0 < S <= 1e6\nrc=2")
abs_ecu_cli(abs_ecu_no_message "--iface vcan0 --dbc ${ecu_dbc} --cmd NoSuchMsg" "no message NoSuchMsg\nrc=2")
abs_ecu_cli(abs_ecu_no_wheels "--iface vcan0 --dbc ${ecu_dbc} --speeds HIL_Vehicle" "message HIL_Vehicle has no signal ending in FL\nrc=2")
abs_ecu_cli(abs_ecu_default_dbc "--iface vcan0 --dbc ${PROJECT_SOURCE_DIR}/dbc/airbrake.dbc" "airbrake.dbc: no message HIL_WheelSpeeds\nrc=2")

# On a real vcan (qemu bench): the same socketcan.c without fakes. Exits 77
# (ctest: Skipped, not Passed) where the kernel has no CAN or vcan0 is absent.
airbrake_test(test_socketcan_vcan SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_socketcan_vcan.c
  LIBS airbrake_socketcan)
set_tests_properties(test_socketcan_vcan PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 60 LABELS vcan)
