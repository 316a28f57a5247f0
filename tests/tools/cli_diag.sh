#!/usr/bin/env bash
# cli_diag — `airbrake diagnose` and `airbrake fit` as a user drives them (the
# part of the command-line tests that diagnoses: its own ctest entry, so it
# runs beside cli_test on the other core): the error falling, verdicts,
# intervals, the printed commands pasted and run, JSON, the HTML report.
set -u
ab=$1
# "sanitized": the ASan+UBSan build, ~10x slower: the diagnoses that exercise
# no other code (nothing hidden; a constant channel) run in the plain build only
sanitized=${2:-}
. "$(dirname "$0")/check.sh"
"$ab" synth --effect line_volume:circuit=front,volume=0.5L --seed 4 --out "$tmp/m.csv" 2>/dev/null
# one run gives the text and the report (--report needs gnuplot, in .ci/packages)
"$ab" diagnose --measured "$tmp/m.csv" --report "$tmp/dr.html" > "$tmp/d.txt" 2>&1
check diagnose-report 0 'report .*dr.html' -- cat "$tmp/d.txt"
check diagnose-report-look 0 'report ok: 7 SVG plots, error fall with 1 steps' -- /usr/bin/python3 "$(dirname "$0")/check_report.py" "$tmp/dr.html" 1
"$ab" diagnose --measured "$tmp/m.csv" --json > "$tmp/d.json" 2>&1
check diagnose 0 '^1 +add +line_volume on front +volume=0\.[45][0-9]* L' -- cat "$tmp/d.txt"
check diagnose-verdict 0 '^Verdict: explained' -- cat "$tmp/d.txt"
check diagnose-interval 0 'line_volume\.volume +0\.[45][0-9]* L +\(95 %: 0\.[45][0-9]* \.\. 0\.[45][0-9]*\)' -- cat "$tmp/d.txt"
check diagnose-no-pedal 0 'no pedal or brake-switch column' -- cat "$tmp/d.txt"
# the printed model command pastes and runs
cmdline=$(grep -A1 '^The model' "$tmp/d.txt" | tail -1 | sed "s#^ *airbrake #$ab #")
check diagnose-paste 0 'With line_volume:circuit=front,volume=0\.000[45][0-9]*: RMSE 0\.01' -- bash -c "$cmdline"
check diagnose-json-new 0 '"rmse_bar_final": 0\.01[0-9]+, "verdict": "explained".*"selected": \[.*"interval": \{"volume": \[0\.000[45][0-9]*, 0\.000[45][0-9]*\]\}.*"rmse_bar_after": 0\.01[0-9]*, "at_bound": false\}.*"steps": \[' -- sh -c "tr -d '\n' < '$tmp/d.json'"
"$ab" diagnose --measured "$tmp/m.csv" --effect line_volume:circuit=front,volume=0.3L --max-effects 1 > "$tmp/k.txt" 2>&1
check diagnose-known 0 'line_volume on front \(given with --effect\)' -- cat "$tmp/k.txt"
# step 0: the base model, then the model with the known effect fitted (at the noise here)
check diagnose-known-row 0 '^ +known +model \+ --effect +0\.01[0-9]* +1\.[0-9]+ ' -- cat "$tmp/k.txt"
check diagnose-cmd 0 'airbrake compare --vehicle serial --measured .*m.csv --effect line_volume:circuit=front,volume=0\.000' -- cat "$tmp/d.txt"
check diagnose-json 0 '"adequate": false.*"ranking": \[' -- sh -c "tr -d '\n' < '$tmp/d.json'"
check diagnose-json-rank 0 '\{"effect": "line_volume", "circuit": "front", "params": \{"volume": 0\.000[45][0-9]*\}, "rmse_bar_before": 0\.[0-9]+, "rmse_bar_after": 0\.01' -- cat "$tmp/d.json"
"$ab" synth --seed 9 --out "$tmp/b.csv" 2>/dev/null
[ -n "$sanitized" ] || check diagnose-adequate 0 '"adequate": true' -- "$ab" diagnose --measured "$tmp/b.csv" --json
check fit 0 'fbv.inlet_area: 1\.876e-05 -> 1\.[0-9]+e-05 m2' -- "$ab" fit --measured "$tmp/b.csv" --param fbv.inlet_area
"$ab" fit --measured "$tmp/m.csv" --param line_volume.volume --param fbv.inlet_area --effect line_volume:circuit=front,volume=0.2L > "$tmp/f.txt" 2>&1
check fit-effect 0 'line_volume\.volume: 0\.0002 -> 0\.000[45][0-9]* m3 \(95 %: ' -- cat "$tmp/f.txt"
check fit-mixed 0 'fbv\.inlet_area: 1\.876e-05 -> 1\.[0-9]+e-05 m2' -- cat "$tmp/f.txt"
cmdline=$(grep -A1 '^use:' "$tmp/f.txt" | tail -1 | sed "s#^ *airbrake #$ab #")
check fit-paste 0 'With line_volume:circuit=(front|both),volume=0\.000[0-9]*: RMSE 0\.0[0-9]+ bar' -- bash -c "$cmdline"
check fit-json 0 '"line_volume\.volume": \{"before": 0\.0005, "after": 0\.000[0-9]+, "unit": "m3", "interval": \[' -- "$ab" fit --measured "$tmp/m.csv" --param line_volume.volume --json
check fit-bad-effect-param 2 "effect line_volume has no parameter 'vol' \(valid: volume\)" -- "$ab" fit --measured "$tmp/m.csv" --param line_volume.vol
check fit-bad-param 2 "--param 'nosuch.x': unknown parameter" -- "$ab" fit --measured "$tmp/m.csv" --param nosuch.x
if [ -z "$sanitized" ]; then
awk -F, 'BEGIN{OFS=","} /^[0-9]/{$6="6.00000"} {print}' "$tmp/m.csv" > "$tmp/const.csv"
"$ab" diagnose --measured "$tmp/const.csv" --json > "$tmp/constd.json" 2>&1
check diagnose-json-parses 0 'ok' -- /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert 'verdict' in d and 'selected' in d and 'steps' in d and 'noise_bar' in d and 'rmse_bar_final' in d; print('ok')" "$tmp/constd.json"
fi
check_done
