#!/usr/bin/env bash
# Figures of the real-time HIL node (not CI): loop jitter beside cyclictest
# (same period, priority, duration, in one run), cycle cost, input-to-output
# latency, resident memory. Needs root for SCHED_FIFO and rt-tests
# (apt-get install rt-tests) for cyclictest.
#   bash perf/rt_jitter.sh [SECONDS] [PRIO] [pin]
# With "pin", cyclictest runs on CPU 0 and our loop on CPU 1, "pinswap" the
# other way round (to tell the loop's cost from one CPU's noise); else both float.
# PERF_RT_JITTER_ONLY=1 stops after the jitter comparison.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
cd "$top"
secs=${1:-30}
prio=${2:-80}
pin=${3:-}
ct_aff=(); our_cpu=-1
if [ "$pin" = pin ]; then ct_aff=(-a 0); our_cpu=1; fi
if [ "$pin" = pinswap ]; then ct_aff=(-a 1); our_cpu=0; fi
b=build/perf_rt
[ -x "$b" ] || { echo "rt_jitter: build first (cmake --build build)" >&2; exit 1; }
command -v cyclictest >/dev/null || { echo "rt_jitter: cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

echo "== jitter: our loop and cyclictest side by side, ${secs} s, period 1000 us, SCHED_FIFO ${prio}${pin:+, $pin: cyclictest CPU ${ct_aff[1]:-any}, ours CPU $our_cpu} ($(nproc) CPUs, $(uname -r))"
cyclictest -m -q -t1 -p "$prio" -i 1000 -D "${secs}s" -h 20000 "${ct_aff[@]}" > "$tmp/ct.txt" 2>&1 &
ct=$!
"$b" jitter "$secs" "$prio" "$our_cpu" | tee "$tmp/ours.txt"
wait $ct
python3 - "$tmp/ct.txt" "$tmp/ours.txt" <<'PY'
import sys
hist, over, mx = {}, 0, None
for line in open(sys.argv[1]):
    p = line.split()
    if len(p) == 2 and p[0].isdigit():
        hist[int(p[0])] = int(p[1])
    elif line.startswith("# Histogram Overflows:"):
        over = int(p[3])
    elif line.startswith("# Max Latencies:"):
        mx = int(p[3])
n = sum(hist.values()) + over
def q(x):
    need, c = x * n, 0
    for k in sorted(hist):
        c += hist[k]
        if c >= need:
            return k
    return float("inf")
ours = [l for l in open(sys.argv[2]) if l.startswith("LAT ")][0].split()[1:]
o = [float(v) for v in ours]
c = [q(0.5), q(0.99), q(0.999), mx]
print("cyclictest               n %8d  p50 %5d  p99 %5d  p99.9 %5d  max %8s us" % (n, c[0], c[1], c[2], mx))
for name, a, b in zip(["p50", "p99", "p99.9", "max"], o, c):
    r = a / b if b else float("inf")
    print("  %-6s ours %7.1f us  cyclictest %7.1f us  ratio %.2f" % (name, a, b, r))
r99 = o[1] / c[1] if c[1] else float("inf")
print("goal: our p99 within 1.2x of cyclictest's: %s (ratio %.2f)" % ("met" if r99 <= 1.2 else "NOT met", r99))
PY

[ "${PERF_RT_JITTER_ONLY:-}" = 1 ] && exit 0
echo "== resident memory with --record (5 s)"
"$b" jitter 5 "$prio" -1 record | grep -E "resident|record:"
echo "== cycle cost (virtual clock, default DBC, full rate)"
"$b" cost 200000
echo "== input-to-output latency, default DBC (HIL_Pressures1 every 5 ms)"
"$b" inout 200 "$prio"
echo "== input-to-output latency, HIL_Pressures1 every 1 ms"
"$b" inout 200 "$prio" 1
