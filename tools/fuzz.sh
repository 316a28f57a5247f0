#!/usr/bin/env bash
# Builds the libFuzzer targets into build-fuzz/ (clang, ASan+UBSan, every
# library instrumented for coverage) and runs each for a bounded time, starting
# from the seed corpus in tests/fuzz/corpus/. Any crash, leak, sanitizer
# report or failed round-trip check fails the script (exit status != 0); the
# reproducer is left in build-fuzz/artifacts/.
# Usage: tools/fuzz.sh [seconds per target, default 30]
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
secs=${1:-30}
CC=clang cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=Debug -DAIRBRAKE_FUZZ=ON \
  -DCMAKE_C_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all" >/dev/null
cmake --build build-fuzz -j"$(nproc)" --target fuzz_dbc fuzz_canlog fuzz_canlog_fmt fuzz_measure fuzz_scenario fuzz_faultcmd
mkdir -p build-fuzz/artifacts
for t in dbc canlog canlog_fmt measure scenario faultcmd; do
  work=build-fuzz/corpus-$t
  mkdir -p "$work"
  echo "== fuzz_$t for ${secs} s"
  log=build-fuzz/fuzz-$t.txt
  set +e
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    "build-fuzz/tests/fuzz/fuzz_$t" -max_total_time="$secs" -max_len=8192 -timeout=10 \
    -artifact_prefix=build-fuzz/artifacts/"$t"- -print_final_stats=1 "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1
  rc=$?
  set -e
  if [ "$rc" -ne 0 ]; then
    tail -n 60 "$log" >&2
    echo "fuzz.sh: fuzz_$t FAILED (exit $rc), full output in $log" >&2
    exit 1
  fi
  grep -E "DONE|stat::number_of_executed_units" "$log" || true
done
echo "fuzz.sh: no crash"
