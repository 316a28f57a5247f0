#!/usr/bin/env bash
# airbrake replay / hil from the command line: exit statuses and messages.
set -euo pipefail
ab=$1
d=$(mktemp -d)
trap 'rm -rf "$d"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

# a pedal log: full pedal from 0.1 s to 0.6 s, frames every 10 ms (checksum = sum of bytes 0..6)
python3 - "$d/pedal.log" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    for i in range(100):
        t = i * 0.01
        tr = 40000 if 0.1 <= t < 0.6 else 0
        b = [0, 0, tr & 255, tr >> 8, i & 15, 0, 0, 0]
        b[7] = sum(b[:7]) & 255
        f.write("(%010d.%06d) vcan0 0CFF10F9#%s\n" % (1000 + int(t), round((t % 1) * 1e6), "".join("%02X" % x for x in b)))
PY

"$ab" replay --in "$d/pedal.log" --out "$d/a.log" 2>/dev/null || fail "replay a"
"$ab" replay --in "$d/pedal.log" --out "$d/b.log" 2>/dev/null || fail "replay b"
cmp "$d/a.log" "$d/b.log" || fail "two replays differ"
[ "$(wc -l < "$d/a.log")" -gt 300 ] || fail "too few output frames"   # 1 s: 200 + 50 + 20 + 50 + 1 + 1
# send on change (rt/rt.h): the application and the release add HIL_Pressures1 frames between the 5 ms ones,
# at most the bucket (10) and its refill (4/s) over the 0.99 s; --cyclic-only sends the 5 ms ones alone (199)
"$ab" replay --in "$d/pedal.log" --out "$d/cy.log" --cyclic-only 2>/dev/null || fail "replay --cyclic-only"
n_oc=$(grep -c "0CFF2080#" "$d/a.log"); n_cy=$(grep -c "0CFF2080#" "$d/cy.log")
[ "$n_cy" -eq 199 ] && [ "$n_oc" -ge $((n_cy + 10)) ] && [ "$n_oc" -le $((n_cy + 14)) ] || fail "send on change: $n_oc frames, cyclic only $n_cy"
"$ab" replay --in "$d/pedal.log" --out "$d/s.log" --stats-json "$d/s.json" 2>/dev/null || fail "replay --stats-json"
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert s["rx_accepted"] == 100 and s["tx_frames"] > 300 and s["overruns"] == 0 and 10 <= s["tx_on_change"] <= 14, s' "$d/s.json" \
  || fail "stats JSON"

# identical golden: exit 0
"$ab" replay --in "$d/pedal.log" --out "$d/c.log" --expect "$d/a.log" > "$d/ok.txt" 2>/dev/null || fail "--expect identical"
grep -q "matches" "$d/ok.txt" || fail "no match line"

# a golden with one pressure changed: exit 1, first and largest deviation named
awk 'BEGIN{n=0} /0CFF2080#/{n++; if(n==50){sub(/#../,"#FF")}} {print}' "$d/a.log" > "$d/g.log"
set +e
"$ab" replay --in "$d/pedal.log" --out "$d/c.log" --expect "$d/g.log" > "$d/bad.txt" 2>/dev/null
rc=$?
set -e
[ $rc -eq 1 ] || fail "--expect deviation: exit $rc, expected 1"
grep -q "first:.*HIL_Pressures1.ChamberPressFront" "$d/bad.txt" || fail "first deviation not named: $(cat "$d/bad.txt")"
grep -q "largest:" "$d/bad.txt" || fail "largest deviation not named"
# the same within a tolerance of 10 kPa: exit 0
"$ab" replay --in "$d/pedal.log" --out "$d/c.log" --expect "$d/g.log" --tolerance ChamberPressFront=10 > /dev/null 2>&1 \
  || fail "--tolerance did not accept the deviation"

# bad usage: exit 2
set +e
"$ab" replay --in "$d/pedal.log" 2>/dev/null; [ $? -eq 2 ] || fail "missing --out"
"$ab" replay --in "$d/nope.log" --out "$d/x.log" 2>/dev/null; [ $? -eq 2 ] || fail "missing input"
"$ab" replay --in "$d/pedal.log" --out "$d/x.log" --expect "$d/a.log" --tolerance x=y 2>/dev/null; [ $? -eq 2 ] || fail "bad tolerance"
"$ab" hil 2>/dev/null; [ $? -eq 2 ] || fail "hil without --iface"
# hil on an interface that cannot be opened: exit 2 and the socket layer's message
msg=$("$ab" hil --iface nosuchcan7 --duration 0.1 2>&1); rc=$?
set -e
[ $rc -eq 2 ] || fail "hil on a missing interface: exit $rc"
echo "$msg" | grep -q "nosuchcan7: " || fail "hil error does not name the interface: $msg"

# ---- replay input validation: each an error with file:line, exit 2 ----
expect_err() {   # expect_err PATTERN CMD...: exit 2 within 10 s and PATTERN in stderr
  local pat=$1; shift
  set +e
  timeout 10 "$@" > /dev/null 2> "$d/err.txt"
  local rc=$?
  set -e
  [ $rc -eq 2 ] || fail "$* : exit $rc, expected 2 ($(cat "$d/err.txt"))"
  grep -q -- "$pat" "$d/err.txt" || fail "$* : message '$(cat "$d/err.txt")' lacks '$pat'"
}
# one stray frame 5000 s ahead in the middle: the next frame goes back in time
awk 'NR==50{print; sub(/^\(0000001000/,"(0000006000"); print; next} {print}' "$d/pedal.log" > "$d/stray.log"
expect_err "stray.log:52: timestamp .* earlier than that of line 51 .*--sort" "$ab" replay --in "$d/stray.log" --out "$d/x.log"
# sorted, the stray frame is a 5000 s gap
expect_err "stray.log:51: timestamp jumps 4999.500000 s after line 101: more than the limit of 60 s" "$ab" replay --in "$d/stray.log" --out "$d/x.log" --sort
# the pedal log in reverse order, sorted: the same output as in order
tac "$d/pedal.log" > "$d/rev.log"
"$ab" replay --in "$d/rev.log" --out "$d/r.log" --sort 2>/dev/null || fail "replay --sort"
cmp "$d/r.log" "$d/a.log" || fail "--sort of the reversed log differs from the log in order"
expect_err "rev.log:2: timestamp" "$ab" replay --in "$d/rev.log" --out "$d/x.log"
# a timestamp whose ns overflow int64 (>= 9.2e9 s)
{ head -3 "$d/pedal.log"; echo "(9300000000.000000) vcan0 0CFF10F9#0000000000000000"; } > "$d/big.log"
expect_err "big.log:4: timestamp 9300000000.000000 s: valid below 9000000000 s" "$ab" replay --in "$d/big.log" --out "$d/x.log"
# two interfaces: an error without --iface, the chosen one with it
{ cat "$d/pedal.log"; sed -n 3p "$d/pedal.log" | sed 's/ vcan0 / vcan1 /'; } > "$d/two.log"
expect_err "two.log:101: a frame of interface 'vcan1' after frames of 'vcan0' (line 1): choose one with --iface" \
  "$ab" replay --in "$d/two.log" --out "$d/x.log"
"$ab" replay --in "$d/two.log" --out "$d/i.log" --iface vcan0 2>/dev/null || fail "--iface vcan0"
cmp "$d/i.log" "$d/a.log" || fail "--iface vcan0 differs from the one-interface log"
expect_err "no frames of interface 'can9'" "$ab" replay --in "$d/two.log" --out "$d/x.log" --iface can9
# two frames 1 h apart: the output bound (60.7 MB: 324 frames/s of 52 bytes) is refused under a 10 MB limit before anything is written
{ sed -n 1p "$d/pedal.log"; sed -n 1p "$d/pedal.log" | sed 's/^(0000001000/(0000004600/'; } > "$d/hour.log"
expect_err "hour.log: 3600.000 s of frames (line 1 to 2) would write up to 60.7 MB: more than the limit of 10.0 MB" \
  "$ab" replay --in "$d/hour.log" --out "$d/x.log" --max-gap 4000 --max-out-mb 10
# files that never end are not read
expect_err "/dev/zero: not a regular file" "$ab" replay --in /dev/zero --out "$d/x.log"
expect_err "not a regular file" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --vehicle /dev/zero
expect_err "not a regular file" "$ab" response --pedal csv:/dev/zero
expect_err "/dev/zero: not a regular file" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --expect /dev/zero
# strict numbers: no hex, inf or nan where a decimal is meant
expect_err "expected a number" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --period-us 0x3E8
expect_err "expected a number" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --tail inf
expect_err "expected a number" "$ab" hil --iface vcan0 --prio 0x10
# --pedal-signal (renamed from --pedal, which is the offline commands' pedal profile)
expect_err "pedal-signal" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --pedal travel
"$ab" replay --in "$d/pedal.log" --out "$d/x.log" --pedal-signal force 2>/dev/null || fail "--pedal-signal force"

# --scenario: errors name file:line:column and what is valid; a good one runs, byte-identical twice
printf '# faults\n1 s leak frnt area=1mm2\n' > "$d/bad.scn"
expect_err "bad.scn:2:10: unknown circuit 'frnt' (valid: front, rear)" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --scenario "$d/bad.scn"
expect_err "bad.scn:2:10: unknown circuit" "$ab" hil --iface vcan0 --scenario "$d/bad.scn"
expect_err "/dev/zero: not a regular file" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --scenario /dev/zero
printf '1 s delay HIL_Pressures1 by=2s\n' > "$d/bad2.scn"
expect_err "bad2.scn:1: delay HIL_Pressures1 by 2 s: 419 frames in flight (every 5 ms, and on change); at most 256" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --scenario "$d/bad2.scn"
printf '1 s compressor fail\n' > "$d/bad3.scn"
expect_err "compressor: the model has no compressor to fail" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --scenario "$d/bad3.scn"
printf '0.2 s loss front\n0.3 s sensor p21 stuck\n0.4 s ramp leak rear area=0..1mm2 over 0.2 s\n0.4 s sensor rear noise=0.1bar seed=3\n0.4 s signal HIL_Strokes.PushRodStrokeRear drift=2/s\n0.5 s delay HIL_Pressures2 by=40ms\n0.5 s freeze_counter HIL_Status\n0.5 s stuck_closed relay\n' > "$d/ok.scn"
"$ab" replay --in "$d/pedal.log" --out "$d/s1.log" --scenario "$d/ok.scn" 2>/dev/null || fail "replay --scenario"
"$ab" replay --in "$d/pedal.log" --out "$d/s2.log" --scenario "$d/ok.scn" 2>/dev/null || fail "replay --scenario (2)"
cmp -s "$d/s1.log" "$d/s2.log" || fail "replay --scenario: two runs differ"

# ---- input monitor through replay: a frozen counter is a fault on the bus, not only in the stats ----
python3 - "$d/stuck.log" <<'PY'
import sys
with open(sys.argv[1], "w") as f:
    for i in range(100):
        t = i * 0.01
        tr = 32000  # 80 %
        c = i & 15 if t < 0.2 else 4   # frozen from 0.2 s on (the 20th frame has counter 4 too)
        b = [0, 0, tr & 255, tr >> 8, c, 0, 0, 0]
        b[7] = sum(b[:7]) & 255
        f.write("(%010d.%06d) vcan0 0CFF10F9#%s\n" % (1000 + int(t), round((t % 1) * 1e6), "".join("%02X" % x for x in b)))
PY
"$ab" replay --in "$d/stuck.log" --out "$d/stuck_out.log" --stats-json "$d/stuck.json" 2>/dev/null || fail "replay stuck"
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert s["rx_counter_repeated"] == 1 and s["rx_counter_stuck"] == 78 and s["rx_accepted"] == 21 and s["input_invalid_episodes"] == 1 and s["failsafe"], s' "$d/stuck.json" \
  || fail "stuck counter stats: $(cat "$d/stuck.json")"
"$ab" dbc decode "$(dirname "$0")/../../dbc/airbrake.dbc" "$d/stuck_out.log" --out "$d/stuck.csv" 2>/dev/null || fail "decode stuck"
python3 - "$d/stuck.csv" <<'PY' || fail "stuck counter on the bus"
import csv, sys
rows = [r for r in csv.DictReader(open(sys.argv[1])) if r["message"] == "HIL_Status"]
late = [r for r in rows if float(r["time_s"]) >= 1000.3]
assert late and all(r["HIL_Status.Status_FailSafe []"] == "1" and r["HIL_Status.Status_InputInvalid []"] == "1"
                    and int(r["HIL_Status.Status_InputErrors []"]) & 1 for r in late), late[:2]
p = [r for r in csv.DictReader(open(sys.argv[1])) if r["message"] == "HIL_Pressures1" and float(r["time_s"]) >= 1000.9]
# released, not braking at 80 % (which holds ~550 kPa): the delivery lines vent the chambers in
# about a second, so 0.7 s after the fail-safe the front is below 10 % of that and still falling
front = [float(r["HIL_Pressures1.ChamberPressFront [kPa]"]) for r in p]
assert p and front[-1] < 55 and front[-1] < front[0], p[-1]
PY
expect_err "bad-frames '0'" "$ab" replay --in "$d/stuck.log" --out "$d/x.log" --bad-frames 0
expect_err "rate-min-pct '101'" "$ab" replay --in "$d/stuck.log" --out "$d/x.log" --rate-min-pct 101
# --speed (rt/rt_vehicle.c): with the ECU database the vehicle layer is on the bus; the pedal log
# above (full pedal 0.1 .. 0.6 s) brakes it from 80 km/h
src=$(cd "$(dirname "$0")/../.." && pwd)
"$ab" replay --in "$d/pedal.log" --out "$d/v.log" --speed 80 --dbc "$src/dbc/airbrake_ecu.dbc" \
  --map "$src/dbc/airbrake_ecu.map" 2>/dev/null || fail "replay --speed 80"
"$ab" dbc decode "$src/dbc/airbrake_ecu.dbc" "$d/v.log" --out "$d/v.csv" 2>/dev/null || fail "decode --speed"
python3 - "$d/v.csv" <<'PY' || fail "vehicle speed on the bus"
import csv, sys
v = [(float(r["time_s"]), float(r["HIL_Vehicle.VehicleSpeed [km/h]"])) for r in csv.DictReader(open(sys.argv[1]))
     if r["message"] == "HIL_Vehicle"]
assert v and abs(v[0][1] - 80) < 0.1 and v[-1][1] < 75, (v[0], v[-1])
PY
expect_err "--speed '300'" "$ab" replay --in "$d/pedal.log" --out "$d/x.log" --speed 300
echo "cli_rt: ok"
