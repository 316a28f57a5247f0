# Timed fault scenario file (issue 12): `hil --scenario FILE` with an 80 %
# pedal (data/faultcmd.log, 6 s from ~0.5 s node time): at 2.5 s of model
# time the front circuit fails (loss: a severed delivery line), at 4.0 s the
# port-21 sensor sticks. check.py, through the DBC: HIL_FaultStatus shows
# each fault switching on at its time (bit 0 loss, bit 4 stuck), HIL_Status
# counts 1 then 2 faults, the front chambers empty while the rear keeps
# braking, and after the pedal's release (the input timeout after the log)
# the rear chambers empty while FBVDeliveryPress21 holds its value.
cat > "$D/faults.scn" <<'SCN'
# the bench's fault scenario: model time since the node started
2.5 s  loss front
4.0 s  sensor p21 stuck
SCN
hil_start --input-timeout-ms 500 --scenario "$D/faults.scn" || exit 1
dump_start
play "$DATA/faultcmd.log" &
PLAY_PID=$!
wait $PLAY_PID
note canplayer $?
sleep 1.5  # the 500 ms input timeout after the log, then the rear chambers empty
dump_stop
hil_stop
