#!/usr/bin/env bash
# cli_test — the airbrake command line as a user drives it: outputs, JSON
# keys, exit codes and error messages for bad input.
set -u
ab=$1
. "$(dirname "$0")/check.sh"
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
# the one option parser (tools/cli.h): which option, what was given, what is valid
check needs-value 2 "airbrake stop: --speed needs a value \(KMH\)" -- "$ab" stop --speed
check bad-integer 2 "airbrake hil: --prio '2\.5': expected a number in 0 \.\. 99 \(an integer\)" -- "$ab" hil --iface vcan0 --prio 2.5
check bad-choice 2 "airbrake replay: --failsafe 'keep' \(valid: release, hold\)" -- "$ab" replay --in x.log --out y.log --failsafe keep
check not-this-command 2 "airbrake sim: unknown option '--json'" -- "$ab" sim --json --out -
check stray-argument 2 "airbrake response: unexpected argument 'thesis'" -- "$ab" response thesis
check thesis-dt-strict 2 "airbrake thesis: --dt '1e-3x'" -- "$ab" thesis --dt 1e-3x
targets="$(dirname "$0")/../../vehicles/thesis_tests.csv"
check fit-targets 0 'fitted fbv\.inlet_area += 1\.[0-9]+e-05 m2' -- "$ab" fit --targets "$targets" --maxeval 5 --free fbv.inlet_area=5mm2..80mm2
check fit-targets-bad 2 "airbrake fit: --maxeval '0': expected a number in 1 \.\. 100000 \(an integer\)" -- "$ab" fit --targets "$targets" --maxeval 0
check fit-targets-help 0 'free \[VEH:\]SEC\.KEY=MIN\.\.MAX' -- "$ab" fit --targets "$targets" --help
printf '[vehicle]\nbase = serial\nname = t\n[relay]\nthreshold = 6.5 bra\n' > "$tmp/v.ini"
check bad-file 2 "v.ini:5: relay.threshold: unit 'bra' is not a unit of pressure" -- "$ab" response --vehicle "$tmp/v.ini"
check synth 0 'pre-trigger 0\.[0-9]+ s' -- "$ab" synth --effect line_volume:circuit=front,volume=0.5L --seed 4 --out "$tmp/m.csv"
check synth-header 0 '^t_s,P_f_bar,P_r_bar,P_21_bar,P_22_bar,P_tank_f_bar,P_tank_r_bar$' -- sed -n 2p "$tmp/m.csv"
check synth-hidden 1 '^0$' -- grep -c line_volume "$tmp/m.csv"
# synth's own step: honoured (0.5 ms data differ from the 0.25 ms default), bounded to 1 ms
"$ab" synth --seed 4 --dt 0.0005 --out "$tmp/m5.csv" 2>/dev/null
"$ab" synth --seed 4 --out "$tmp/m25.csv" 2>/dev/null
check synth-dt 1 '' -- cmp -s "$tmp/m5.csv" "$tmp/m25.csv"
check synth-dt-range 2 "--dt '0\.002': expected a number in 1e-06 \.\. 0\.001" -- "$ab" synth --dt 0.002 --out "$tmp/x.csv"
check compare 0 'most of its error .* unchoked approach' -- "$ab" compare --measured "$tmp/m.csv"
check compare-effect 0 '"with_effects": \{"rmse_bar": 0\.01[0-9]+' -- "$ab" compare --measured "$tmp/m.csv" --effect line_volume:circuit=front,volume=0.5L --json
"$ab" synth --seed 9 --out "$tmp/b.csv" 2>/dev/null
check compare-t0 0 't0 = 0\.1000 s \(--t0\)' -- "$ab" compare --measured "$tmp/b.csv" --t0 0.1
awk -F, 'BEGIN{OFS=","} /^[0-9]/{$6="6.00000"} {print}' "$tmp/m.csv" > "$tmp/const.csv"
"$ab" compare --measured "$tmp/const.csv" --json > "$tmp/const.json" 2>&1
check json-no-nan 0 '^0$' -- sh -c "grep -Eic 'nan|inf' '$tmp/const.json' || true"
check json-null-reason 0 '"P_tank_f": \{[^}]*"fit_pct": null, "fit_pct_null": "constant channel' -- cat "$tmp/const.json"
check json-parses 0 'ok' -- /usr/bin/python3 -c "import json,sys; json.load(open(sys.argv[1])); print('ok')" "$tmp/const.json"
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
fi
check_done
