# Clean shutdown: SIGTERM while pedal frames flow; the node must exit 0,
# write its final statistics and a complete recording (check.py shutdown).
hil_start || exit 1
dump_start
play "$DATA/steady_short.log" &
PLAY_PID=$!
sleep 1.5
hil_stop
wait $PLAY_PID
dump_stop
