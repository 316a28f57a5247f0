#!/bin/sh
# The bench's runner on the machine that has vcan0: the emulated one (busybox
# ash, started by the bench's /init) or the host itself when its kernel has
# vcan (bash, started by run.sh). POSIX sh only.
#   guest.sh BENCH_DIR OUT_DIR SCENARIO...
# BENCH_DIR holds bin/ (airbrake, canerr-inject, abs-ecu, test_socketcan_vcan),
# scenarios/NAME.sh and data/ (pedal logs made on the host by pedal_logs.sh).
# Each scenario runs in OUT_DIR/NAME/ and leaves there what it recorded:
#   hil.log     airbrake hil --record (every frame received ' R' and sent ' T')
#   bus.log     candump -L of vcan0 (everything on the bus, error frames too)
#   stats.json  airbrake hil --stats-json (written at exit)
#   hil.err     the node's stderr (start line, warnings, final statistics)
#   marks       'NAME INDEX UPTIME_S' lines: what the scenario did (see mark())
#   rc          'hil RC', other exit codes, 'wall START END' (uptime s)
# The host checks these (check.py); nothing is judged here.
set -u
BENCH=$1
OUT=$2
shift 2
BIN=$BENCH/bin
# shellcheck disable=SC2034  # used by the scenarios this file sources
DATA=$BENCH/data
AIRBRAKE=$BIN/airbrake
IFACE=${BENCH_IFACE:-vcan0}

# now: seconds since boot (busybox date has no %N; 10 ms resolution), for
# the wall time of scenarios only.
now() { cut -d' ' -f1 /proc/uptime; }
# mark NAME: a marker frame 7FE#<index> on the bus, so that the time of NAME
# is on the kernel's clock of the recordings (found there by check.py), and
# 'NAME INDEX' in marks. 0x7FE is not in the DBC: the node counts each marker
# it receives as an unknown ID, and check.py takes that into account.
MARK_N=0
mark() {
  MARK_N=$((MARK_N + 1))
  cansend "$IFACE" "$(printf '7FE#%02X' $MARK_N)"
  echo "$1 $MARK_N $(now)" >> "$D/marks"
}
note() { echo "$1 $2" >> "$D/rc"; }

# hil_start [ARGS...]: the node on $IFACE, recording; waits until it runs.
hil_start() {
  "$AIRBRAKE" hil --iface "$IFACE" --record "$D/hil.log" --stats-json "$D/stats.json" "$@" 2> "$D/hil.err" &
  HIL_PID=$!
  i=0
  while ! grep -q 'running on' "$D/hil.err" 2>/dev/null; do
    i=$((i + 1))
    if [ $i -gt 100 ] || ! kill -0 $HIL_PID 2>/dev/null; then
      echo "bench: airbrake hil did not start:"; cat "$D/hil.err"; return 1
    fi
    sleep 0.05
  done
  mark hil_running
}
# hil_stop: SIGTERM, wait, record the exit code.
hil_stop() {
  mark hil_sigterm
  kill -TERM $HIL_PID
  wait $HIL_PID
  rc=$?
  mark hil_exited
  note hil $rc
}
dump_start() {
  candump -L "$IFACE,0:0,#FFFFFFFF" > "$D/bus.log" 2> "$D/candump.err" &
  DUMP_PID=$!
  sleep 0.2
}
dump_stop() {
  sleep 0.1
  kill -INT $DUMP_PID 2>/dev/null
  wait $DUMP_PID 2>/dev/null
}
# play LOG: canplayer with the log's own timing (frames go out on $IFACE),
# SCHED_FIFO 70 (below the node's 80) when chrt is there, so that the pedal
# frames keep their schedule as well as the machine allows.
if command -v chrt > /dev/null 2>&1 && chrt -f 1 true 2> /dev/null; then RT="chrt -f 70"; else RT=""; fi
play() {
  $RT canplayer -I "$1" "vcan0=$IFACE" 2>> "$D/canplayer.err"
  note canplayer $?
}

echo "bench: $(uname -sr), $(nproc 2>/dev/null || echo '?') CPUs, iface $IFACE, canplayer ${RT:-SCHED_OTHER}"
failed=0
for s in "$@"; do
  D=$OUT/$s
  mkdir -p "$D"
  : > "$D/marks"; : > "$D/rc"; MARK_N=0
  f=$BENCH/scenarios/$s.sh
  if [ ! -f "$f" ]; then echo "bench: no scenario $f"; failed=1; continue; fi
  echo "=== BENCH-SCENARIO $s"
  t_start=$(now)
  # shellcheck disable=SC1090
  ( . "$f" ) > "$D/scenario.out" 2>&1
  rc=$?
  t_end=$(now)
  echo "scenario $rc" >> "$D/rc"
  echo "wall $t_start $t_end" >> "$D/rc"
  cat "$D/scenario.out"
  echo "=== BENCH-SCENARIO-END $s rc=$rc"
  [ $rc -eq 0 ] || failed=1
done
exit $failed
