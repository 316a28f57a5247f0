#!/usr/bin/env bash
# The bench's pedal logs, for canplayer: HIL_PedalCmd every 10 ms (its
# GenMsgCycleTime) from t0 = 1700000000 s, made by `airbrake pedal` with the
# --pedal grammar of `airbrake response|sim` through the built-in DBC and map
# (rolling counter, checksum). A profile level L at frame k is the profile at
# t = k * 10 ms; "ramp:at=0.49,..." starts rising after the frame at 0.49 s.
# Two-step shapes are csv: profiles in profiles/. The monitor scenario's frozen
# counter is a fault on top of a pedal log (freeze_counter.py).
#   bash bench/pedal_logs.sh AIRBRAKE DIR     -> DIR/NAME.log (names: scenarios/*.sh)
# tests/dbc/pedal_vs_bench.py checks every frame against what the scenarios need.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ab=$1
dir=$2
mkdir -p "$dir"
pedal() {  # pedal NAME SPEC DURATION_S
  local msg
  msg=$("$ab" pedal --pedal "$2" --duration "$3" --out "$dir/$1.log" 2>&1) || { echo "pedal_logs: $1: $msg" >&2; exit 1; }
}
pedal apply ramp:at=0.49,time=0.2,level=100,hold=2,release=0.3 4.5      # full application and release
pedal timeout_a ramp:at=0.29,time=0.2,level=60 2.0                       # 60 %; the frames stop
pedal timeout_b "csv:$here/profiles/timeout_b.csv" 2.3                   # and return: 60 %, released
pedal steady ramp:at=0.29,time=0.2,level=50 9.0                          # badtraffic's 50 % hold
pedal steady_short step:at=0,level=50 3.0                                # shutdown, kill9
pedal replay "csv:$here/profiles/replay.csv" 4.2                         # a partial application: 40 %, 80 %
pedal stuck ramp:at=0.29,time=0.2,level=80,hold=2.3,release=0.3 3.4      # monitor: 80 %, ...
python3 "$here/freeze_counter.py" "$dir/stuck.log" 0.8 1.8               # ... its counter frozen 0.8-1.8 s
pedal faultcmd ramp:at=0.29,time=0.2,level=80 6.0                       # faultcmd: 80 %, loss front on/off
pedal stall ramp:at=0.29,time=0.2,level=60 3.0                           # 60 %, SIGSTOP of the node
pedal abs ramp:at=0.29,time=0.2,level=100 13.2                           # abs: a full stop from 60 km/h on mu 0.2
