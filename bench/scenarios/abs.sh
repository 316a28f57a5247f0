# ECU in the loop (issue 14): an "ABS ECU" (bin/abs-ecu, the reference client
# bench/abs_ref.h on the bus) reads the node's wheel speeds (HIL_WheelSpeeds,
# 10 ms) and drives HIL_AbsCmd, with dbc/airbrake_ecu.dbc, on mu = 0.2
# (profiles/snow_mu02.ini) from 60 km/h under a full pedal (data/abs.log).
# The same run without the client is `airbrake replay` of data/abs.log on the
# host with the same arguments (check.py check_abs): the wheels lock there.
hil_start --dbc "$DATA/airbrake_ecu.dbc" --map "$DATA/airbrake_ecu.map" --vehicle "$DATA/snow_mu02.ini" --speed 60 \
  --input-timeout-ms 500 || exit 1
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
