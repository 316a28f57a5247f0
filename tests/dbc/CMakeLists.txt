# dbc layer tests (and the candump log tests of can/canlog).
airbrake_test(test_dbc_parse SOURCES test_dbc_parse.c LIBS airbrake_dbc)
airbrake_test(test_dbc_codec SOURCES test_dbc_codec.c LIBS airbrake_dbc)
airbrake_test(test_airbrake_dbc SOURCES test_airbrake_dbc.c LIBS airbrake_dbc)
airbrake_test(test_dbc_map SOURCES test_dbc_map.c LIBS airbrake_dbc)

# Cross-check against canmatrix (independent implementation): our emitter
# prints encodings/decodings, the script compares with canmatrix byte for byte.
add_executable(xcheck_emit xcheck_emit.c)
target_link_libraries(xcheck_emit PRIVATE airbrake_dbc)
add_test(NAME dbc_xcheck_canmatrix
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/xcheck_canmatrix.py $<TARGET_FILE:xcheck_emit>)
