# A full brake application and release from a pedal log (data/apply.log,
# pedal_logs.sh): the node's pressures against the offline
# model of the same pedal (check.py apply).
# --input-timeout-ms 500: canplayer under emulation delivers pedal frames up to
# tens of ms late; the fail-safe is the timeout scenario's subject, not this one's.
hil_start --input-timeout-ms 500 || exit 1
dump_start
sleep 0.3
play "$DATA/apply.log"
sleep 0.7  # past the 500 ms input timeout: the node times out once after the log (check.py expects it)
dump_stop
hil_stop
