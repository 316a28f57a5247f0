# ECU in the loop (issue 14): an "ABS ECU" (bin/abs-ecu, the reference client
# tools/abs_ref.h on the bus) reads the node's wheel speeds (HIL_WheelSpeeds,
# 10 ms) and drives HIL_AbsCmd, with dbc/airbrake_ecu.dbc, on mu = 0.2
# (profiles/snow_mu02.ini) from 60 km/h under a full pedal (data/abs.log);
# first the same run without the client (in plain/: the wheels lock), then
# with it. The host compares the two through the DBC (check.py check_abs).
ARGS="--dbc $DATA/airbrake_ecu.dbc --map $DATA/airbrake_ecu.map --vehicle $DATA/snow_mu02.ini --speed 60 --input-timeout-ms 500"
D0=$D
D=$D0/plain
mkdir -p "$D"
: > "$D/marks"; : > "$D/rc"
# shellcheck disable=SC2086  # ARGS is split on purpose (paths without spaces)
hil_start $ARGS || exit 1
play "$DATA/abs.log"
hil_stop
D=$D0
# shellcheck disable=SC2086
hil_start $ARGS || exit 1
$RT "$BIN/abs-ecu" --iface "$IFACE" --dbc "$DATA/airbrake_ecu.dbc" 2> "$D/abs-ecu.err" &
ECU_PID=$!
sleep 0.2
mark ecu_started
play "$DATA/abs.log"
mark ecu_sigterm
kill -TERM $ECU_PID
wait $ECU_PID
note abs-ecu $?
hil_stop
