# perf/: micro-benchmarks of the layers (the model step, the rt cycle, DBC
# parsing, diagnose). Programs that print figures; not run by ctest.
# (The HIL test stand is bench/.)
add_executable(perf_model perf_model.c)
target_link_libraries(perf_model PRIVATE airbrake_model airbrake_rt)
target_compile_definitions(perf_model PRIVATE AB_SRC_DIR="${PROJECT_SOURCE_DIR}")
set_target_properties(perf_model PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(perf_rt perf_rt.c)
target_link_libraries(perf_rt PRIVATE airbrake_rt)
set_target_properties(perf_rt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(perf_diagnose perf_diagnose.c)
target_link_libraries(perf_diagnose PRIVATE airbrake_diag)
set_target_properties(perf_diagnose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(perf_dbc perf_dbc.c)
target_link_libraries(perf_dbc PRIVATE airbrake_dbc)
set_target_properties(perf_dbc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
