# dbc layer tests (and the candump log tests of can/canlog).
airbrake_test(test_dbc_parse SOURCES test_dbc_parse.c LIBS airbrake_dbc)
airbrake_test(test_dbc_codec SOURCES test_dbc_codec.c LIBS airbrake_dbc)
airbrake_test(test_airbrake_dbc SOURCES test_airbrake_dbc.c LIBS airbrake_dbc)
airbrake_test(test_dbc_map SOURCES test_dbc_map.c LIBS airbrake_dbc)
airbrake_test(test_j1939_xbr SOURCES test_j1939_xbr.c LIBS airbrake_dbc)

# Cross-check against canmatrix (independent implementation): our emitter
# prints encodings/decodings, the script compares with canmatrix byte for byte.
add_executable(xcheck_emit xcheck_emit.c)
target_link_libraries(xcheck_emit PRIVATE airbrake_dbc)
# Real-world file: the J1939 database Debian's python3-canmatrix ships.
set(_j1939_dbc /usr/lib/python3/dist-packages/canmatrix/j1939.dbc)
if(NOT EXISTS ${_j1939_dbc})
  message(FATAL_ERROR "${_j1939_dbc} missing: install python3-canmatrix (.ci/packages)")
endif()
add_test(NAME dbc_xcheck_canmatrix
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/xcheck_canmatrix.py $<TARGET_FILE:xcheck_emit>
                 --dbc ${PROJECT_SOURCE_DIR}/dbc/airbrake.dbc --dbc ${_j1939_dbc})

# candump logs: unit tests, and a comparison with can-utils' own tools.
airbrake_test(test_canlog SOURCES test_canlog.c LIBS airbrake_canlog)
add_executable(canlog_tool canlog_tool.c)
target_link_libraries(canlog_tool PRIVATE airbrake_canlog)
add_test(NAME canlog_vs_canutils
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/canlog_canutils.py $<TARGET_FILE:canlog_tool>
                 ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.log)

# The CLI: `airbrake dbc show` prints the bus load; `dbc decode` gives the expected CSV.
add_test(NAME cli_dbc_show COMMAND airbrake dbc show ${PROJECT_SOURCE_DIR}/dbc/airbrake.dbc)
set_tests_properties(cli_dbc_show PROPERTIES
  PASS_REGULAR_EXPRESSION "bus load at 500 kbit/s: 14\\.66 % \\(worst-case stuffing, Davis et al\\. 2007\\), 14\\.11 %")
add_test(NAME cli_dbc_decode COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_dbc.sh $<TARGET_FILE:airbrake> ${PROJECT_SOURCE_DIR})

# Fuzz targets of the DBC and candump log parsers (tools/fuzz.sh builds them).
if(AIRBRAKE_FUZZ)
  add_subdirectory(${PROJECT_SOURCE_DIR}/tests/fuzz ${PROJECT_BINARY_DIR}/tests/fuzz)
endif()

# Real-time contract: the codec and the log formatter never allocate.
airbrake_test(test_rt_noalloc SOURCES test_rt_noalloc.c LIBS airbrake_dbc airbrake_canlog)
target_link_options(test_rt_noalloc PRIVATE -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc)

# The constructs of field DBC files (issue 13), each in a generated file, loaded
# by our parser and by canmatrix: same layouts, same decoded frames.
add_test(NAME dbc_xcheck_constructs
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/xcheck_constructs.py $<TARGET_FILE:xcheck_emit>)

# --strict turns the warnings of such a file into an error (exit status 2).
add_test(NAME cli_dbc_strict COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_dbc_strict.sh $<TARGET_FILE:airbrake>)

# Log formats (candump -L, Vector ASC, python-can CSV) against python-can and
# can-utils' log2asc/asc2log on a generated log: the same frames, times, flags.
add_test(NAME canlog_formats_xcheck
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/canlog_formats_xcheck.py $<TARGET_FILE:canlog_tool>)

# airbrake pedal / drive (tools/cmd_pedal.c): the real-time sender through the
# test transport, and the bench's pedal logs (bench/pedal_logs.sh) frame by frame
# against what its scenarios need.
set(_pedal_libs airbrake_tools airbrake_rt airbrake_dbc airbrake_canlog)
if(NOT AIRBRAKE_SANITIZE)
  list(APPEND _pedal_libs alloc_count)
endif()
airbrake_test(test_pedal_drive SOURCES test_pedal_drive.c ${PROJECT_SOURCE_DIR}/tools/cmd_pedal.c LIBS ${_pedal_libs})
target_include_directories(test_pedal_drive PRIVATE ${PROJECT_SOURCE_DIR}/tools)
target_compile_definitions(test_pedal_drive PRIVATE _GNU_SOURCE $<$<NOT:$<BOOL:${AIRBRAKE_SANITIZE}>>:AIRBRAKE_ALLOC_COUNT>)
add_test(NAME pedal_vs_bench COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pedal_vs_bench.py $<TARGET_FILE:airbrake>
         ${PROJECT_SOURCE_DIR})
