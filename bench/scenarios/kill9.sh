# kill -9 of the node while it records (data/steady_short.log at 50 %).
# check.py: every line of the record is whole and decodes (dbc decode),
# replay takes it, and every frame the node sent more than the loss bound
# (rt.h: --record-flush-ms 20 + 2 ms; 50 ms here) before the kill is in it.
hil_start --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/steady_short.log" &
PLAY_PID=$!
sleep 1.5
mark kill9
kill -KILL $HIL_PID
wait $HIL_PID
note hil_killed $?
wait $PLAY_PID
note canplayer $?
dump_stop
