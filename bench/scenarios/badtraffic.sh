# Bad traffic while a steady 50 % pedal log plays (data/steady.log, 9 s):
# data/bad.log (made by run.sh, counts in data/bad.counts) has frames with a
# wrong DLC, unknown 11- and 29-bit IDs, RTR frames, out-of-range and
# bad-checksum pedal frames and CAN FD frames, 1 ms apart; canerr-inject sends
# one error frame of each kind; cangen floods at full rate. check.py compares
# each count with the node's statistics and the pressures with the model.
# --input-timeout-ms 500: canplayer under emulation delivers pedal frames up to
# tens of ms late; the fail-safe is the timeout scenario's subject, not this one's.
# --bad-frames 100000: this scenario checks that each bad frame is rejected and
# counted while the good ones keep braking; the monitor's fail-safe after bad
# frames in a row is the monitor scenario's subject.
hil_start --input-timeout-ms 500 --bad-frames 100000 || exit 1
dump_start
play "$DATA/steady.log" &
PLAY_PID=$!
sleep 1.5
cp "$DATA/bad.counts" "$D/sent"
mark bad_start
canplayer -I "$DATA/bad.log" "vcan0=$IFACE"
note canplayer_bad $?
kinds="passive warning bus-off restarted active lostarb prot trx ack tx-timeout rx-overflow"
# shellcheck disable=SC2086
"$BIN/canerr-inject" -g 1 "$IFACE" $kinds > /dev/null
note canerr_inject $?
echo "err 11" >> "$D/sent"
mark bad_end
sleep 0.5
# flood: cangen at full rate (-g 0), one unknown ID, a fixed count
mark flood_start
cangen "$IFACE" -g 0 -I 555 -L 8 -D i -n 20000 -i 2> "$D/cangen.err"
note cangen $?
mark flood_end
echo "flood 20000" >> "$D/sent"
wait $PLAY_PID
note canplayer $?
sleep 0.7  # past the 500 ms input timeout: the node times out once after the log (check.py expects it)
dump_stop
hil_stop
