# The independent implementation (Python, Debian's python3-numpy/-scipy):
# active once tests/CMakeLists.txt lists `indep` among its folders.
find_program(AIRBRAKE_PY3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(AIRBRAKE_PY3)
  # the 14 thesis response times within 10 ms, choked flows, hard-stop times
  add_test(NAME indep_selfcheck COMMAND ${AIRBRAKE_PY3} ${CMAKE_CURRENT_SOURCE_DIR}/brake.py --selfcheck)
  # our thesis mode against the independent one: every channel within 5 mbar
  # (measured: 2.4 mbar at the 1 ms step, 1.2 mbar at 0.1 ms)
  add_test(NAME indep_vs_airbrake COMMAND ${AIRBRAKE_PY3} ${CMAKE_CURRENT_SOURCE_DIR}/brake.py --compare-binary
           --binary $<TARGET_FILE:airbrake> --max-mbar 5)
  # our physical mode (delivery lines, issue 10) against the independent one, serial and
  # prototype, the standard application and a ramp-hold-release to rest, at --dt 0.1 ms:
  # every channel within 5 mbar, R13 times within 0.5 ms (measured: 3.4 mbar, 0.1 ms).
  # the independent reading: a lumped line keeps the valve's delivery chamber (relay.port_volume);
  # the binary dropped it until this comparison found it (143 mbar on P_r, R13 rear 11 ms)
  add_test(NAME indep_physical_vs_airbrake COMMAND ${AIRBRAKE_PY3} ${CMAKE_CURRENT_SOURCE_DIR}/physical.py
           --compare-binary --binary $<TARGET_FILE:airbrake> --max-mbar 5 --max-r13-ms 0.5)
  # every generated file read by `airbrake compare`; nothing hidden = noise
  add_test(NAME indep_cases_compare COMMAND ${AIRBRAKE_PY3} ${CMAKE_CURRENT_SOURCE_DIR}/check_cases.py --quick
           --binary $<TARGET_FILE:airbrake>)
  set_tests_properties(indep_selfcheck indep_vs_airbrake indep_physical_vs_airbrake indep_cases_compare PROPERTIES LABELS "indep;no-sanitize")
endif()
