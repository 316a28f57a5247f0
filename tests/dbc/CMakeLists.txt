# dbc layer tests (and the candump log tests of can/canlog).
airbrake_test(test_dbc_parse SOURCES test_dbc_parse.c LIBS airbrake_dbc)
