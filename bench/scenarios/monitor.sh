# Input monitor on the bus: an 80 % pedal whose rolling counter freezes for
# 1 s (data/stuck.log: frozen from 0.8 s to 1.8 s), then moves again; during
# the freeze 20 frames with the node's own HIL_Pressures1 ID from another
# sender (1638 kPa each). check.py: the node releases (fail-safe) and says so
# in HIL_Status (FailSafe, InputInvalid, InputErrors bit 0), flags the
# impostor (bit 5), counts both, and brakes again when the counter moves.
hil_start --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/stuck.log" &
PLAY_PID=$!
sleep 1.1
mark impostor_start
i=0
while [ $i -lt 20 ]; do cansend "$IFACE" 0CFF2080#FFFFFFFFFFFFFFFF; i=$((i + 1)); done
mark impostor_end
echo "impostor 20" > "$D/sent"
wait $PLAY_PID
note canplayer $?
sleep 0.7  # past the 500 ms input timeout after the log
dump_stop
hil_stop
