# Clean shutdown: SIGTERM while pedal frames flow; the node must exit 0,
# write its final statistics and a complete recording (check.py shutdown).
# --input-timeout-ms 500: canplayer under emulation delivers pedal frames up to
# tens of ms late; the fail-safe is the timeout scenario's subject, not this one's.
hil_start --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/steady_short.log" &
PLAY_PID=$!
sleep 1.5
hil_stop
wait $PLAY_PID
dump_stop
