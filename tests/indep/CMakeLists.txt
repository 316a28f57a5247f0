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
  # every generated file read by `airbrake compare`; nothing hidden = noise
  add_test(NAME indep_cases_compare COMMAND ${AIRBRAKE_PY3} ${CMAKE_CURRENT_SOURCE_DIR}/check_cases.py --quick
           --binary $<TARGET_FILE:airbrake>)
  set_tests_properties(indep_selfcheck indep_vs_airbrake indep_cases_compare PROPERTIES LABELS "indep;no-sanitize")
endif()
