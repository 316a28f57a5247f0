# A 0.5 s SIGSTOP of the node while a 60 % pedal is applied (data/stall.log).
# The node runs with --max-catchup-ms 1000 (the whole stall is caught up) and
# --watchdog-periods 100. check.py: the late cycle is counted (overruns,
# missed periods = Status_OverrunCount), Status_LateCycle and Status_Watchdog
# are in a status frame after it, the first frames after it carry J1939
# "error" values, no model time is dropped.
hil_start --input-timeout-ms 1000 --max-catchup-ms 1000 --watchdog-periods 100 || exit 1
dump_start
play "$DATA/stall.log" &
PLAY_PID=$!
sleep 1
mark sigstop
kill -STOP $HIL_PID
sleep 0.5
kill -CONT $HIL_PID
mark sigcont
wait $PLAY_PID
note canplayer $?
sleep 1.2  # past the 1 s input timeout after the log
dump_stop
hil_stop
