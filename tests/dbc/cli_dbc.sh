#!/usr/bin/env bash
# airbrake dbc decode: the CSV for data/airbrake.log must equal the expected
# file, whose values were worked out by hand:
#   EBC1 byte 2 = 0x64 = 100 * 0.4 %          -> 40
#   HIL_Pressures1 0x6600 = 26112 * 0.025 kPa -> 652.8; 0x00C8 -> 5; 0x012C -> 7.5
#   HIL_Strokes DLC 3: front 0x07D0 = 2000 * 0.005 mm -> 10, rear not received -> empty
#   B 0xFA, 0x7D, 0x3F * 4 kPa                -> 1000, 500, 252
#   ID 123 unknown and the RTR frame are skipped and counted on stderr.
set -euo pipefail
airbrake=$1 src=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$src/tests/dbc/data/airbrake.log" --out "$tmp/o.csv" 2>"$tmp/err"
cat "$tmp/err"
diff -u "$src/tests/dbc/data/airbrake_decode.csv" "$tmp/o.csv"
grep -q "4 rows (one per decoded frame), 1 frames with IDs not in .* skipped (123), 1 RTR/error frames skipped" "$tmp/err"
grep -q "1 signal values absent" "$tmp/err"
# --j1939: B from source address 0x81 instead of 0x80 matches by PGN; data page 1 (19FEFA22) does not
printf '(1.000000) can0 18FEFA81#FA7D3F\n(1.000001) can0 19FEFA22#01\n' >"$tmp/pgn.log"
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/pgn.log" --j1939 --out "$tmp/pgn.csv" 2>"$tmp/err3"
grep -q "1 rows (one per decoded frame; 1 matched by J1939 PGN only), 1 frames with IDs not in .* skipped (19FEFA22)" "$tmp/err3" ||
  { cat "$tmp/err3"; exit 1; }
grep -q "^1.000000,can0,0x18FEFA81,B,.*,1000,500,252,,,$" "$tmp/pgn.csv" || { cat "$tmp/pgn.csv"; exit 1; }
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/pgn.log" >/dev/null 2>"$tmp/err4"
grep -q "0 rows" "$tmp/err4" || { cat "$tmp/err4"; exit 1; }
# bad input: a clean located error, exit status 2
printf '(1.00000) can0 123#\n' >"$tmp/bad.log"
set +e
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/bad.log" >/dev/null 2>"$tmp/err2"
rc=$?
set -e
[ "$rc" -eq 2 ] || { echo "expected exit 2, got $rc"; exit 1; }
grep -q "bad.log:1:4: expected exactly 6 decimals" "$tmp/err2" || { cat "$tmp/err2"; exit 1; }
# the same log as Vector ASC (written by can-utils' log2asc): the same rows
# apart from the time (ASC times count from its date line) and interface
log2asc -I "$src/tests/dbc/data/airbrake.log" -O "$tmp/a.asc" can0 vcan0 >/dev/null
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/a.asc" --out "$tmp/a.csv" 2>"$tmp/err5"
diff <(cut -d, -f3- "$src/tests/dbc/data/airbrake_decode.csv") <(cut -d, -f3- "$tmp/a.csv") ||
  { echo "ASC decode differs"; exit 1; }
grep -q "4 rows" "$tmp/err5" || { cat "$tmp/err5"; exit 1; }
# --format overrides the extension; an unknown format or a log without frames is an error, not 0 rows
cp "$tmp/a.asc" "$tmp/a.txt"
"$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/a.txt" --format asc --out "$tmp/b.csv" 2>/dev/null
cmp -s "$tmp/a.csv" "$tmp/b.csv" || { echo "--format asc differs"; exit 1; }
for f in a.txt; do
  set +e; "$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/$f" >/dev/null 2>"$tmp/err6"; rc=$?; set -e
  [ "$rc" -eq 2 ] && grep -q "unknown log format '.txt'" "$tmp/err6" || { echo "rc $rc"; cat "$tmp/err6"; exit 1; }
done
set +e; "$airbrake" dbc decode "$src/dbc/airbrake.dbc" "$tmp/a.asc" --format candump >/dev/null 2>"$tmp/err7"; rc=$?; set -e
[ "$rc" -eq 2 ] && grep -q "no candump -L frame in" "$tmp/err7" || { echo "rc $rc"; cat "$tmp/err7"; exit 1; }
echo "cli_dbc: decode CSV matches (candump and ASC), errors located"
