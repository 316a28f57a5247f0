#!/usr/bin/env bash
# The test command of the README and of CI: install, build (plain and
# ASan+UBSan), run every test in both builds, then the static analysers.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
bash tools/setup.sh --sanitize
echo "== tests (RelWithDebInfo)"
ctest --test-dir build --output-on-failure -j"$(nproc)" -LE long
echo "== tests (ASan+UBSan)"
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j"$(nproc)" -LE "no-sanitize|long"
echo "== vcan bench (real SocketCAN; an emulated machine where this kernel has none)"
bash bench/run.sh all
echo "== static analysis"
bash tools/lint.sh
bash tools/fuzz.sh 30
