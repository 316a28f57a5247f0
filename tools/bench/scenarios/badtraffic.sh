# Bad traffic while a steady 50 % pedal log plays (data/steady.log, 6 s): each
# kind is sent a known number of times (the counts are written to 'sent' and
# checked against the node's statistics by check.py badtraffic).
hil_start || exit 1
dump_start
play "$DATA/steady.log" &
PLAY_PID=$!
sleep 1.5
sent() { echo "$1 $2" >> "$D/sent"; }
mark bad_start
# wrong DLC: HIL_PedalCmd with 4 bytes (its signals need 8)
i=0; while [ $i -lt 20 ]; do cansend "$IFACE" 0CFF10F9#0000D007; i=$((i + 1)); done; sent dlc 20
# unknown IDs, 11- and 29-bit
i=0; while [ $i -lt 15 ]; do cansend "$IFACE" 123#1122334455667788; cansend "$IFACE" 1ABCDEF0#00; i=$((i + 1)); done; sent unknown 30
# RTR frames with the pedal's ID
i=0; while [ $i -lt 10 ]; do cansend "$IFACE" 0CFF10F9#R; i=$((i + 1)); done; sent rtr 10
# out of range: PedalTravel raw 0xFFFF = 163.8 % (> 100), valid checksum (0xFF+0xFF = 0xFE)
i=0; while [ $i -lt 10 ]; do cansend "$IFACE" 0CFF10F9#0000FFFF000000FE; i=$((i + 1)); done; sent range 10
# bad checksum (travel 50 %, checksum off by one)
i=0; while [ $i -lt 10 ]; do cansend "$IFACE" 0CFF10F9#0000204E0000006F; i=$((i + 1)); done; sent checksum 10
# CAN FD frames (vcan0 has mtu 72), one with the pedal's ID
i=0; while [ $i -lt 10 ]; do cansend "$IFACE" 0CFF10F9##10000204E0000006F; cansend "$IFACE" 321##1112233445566778899AABBCCDDEEFF00; i=$((i + 1)); done; sent fd 20
# error frames, one of each kind canerr-inject knows
kinds="passive warning bus-off restarted active lostarb prot trx ack tx-timeout rx-overflow"
# shellcheck disable=SC2086
"$BIN/canerr-inject" -g 1 "$IFACE" $kinds > /dev/null && sent err 11
mark bad_end
sleep 0.5
# flood: cangen at full rate (-g 0) with one unknown ID, a fixed count
mark flood_start
cangen "$IFACE" -g 0 -I 555 -L 8 -D i -n 20000 -i 2> "$D/cangen.err"
note cangen $?
mark flood_end
sent flood 20000
wait $PLAY_PID
note canplayer $?
sleep 0.3
dump_stop
hil_stop
