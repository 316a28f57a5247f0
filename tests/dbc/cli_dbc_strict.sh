#!/usr/bin/env bash
# airbrake dbc show/decode: a file with a bad line loads with a located
# warning (exit 0); --strict makes the warning an error (exit 2).
set -euo pipefail
airbrake=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
printf 'BO_ 1 A: 8 X\n SG_ S : 0|8@1+ (1,0) [0|0] "" X\n SG_ T : 8|8@1+ (1,0 [0|0] "" X\nBO_ 2 B: 8 X\n' >"$tmp/w.dbc"
"$airbrake" dbc show "$tmp/w.dbc" >"$tmp/out"
grep -q "w.dbc: 2 messages, 1 signals" "$tmp/out" || { cat "$tmp/out"; exit 1; }
grep -q "warning: .*w.dbc:3:22: expected ')' after offset, found '\['; signal skipped" "$tmp/out" || { cat "$tmp/out"; exit 1; }
set +e
"$airbrake" dbc show "$tmp/w.dbc" --strict >/dev/null 2>"$tmp/err"
rc=$?
set -e
[ "$rc" = 2 ] || { echo "--strict: exit $rc, want 2"; exit 1; }
grep -q "w.dbc:3:22: expected ')' after offset, found '\[' (--strict: warnings are errors)" "$tmp/err" || { cat "$tmp/err"; exit 1; }
printf '(1.000000) can0 001#0102030405060708\n' >"$tmp/l.log"
"$airbrake" dbc decode "$tmp/w.dbc" "$tmp/l.log" >"$tmp/csv" 2>"$tmp/err2"
grep -q "^1.000000,can0,0x001,A,1$" "$tmp/csv" || { cat "$tmp/csv"; exit 1; }
grep -q "warning: .*w.dbc:3:22" "$tmp/err2" || { cat "$tmp/err2"; exit 1; }
set +e
"$airbrake" dbc decode "$tmp/w.dbc" "$tmp/l.log" --strict >/dev/null 2>&1
rc=$?
set -e
[ "$rc" = 2 ] || { echo "decode --strict: exit $rc, want 2"; exit 1; }
echo "cli_dbc_strict: ok"
