#!/usr/bin/env bash
# cli_stop — `airbrake stop` and `airbrake sim --speed` as a user drives them:
# figures, exit codes, and errors for bad input (vehicle layer, issue 14).
set -u
ab=$1
. "$(dirname "$0")/check.sh"
check stop-serial 0 'MFDD \[m/s2\] +5\.[0-9]+ +>= 5\.0 +pass' -- "$ab" stop
check stop-proto 0 'stopping distance \[m\] +[0-9.]+ +<= 36\.7 +pass' -- "$ab" stop --vehicle prototype
check stop-secondary 0 'MFDD \[m/s2\] +2\.[0-9]+ +>= 2\.2 +pass' -- "$ab" stop --fail-circuit rear
check stop-secondary-limit 0 '<= 33\.8 +pass' -- "$ab" stop --fail-circuit front
check stop-secondary-60 0 '<= 71\.6 +pass' -- "$ab" stop --fail-circuit front --speed 60
check stop-low-mu 0 'front left +[0-9.]+ +1\.000' -- "$ab" stop --surface snow --mu 0.2
check stop-abs 0 'reference ABS client' -- "$ab" stop --surface snow --mu 0.2 --abs
check stop-split 0 'road dry/snow' -- "$ab" stop --surface split
check stop-csv 0 'v_fl_kmh,slip_fl' -- "$ab" stop --csv -
check stop-bad-surface 2 "--surface 'mud' \(valid: dry, wet, snow, ice, split\)" -- "$ab" stop --surface mud
check stop-bad-circuit 2 "--fail-circuit 'both' \(valid: front, rear\)" -- "$ab" stop --fail-circuit both
check stop-bad-speed 2 "--speed 'x'" -- "$ab" stop --speed x
printf '[vehicle]\nbase = serial\nname = t\n[front_brake]\nradius = 2 m\n' > "$tmp/r.ini"
check stop-bad-file 2 'r.ini:5: \[front_brake\]: front_brake.radius: 2 is out of range' -- "$ab" stop --vehicle "$tmp/r.ini"
printf '[vehicle]\nbase = prototype\nname = p18\n[vehicle_dynamics]\nmass = 18 t\n' > "$tmp/u.ini"
check stop-bad-unit 2 'u.ini:5: \[vehicle_dynamics\]: vehicle_dynamics.mass' -- "$ab" stop --vehicle "$tmp/u.ini"
check sim-speed 0 'v_kmh,a_m_s2,s_m,N_front_kN' -- "$ab" sim --out - --speed 60 --duration 0.1
check sim-speed-bad 2 "--speed '-3'" -- "$ab" sim --out - --speed -3
check_done
