# The project's real-vcan test (tests/can/test_socketcan_vcan.c) where vcan
# exists: 0 = passed; 77 (skipped) is a failure on this bench.
"$BIN/test_socketcan_vcan" > "$D/test.out" 2>&1
note test_socketcan_vcan $?
cat "$D/test.out"
