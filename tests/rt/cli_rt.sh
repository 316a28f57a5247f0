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
[ "$(wc -l < "$d/a.log")" -gt 400 ] || fail "too few output frames"
"$ab" replay --in "$d/pedal.log" --out "$d/s.log" --stats-json "$d/s.json" 2>/dev/null || fail "replay --stats-json"
python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); assert s["rx_accepted"] == 100 and s["tx_frames"] > 400 and s["overruns"] == 0, s' "$d/s.json" \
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
echo "cli_rt: ok"
