# ECU in the loop (issue 14): an "ACC ECU" (data/xbr.log, xbr.py) sends XBR
# -3 m/s^2 every 20 ms to the node as the brakes, from 80 km/h, with
# dbc/airbrake_ecu.dbc: 3 s valid, 1 s with a wrong checksum in every frame,
# 1.5 s valid again, then nothing (the XBR timeout, --xbr-timeout-ms 500: under
# emulation canplayer's frames come with gaps of up to ~370 ms, as the pedal's).
hil_start --dbc "$DATA/airbrake_ecu.dbc" --map "$DATA/airbrake_ecu.map" --speed 80 --xbr-timeout-ms 500 \
  --input-timeout-ms 500 || exit 1
dump_start
play "$DATA/xbr.log"
mark xbr_stopped
sleep 1
dump_stop
hil_stop
