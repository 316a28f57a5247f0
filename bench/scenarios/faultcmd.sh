# Runtime fault command (issue 12): an 80 % pedal (data/faultcmd.log, 6 s);
# 2.5 s in, the bench sends HIL_FaultCmd "loss of the front circuit on"
# (id 1, target 0, enable 1, counter 0), 1.5 s later "off" (enable 0,
# counter 1). check.py, through the DBC: the front chambers empty while the
# rear circuit keeps braking, HIL_FaultStatus acknowledges each command with
# the active set, HIL_Status counts the fault, and the front brakes again
# after the off.  1.2 s after the off, "block the front delivery line" (id 15,
# target 0, enable 1, value 0 = open 0; counter 2): acknowledged with bit 14;
# when the pedal times out after the log (the fail-safe releases) the rear
# chambers empty and the front ones keep their pressure.
hil_start --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/faultcmd.log" &
PLAY_PID=$!
sleep 2.5  # the rear circuit settled
mark loss_on
cansend "$IFACE" 18FF11F9#0110000000000011   # id 1 loss, target 0 front, enable 1; counter 0; sum 0x11
sleep 1.5
mark loss_off
cansend "$IFACE" 18FF11F9#0100000000010002   # enable 0; counter 1; sum 0x02
sleep 1.2  # the front brakes again
mark block_on
cansend "$IFACE" 18FF11F9#0F10000000020021   # id 15 restrict, target 0 front, enable 1, open 0; counter 2; sum 0x21
wait $PLAY_PID
note canplayer $?
sleep 1.2  # past the 500 ms input timeout after the log, and 0.7 s of release
dump_stop
hil_stop
