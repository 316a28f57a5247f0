# libFuzzer targets (clang): built with -DAIRBRAKE_FUZZ=ON, run by tools/fuzz.sh.
foreach(t dbc canlog measure)
  add_executable(fuzz_${t} fuzz_${t}.c)
  target_compile_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
target_link_libraries(fuzz_dbc PRIVATE airbrake_dbc)
target_link_libraries(fuzz_canlog PRIVATE airbrake_canlog)
target_link_libraries(fuzz_measure PRIVATE airbrake_diag)
