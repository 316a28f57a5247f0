# Replay: a partial application (data/replay.log) played by canplayer; the
# host replays the same log with `airbrake replay` and compares (check.py replay).
hil_start || exit 1
dump_start
play "$DATA/replay.log"
sleep 0.3
dump_stop
hil_stop
