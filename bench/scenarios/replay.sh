# Replay: a partial application (data/replay.log) played by canplayer; the
# host replays the same log with `airbrake replay` and compares (check.py replay).
# --input-timeout-ms 500: canplayer under emulation delivers pedal frames up to
# tens of ms late; the fail-safe is the timeout scenario's subject, not this one's.
hil_start --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/replay.log"
sleep 0.7  # past the 500 ms input timeout: the node times out once after the log (check.py expects it)
dump_stop
hil_stop
