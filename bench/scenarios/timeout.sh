# Input timeout: pedal frames at 60 % stop mid-application (data/timeout_a.log
# ends), 1 s without frames, then they come back (data/timeout_b.log).
# The node runs with --input-timeout-ms 100 and the default fail-safe (release).
hil_start --input-timeout-ms 100 || exit 1
dump_start
play "$DATA/timeout_a.log"
mark frames_stopped
sleep 1
mark frames_back
play "$DATA/timeout_b.log"
sleep 0.3
dump_stop
hil_stop
