# tests of the diag layer (diag/): measurements, diagnose, the effects guide's examples
airbrake_test(test_measure SOURCES test_measure.c LIBS airbrake_diag)
airbrake_test(test_diagnose SOURCES test_diagnose.c LIBS airbrake_diag)
# the hidden-effect matrix: every registry effect, both vehicles.  The
# physical mode's run takes ~16 min here (its delivery lines make a
# simulation ~30x dearer): label `long`, outside tools/test.sh and CI
add_test(NAME test_diagnose_matrix COMMAND test_diagnose matrix thesis)
add_test(NAME test_diagnose_matrix_physical COMMAND test_diagnose matrix physical)
set_tests_properties(test_diagnose_matrix PROPERTIES LABELS no-sanitize)
set_tests_properties(test_diagnose_matrix_physical PROPERTIES LABELS "no-sanitize;long" TIMEOUT 3600)
# the guide's example effects, built from docs/effects.md itself
include(${CMAKE_CURRENT_SOURCE_DIR}/guide_extract.cmake)
guide_extract(${PROJECT_SOURCE_DIR}/docs/effects.md ${CMAKE_CURRENT_BINARY_DIR}/guide _guide_effects)
airbrake_test(test_effect_guide SOURCES test_effect_guide.c ${_guide_effects} LIBS airbrake_diag)
# four physical-mode diagnoses: minutes in the plain build, too slow for CI under ASan
set_tests_properties(test_effect_guide PROPERTIES LABELS no-sanitize)

# diagnose on measurements made by the independent implementation
# (tests/indep, Python with numpy/scipy): active where tests/indep/cases.py exists
if(EXISTS ${PROJECT_SOURCE_DIR}/tests/indep/cases.py)
  # CI: every kind of case once (--quick): verdicts, named effects and the
  # interval coverage gated (sandwich intervals: 6 of 8 true values inside,
  # binomial P = 0.057 >= 1 %; README).  The whole matrix (91 cases, `long`)
  # gates the same.
  add_test(NAME test_diagnose_indep COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_diagnose_indep.py
           --cases ${PROJECT_SOURCE_DIR}/tests/indep/cases.py --binary $<TARGET_FILE:airbrake> --quick)
  add_test(NAME test_diagnose_indep_full COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_diagnose_indep.py
           --cases ${PROJECT_SOURCE_DIR}/tests/indep/cases.py --binary $<TARGET_FILE:airbrake>)
  # issue 15's check: a sensor lag, a sensor offset and a channel skew hidden
  # one at a time by the independent implementation, both vehicles, physical
  # mode: the measurement-chain effect named on exactly its channels, verdict
  # explained (RMSE at the noise, white), and the intervals gated as the others
  # (README: 5 of 6 inside since the final estimate runs at 0.25 ms)
  add_test(NAME test_diagnose_indep_chain COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test_diagnose_indep.py
           --cases ${PROJECT_SOURCE_DIR}/tests/indep/cases.py --binary $<TARGET_FILE:airbrake>
           --ids phys_serial_sensor_lag,phys_prototype_sensor_lag,phys_serial_sensor_offset_f,phys_prototype_sensor_offset_f,phys_serial_channel_skew,phys_prototype_channel_skew)
  set_tests_properties(test_diagnose_indep PROPERTIES LABELS "indep;no-sanitize" TIMEOUT 1200)
  set_tests_properties(test_diagnose_indep_chain PROPERTIES LABELS "indep;no-sanitize" TIMEOUT 1200)
  set_tests_properties(test_diagnose_indep_full PROPERTIES LABELS "indep;no-sanitize;long" TIMEOUT 3600)
endif()

# the pedal in a candump log (airbrake pedal + replay, pressures 40 ms late)
# is diagnose's pedal channel: t0 from it, the common delay identified
add_test(NAME diagnose_canlog_pedal COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/diagnose_canlog_pedal.py
         --binary $<TARGET_FILE:airbrake>)
set_tests_properties(diagnose_canlog_pedal PROPERTIES LABELS no-sanitize)

# the one table of model outputs (model/outputs.h) and its views: rt quantities, measurement channels
airbrake_test(test_outputs SOURCES test_outputs.c LIBS airbrake_diag)
