# rt layer tests: the cycle on a virtual clock, the real-time loop over the
# socketpair test transport, replay, and no heap after start.
airbrake_test(test_rt_cycle SOURCES test_rt_cycle.c LIBS airbrake_rt)
airbrake_test(test_rt_replay SOURCES test_rt_replay.c LIBS airbrake_rt)
airbrake_test(test_rt_loop SOURCES test_rt_loop.c LIBS airbrake_rt)
airbrake_test(test_rt_signals SOURCES test_rt_signals.c LIBS airbrake_rt)
airbrake_test(test_rt_monitor SOURCES test_rt_monitor.c LIBS airbrake_rt)
airbrake_test(test_rt_record SOURCES test_rt_record.c LIBS airbrake_rt)
airbrake_test(test_rt_fault SOURCES test_rt_fault.c LIBS airbrake_rt)
# the vehicle layer, XBR/EBS and the ABS plant in the cycle, with dbc/airbrake_ecu.dbc + .map
airbrake_test(test_rt_vehicle SOURCES test_rt_vehicle.c LIBS airbrake_rt airbrake_abs_ref)
target_compile_definitions(test_rt_vehicle PRIVATE _GNU_SOURCE AB_SRC_DIR="${PROJECT_SOURCE_DIR}")
set_tests_properties(test_rt_vehicle PROPERTIES TIMEOUT 120)
set_tests_properties(test_rt_cycle test_rt_replay test_rt_loop test_rt_signals test_rt_monitor test_rt_record
                     test_rt_fault PROPERTIES TIMEOUT 60)

# Counts every malloc of the process, so it cannot run under ASan.
if(NOT AIRBRAKE_SANITIZE)
  airbrake_test(test_rt_noheap SOURCES test_rt_noheap.c LIBS airbrake_rt alloc_count)
  target_compile_definitions(test_rt_noheap PRIVATE AB_SRC_DIR="${PROJECT_SOURCE_DIR}")
  set_tests_properties(test_rt_noheap PROPERTIES TIMEOUT 60 LABELS no-sanitize)
endif()

# The commands: replay twice byte-identical, --expect pass/fail with exit
# status, and hil's error when the interface cannot be opened.
add_test(NAME cli_rt COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_rt.sh $<TARGET_FILE:airbrake>)
set_tests_properties(cli_rt PROPERTIES TIMEOUT 60)
foreach(t test_rt_cycle test_rt_replay test_rt_loop test_rt_signals test_rt_monitor test_rt_record test_rt_fault)
  target_compile_definitions(${t} PRIVATE _GNU_SOURCE)
endforeach()
