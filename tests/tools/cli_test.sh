#!/usr/bin/env bash
# cli_test — the airbrake command line as a user drives it: outputs, JSON
# keys, exit codes and error messages for bad input.
set -u
ab=$1
fail=0; n=0
check() {  # check NAME EXPECTED_RC PATTERN -- command...
  local name=$1 want=$2 pat=$3; shift 4
  n=$((n+1))
  out=$("$@" 2>&1); rc=$?
  if [ "$rc" != "$want" ] || ! grep -qE -- "$pat" <<<"$out"; then
    echo "FAIL $name: rc=$rc (want $want), pattern '$pat' in:"; echo "$out" | head -20; fail=$((fail+1))
  else echo "ok   $name"; fi
}
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
check response-default 0 'mode physical: full travel in a 0.2 s ramp' -- "$ab" response
check response-thesis 0 'front +0\.58[0-9]+ +0\.6 +0\.6 +pass' -- "$ab" response --mode thesis
check response-json 0 '"front": \{"response_time_s": 0\.7[0-9]+, "response_time_rounded_s": 0\.7, "pass": false' -- "$ab" response --mode thesis --vehicle prototype --json
check response-json-rear 0 '"rear": \{"response_time_s": 0\.50' -- "$ab" response --mode thesis --vehicle prototype --json
check response-both 0 '"thesis": \{' -- "$ab" response --mode both --vehicle prototype --json
check response-both-text 0 'overall \(thesis\)' -- "$ab" response --mode both
check study 0 'DP5 +0\.56[0-9] +2[0-9]\.[0-9]% +pass' -- "$ab" study --mode thesis --vehicle prototype
check study-physical 0 'DP5 ' -- "$ab" study --vehicle prototype
check pedal-partial 0 'rear +never' -- "$ab" response --pedal ramp:level=40
check pedal-force 0 'front +0\.[0-9]+' -- "$ab" response --pedal ramp:level=1200N
printf 't_s,pedal_pct\n0,0\n0.1,0\n0.3,100\n' > "$tmp/p.csv"
check pedal-csv 0 'rear +0\.[0-9]+' -- "$ab" response --pedal "csv:$tmp/p.csv"
printf 't_s,pedal_pct\n0,0\n0.3,100\n0.2,0\n' > "$tmp/bad.csv"
check pedal-csv-bad 2 'bad.csv:4:1: time 0.2 s goes back' -- "$ab" response --pedal "csv:$tmp/bad.csv"
check pedal-bad 2 "pedal ramp has no key 'lvl'" -- "$ab" response --pedal ramp:lvl=3
check effects-kinds 0 "transport_delay \\[command\\].*" -- "$ab" effects
check effects-measured 0 "sensor_lag \\[measured output\\]" -- "$ab" effects
check effect-channels-bad 2 "unknown channel .wheel." -- "$ab" response --effect sensor_lag:channels=wheel
check pedal-bad-level 2 "pedal level = '150'" -- "$ab" response --pedal step:level=150
check thesis 0 'DP5 +response time rear' -- "$ab" thesis
check effect 0 'front +0\.8[0-9]+' -- "$ab" response --mode thesis --vehicle prototype --effect lining_wear:circuit=front,extra_stroke=6mm
check set 0 'front +0\.[0-9]+' -- "$ab" response --vehicle prototype --set front_chamber.area=0.0129m2 --set front_chamber.volume0=0.2L --set front_chamber.volume_max=0.7L
check sim 0 'steps to' -- "$ab" sim --out "$tmp/t.csv"
check sim-header 0 '^t_s,pedal_pct,P_f_bar,P_r_bar,P_21_bar,P_22_bar,P_control_bar,P_tank_f_bar,P_tank_r_bar,x_f_mm,x_r_mm,x_rv_mm,w_f_kg_s,w_rv_kg_s,w_r_kg_s,m_air_kg,m_vented_kg,m_charged_kg,flags$' -- sed -n 2p "$tmp/t.csv"
check sim-rows 0 '^2003$' -- sh -c "wc -l < '$tmp/t.csv'"
check bad-vehicle 2 "vehicle 'nosuch': not a built-in vehicle" -- "$ab" response --vehicle nosuch
check bad-set 2 'unknown parameter .front_chamber.areaa.' -- "$ab" response --set front_chamber.areaa=1
check bad-range 2 'front_chamber.area = 0.0774 m2 is out of range' -- "$ab" response --set front_chamber.area=0.0774m2
check bad-effect 2 "unknown effect 'wear'" -- "$ab" response --effect wear
check bad-mode 2 "--mode 'fancy'" -- "$ab" response --mode fancy
check bad-dt 2 "--dt '0'" -- "$ab" response --dt 0
check bad-option 2 "unknown option '--frobnicate'" -- "$ab" response --frobnicate
check bad-command 2 "unknown command 'fly'" -- "$ab" fly
printf '[vehicle]\nbase = serial\nname = t\n[relay]\nthreshold = 6.5 bra\n' > "$tmp/v.ini"
check bad-file 2 "v.ini:5: relay.threshold: unit 'bra' is not a unit of pressure" -- "$ab" response --vehicle "$tmp/v.ini"
check synth 0 'pre-trigger 0\.[0-9]+ s' -- "$ab" synth --effect line_volume:circuit=front,volume=0.5L --seed 4 --out "$tmp/m.csv"
check synth-header 0 '^t_s,P_f_bar,P_r_bar,P_21_bar,P_22_bar,P_tank_f_bar,P_tank_r_bar$' -- sed -n 2p "$tmp/m.csv"
check synth-hidden 1 '^0$' -- grep -c line_volume "$tmp/m.csv"
check compare 0 'most of its error .* unchoked approach' -- "$ab" compare --measured "$tmp/m.csv"
check compare-effect 0 '"with_effects": \{"rmse_bar": 0\.01[0-9]+' -- "$ab" compare --measured "$tmp/m.csv" --effect line_volume:circuit=front,volume=0.5L --json
"$ab" diagnose --measured "$tmp/m.csv" > "$tmp/d.txt" 2>&1
"$ab" diagnose --measured "$tmp/m.csv" --json > "$tmp/d.json" 2>&1
check diagnose 0 '^1 +add +line_volume on front +volume=0\.[45][0-9]* L' -- cat "$tmp/d.txt"
check diagnose-verdict 0 '^Verdict: explained' -- cat "$tmp/d.txt"
check diagnose-interval 0 'line_volume\.volume +0\.[45][0-9]* L +\(95 %: 0\.[45][0-9]* \.\. 0\.[45][0-9]*\)' -- cat "$tmp/d.txt"
check diagnose-no-pedal 0 'no pedal or brake-switch column' -- cat "$tmp/d.txt"
# the printed model command pastes and runs
cmdline=$(grep -A1 '^The model' "$tmp/d.txt" | tail -1 | sed "s#^ *airbrake #$ab #")
check diagnose-paste 0 'With line_volume:circuit=front,volume=0\.000[45][0-9]*: RMSE 0\.01' -- bash -c "$cmdline"
check diagnose-json-new 0 '"rmse_bar_final": 0\.01[0-9]+, "verdict": "explained".*"selected": \[.*"interval": \{"volume": \[0\.000[45][0-9]*, 0\.000[45][0-9]*\]\}.*"rmse_bar_after": 0\.01[0-9]*, "at_bound": false\}.*"steps": \[' -- sh -c "tr -d '\n' < '$tmp/d.json'"
check diagnose-known 0 'line_volume on front \(given with --effect\)' -- "$ab" diagnose --measured "$tmp/m.csv" --effect line_volume:circuit=front,volume=0.3L --max-effects 1
check diagnose-cmd 0 'airbrake compare --vehicle serial --measured .*m.csv --effect line_volume:circuit=front,volume=0\.000' -- cat "$tmp/d.txt"
check diagnose-json 0 '"adequate": false.*"ranking": \[' -- sh -c "tr -d '\n' < '$tmp/d.json'"
check diagnose-json-rank 0 '\{"effect": "line_volume", "circuit": "front", "params": \{"volume": 0\.000[45][0-9]*\}, "rmse_bar_before": 0\.[0-9]+, "rmse_bar_after": 0\.01' -- cat "$tmp/d.json"
"$ab" synth --seed 9 --out "$tmp/b.csv" 2>/dev/null
check diagnose-adequate 0 '"adequate": true' -- "$ab" diagnose --measured "$tmp/b.csv" --json
check fit 0 'fbv.inlet_area: 1\.88e-05 -> 1\.[0-9]+e-05 m2' -- "$ab" fit --measured "$tmp/b.csv" --param fbv.inlet_area
"$ab" fit --measured "$tmp/m.csv" --param line_volume.volume --param fbv.inlet_area --effect line_volume:circuit=front,volume=0.2L > "$tmp/f.txt" 2>&1
check fit-effect 0 'line_volume\.volume: 0\.0002 -> 0\.000[45][0-9]* m3 \(95 %: ' -- cat "$tmp/f.txt"
check fit-mixed 0 'fbv\.inlet_area: 1\.88e-05 -> 1\.[0-9]+e-05 m2' -- cat "$tmp/f.txt"
cmdline=$(grep -A1 '^use:' "$tmp/f.txt" | tail -1 | sed "s#^ *airbrake #$ab #")
check fit-paste 0 'With line_volume:circuit=(front|both),volume=0\.000[0-9]*: RMSE 0\.0[0-9]+ bar' -- bash -c "$cmdline"
check fit-json 0 '"line_volume\.volume": \{"before": 0\.0005, "after": 0\.000[0-9]+, "unit": "m3", "interval": \[' -- "$ab" fit --measured "$tmp/m.csv" --param line_volume.volume --json
check fit-bad-effect-param 2 "effect line_volume has no parameter 'vol' \(valid: volume\)" -- "$ab" fit --measured "$tmp/m.csv" --param line_volume.vol
check fit-bad-param 2 "--param 'nosuch.x': unknown parameter" -- "$ab" fit --measured "$tmp/m.csv" --param nosuch.x
check compare-t0 0 't0 = 0\.1000 s \(--t0\)' -- "$ab" compare --measured "$tmp/b.csv" --t0 0.1
awk -F, 'BEGIN{OFS=","} /^[0-9]/{$6="6.00000"} {print}' "$tmp/m.csv" > "$tmp/const.csv"
"$ab" compare --measured "$tmp/const.csv" --json > "$tmp/const.json" 2>&1
check json-no-nan 0 '^0$' -- sh -c "grep -Eic 'nan|inf' '$tmp/const.json' || true"
check json-null-reason 0 '"P_tank_f": \{[^}]*"fit_pct": null, "fit_pct_null": "constant channel' -- cat "$tmp/const.json"
check json-parses 0 'ok' -- /usr/bin/python3 -c "import json,sys; json.load(open(sys.argv[1])); print('ok')" "$tmp/const.json"
"$ab" diagnose --measured "$tmp/const.csv" --json > "$tmp/constd.json" 2>&1
check diagnose-json-parses 0 'ok' -- /usr/bin/python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert 'verdict' in d and 'selected' in d and 'steps' in d and 'noise_bar' in d and 'rmse_bar_final' in d; print('ok')" "$tmp/constd.json"
printf 'time;Druck vorne [kPa]\n0;0\n0,5;1,0\n' > "$tmp/c.csv"
check compare-channel 2 'no chamber or delivery pressure rises' -- "$ab" compare --measured "$tmp/c.csv" --channel front="Druck vorne [kPa]"
printf 't,P_f_bar\n0,0\n0.1,nan\n' > "$tmp/nan.csv"
check measured-nan 2 'nan.csv:3: column 2 .P_f_bar.: not a finite number' -- "$ab" compare --measured "$tmp/nan.csv"
printf 't,P_f_bar\n0,0\n0.1,0x10\n' > "$tmp/hex.csv"
check measured-hex 2 'hex.csv:3: column 2 .P_f_bar.: not a number .0x10.' -- "$ab" compare --measured "$tmp/hex.csv"
printf 't,P_f_bar\n0,0\n0.1,1e\n' > "$tmp/exp.csv"
check measured-exp 2 'exp.csv:3: column 2 .P_f_bar.: not a number .1e.' -- "$ab" compare --measured "$tmp/exp.csv"
printf 't,P_f_bar\n0,0\n0.1\n' > "$tmp/tr.csv"
check measured-truncated 2 'tr.csv:3: 1 fields, the header has 2' -- "$ab" diagnose --measured "$tmp/tr.csv"
printf 't,P_f [bra]\n0,0\n' > "$tmp/u.csv"
check measured-unit 2 "u.csv:1: column 2 'P_f \[bra\]': unknown pressure unit" -- "$ab" compare --measured "$tmp/u.csv"
check measured-missing 2 'measured FILE is required' -- "$ab" compare
if command -v gnuplot >/dev/null; then
  check report 0 'report .*r.html' -- "$ab" compare --measured "$tmp/m.csv" --effect line_volume:circuit=front,volume=0.5L --report "$tmp/r.html"
  check report-svg 0 '^[3-9]|^1[0-9]' -- sh -c "grep -c '<svg' '$tmp/r.html'"
  check diagnose-report 0 'report .*dr.html' -- "$ab" diagnose --measured "$tmp/m.csv" --report "$tmp/dr.html"
  check diagnose-report-look 0 'report ok: 7 SVG plots, error fall with 1 steps' -- /usr/bin/python3 "$(dirname "$0")/check_report.py" "$tmp/dr.html" 1
fi
echo "$((n-fail)) passed, $fail failed"
[ $fail -eq 0 ]
