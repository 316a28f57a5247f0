# Benchmarks: print figures, not run by ctest.
add_executable(bench_model bench_model.c)
target_link_libraries(bench_model PRIVATE airbrake_model)
set_target_properties(bench_model PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

add_executable(bench_rt bench_rt.c)
target_link_libraries(bench_rt PRIVATE airbrake_rt)
set_target_properties(bench_rt PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(bench_diagnose bench_diagnose.c)
target_link_libraries(bench_diagnose PRIVATE airbrake_diag)
set_target_properties(bench_diagnose PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
add_executable(bench_dbc bench_dbc.c)
target_link_libraries(bench_dbc PRIVATE airbrake_dbc)
set_target_properties(bench_dbc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
