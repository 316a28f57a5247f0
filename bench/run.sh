#!/usr/bin/env bash
# The vcan bench: the HIL node (airbrake hil) on a real SocketCAN vcan0,
# driven and recorded with can-utils, checked on the host through the DBC.
#
#   bash bench/run.sh [options] [SCENARIO...|all|main]
#     SCENARIO   apply timeout badtraffic replay shutdown socketcan monitor stall kill9 xbr faultcmd
#                faultfile abs (bench/scenarios/; abs: ECU in the loop, an ABS ECU, issue 14)
#     all        every scenario (the default; what CI runs)
#     main       apply only, with the pressure table/plot and response times (README's main job)
#     --out DIR  where the recordings go [build/bench]
#     --build DIR  the build whose binaries run [build]
#     --vm       use the emulated machine even when this kernel has vcan
#
# Where vcan0 comes from: if this kernel can create a vcan interface (modprobe
# vcan; ip link add dev vcan0 type vcan), the scenarios run here. Otherwise
# (CONFIG_CAN unset, as on the CI machines) an emulated x86-64 machine is booted
# with qemu (-accel tcg): Debian's kernel and CAN modules, busybox-static,
# can-utils, iproute2's ip (image.sh, cached) plus this build's binaries
# (appended as a second initramfs archive on every run). The recordings come
# back through a raw virtio disk the guest writes a tar archive to.
# Exit status: 0 all checks passed, 1 a check failed, 2 the bench could not run.
set -euo pipefail
top=$(cd "$(dirname "$0")/.." && pwd)
here="$top/bench"
out="$top/build/bench"
build="$top/build"
force_vm=0
scen=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --vm) force_vm=1; shift ;;
    -h|--help) sed -n '2,20p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) scen+=("$1"); shift ;;
  esac
done
out=$(realpath -m "$out")
build=$(realpath -m "$build")
all=(apply timeout badtraffic replay shutdown socketcan monitor stall kill9 xbr faultcmd faultfile abs)
main=0
[ ${#scen[@]} -eq 0 ] && scen=(all)
if [ "${scen[*]}" = all ]; then scen=("${all[@]}"); fi
if [ "${scen[*]}" = main ]; then scen=(apply); main=1; fi
for s in "${scen[@]}"; do
  [ -f "$here/scenarios/$s.sh" ] || { echo "bench: unknown scenario '$s' (valid: ${all[*]}, all, main)" >&2; exit 2; }
done
bins=("$build/airbrake" "$build/canerr-inject" "$build/abs-ecu" "$build/tests/can/test_socketcan_vcan")
for b in "${bins[@]}"; do
  [ -x "$b" ] || { echo "bench: $b missing (build first: bash tools/setup.sh)" >&2; exit 2; }
done
for t in candump cansend canplayer cangen python3; do
  command -v "$t" >/dev/null || { echo "bench: '$t' missing (bash tools/setup.sh installs .ci/packages)" >&2; exit 2; }
done
tnow() { date +%s.%N; }
elapsed() { awk "BEGIN{printf \"%.1f\", $(tnow) - $1}"; }
T0=$(tnow)

rm -rf "$out"
mkdir -p "$out"
stage="$out/stage"
mkdir -p "$stage/bench/bin" "$stage/bench/data" "$stage/bench/scenarios"
cp "${bins[@]}" "$stage/bench/bin/"
cp "$here"/scenarios/*.sh "$stage/bench/scenarios/"
cp "$here/guest.sh" "$stage/bench/guest.sh"
# pedal logs: airbrake pedal, the --pedal grammar of response/sim (pedal_logs.sh)
bash "$here/pedal_logs.sh" "$build/airbrake" "$stage/bench/data"
python3 "$here/badlog.py" "$stage/bench/data/bad.log" "$stage/bench/data/bad.counts"
# ECU in the loop (xbr, abs): the ACC ECU's XBR logs and the ECU-in-the-loop database
python3 "$here/xbr.py" "$stage/bench/data/xbr"   # data/xbr.log
cp "$here/../dbc/airbrake_ecu.dbc" "$here/../dbc/airbrake_ecu.map" "$stage/bench/data/"
cp "$here/profiles/snow_mu02.ini" "$stage/bench/data/"   # the abs scenario's road
cp "$stage/bench/data/"*.log "$out/"

host_vcan() {  # 0 when this kernel gives us a vcan0 (up, MTU 72 for CAN FD) we may use
  [ "$force_vm" = 0 ] || return 1
  if ! ip link show vcan0 >/dev/null 2>&1; then
    [ "$(id -u)" = 0 ] || return 1
    modprobe vcan 2>/dev/null || true
    ip link add dev vcan0 type vcan 2>/dev/null || return 1
  fi
  if ! ip link show vcan0 | grep -q 'mtu 72'; then
    [ "$(id -u)" = 0 ] || { echo "bench: vcan0 needs MTU 72 (CAN FD): ip link set vcan0 mtu 72" >&2; return 1; }
    ip link set vcan0 down && ip link set vcan0 mtu 72 || return 1
  fi
  ip link show vcan0 | grep -q ',UP' || ip link set up vcan0
}

# run_scenarios DEST SCENARIO...: runs them where vcan0 is, recordings into
# DEST/results. Returns 0 when they ran (the bench machine's own exit status
# is in DEST/guest_rc), 2 when the bench could not run.
run_scenarios() {
  local dest=$1
  shift
  mkdir -p "$dest"
  if host_vcan; then
    echo "bench: this kernel has vcan: running on the host's vcan0 ($(uname -r))"
    echo "where host $(uname -r)" > "$dest/where"
    local T1
    T1=$(tnow)
    set +e
    sh "$stage/bench/guest.sh" "$stage/bench" "$dest/results" "$@" | tee "$dest/console.log"
    echo "${PIPESTATUS[0]}" > "$dest/guest_rc"
    set -e
    echo "bench: scenarios ran in $(elapsed "$T1") s"
    return 0
  fi
  command -v qemu-system-x86_64 >/dev/null || { echo "bench: no vcan here and qemu-system-x86_64 missing (apt-get install qemu-system-x86)" >&2; return 2; }
  local cache Ti Tb qrc list
  cache=$(bash "$here/image.sh" --print-cache)
  Ti=$(tnow)
  bash "$here/image.sh" || return 2
  echo "bench: image ready in $(elapsed "$Ti") s ($(cat "$cache/kernel-version"), cache $cache)"
  echo "where vm $(cat "$cache/kernel-version")" > "$dest/where"
  if [ ! -s "$out/project.cpio.gz" ]; then
    # the project's archive: binaries, their libraries (ldd), the scenarios, /init
    local r="$stage"
    mkdir -p "$r/lib/x86_64-linux-gnu" "$r/lib64"
    for b in "${bins[@]}"; do
      ldd "$b" | grep -o '/[^ ]*' | while read -r lib; do
        [ -f "$lib" ] || continue
        case "$lib" in /lib64/*) cp -L "$lib" "$r/lib64/" ;; *) cp -L "$lib" "$r/lib/x86_64-linux-gnu/" ;; esac
      done
    done
    cp "$here/init.sh" "$r/init"
    chmod +x "$r/init"
    (cd "$r" && find init bench lib lib64 | cpio -o -H newc --quiet | gzip -1 > "$out/project.cpio.gz")
  fi
  cat "$cache/base.cpio.gz" "$out/project.cpio.gz" > "$dest/initrd.gz"
  rm -f "$dest/disk.img"
  truncate -s 512M "$dest/disk.img"
  list=$(IFS=,; echo "$*")
  echo "bench: booting the emulated machine (qemu, tcg, ${AIRBRAKE_BENCH_SMP:-2} CPUs) for: $*"
  Tb=$(tnow)
  set +e
  timeout 150 qemu-system-x86_64 -accel tcg,thread=multi -smp "${AIRBRAKE_BENCH_SMP:-2}" -m 768 -no-reboot \
    -display none -monitor none -serial "file:$dest/console.log" \
    -kernel "$cache/vmlinuz" -initrd "$dest/initrd.gz" \
    -drive "file=$dest/disk.img,format=raw,if=virtio" \
    -append "console=ttyS0 quiet panic=-1 bench.scenarios=$list" > "$dest/qemu.out" 2>&1
  qrc=$?
  set -e
  echo "bench: machine ran $(elapsed "$Tb") s (kernel start to the bench's /init: $(sed -n 's/^BENCH-BOOTED \([0-9.]*\).*/\1/p' "$dest/console.log" | tr -d '\r') s of guest uptime)"
  if [ $qrc -ne 0 ]; then
    echo "bench: qemu exited $qrc (124 = timeout 150 s; a normal run of every scenario takes 45-65 s)"; cat "$dest/qemu.out"; tail -30 "$dest/console.log"; return 2
  fi
  grep -q 'BENCH-TAR ok' "$dest/console.log" || { echo "bench: the machine did not write its results:"; tail -40 "$dest/console.log"; return 2; }
  mkdir -p "$dest/vm"
  tar -xf "$dest/disk.img" -C "$dest/vm"
  mv "$dest/vm/results" "$dest/results"
  rm -rf "$dest/disk.img" "$dest/initrd.gz" "$dest/vm"
  tr -d '\r' < "$dest/console.log" | sed -n '/=== BENCH-SCENARIO /,$p' | grep -v '^BENCH-TAR\|reboot: Power' || true
  sed -n 's/^BENCH-RC \([0-9]*\).*/\1/p' "$dest/console.log" | tr -d '\r' > "$dest/guest_rc"
  return 0
}

# check DIR SCENARIO...: the host's checks of DIR/results (check.py)
check() {
  local dir=$1
  shift
  local args=()
  [ "$main" = 1 ] && args+=(--plot)
  if [ "$dir" != "$out" ]; then cp "$out"/*.log "$dir/"; fi
  python3 "$here/check.py" --build "$build" --out "$dir" "${args[@]}" "$@"
}
verdicts() {  # verdicts DIR KIND SCENARIO...: the scenarios check.py judged KIND
  local dir=$1 kind=$2
  shift 2
  python3 -c 'import json, sys
v = json.load(open(sys.argv[1]))
print("\n".join(k for k in sys.argv[3:] if v.get(k) == sys.argv[2]))' "$dir/verdict.json" "$kind" "$@" | grep . || true
}

rc=0
run_scenarios "$out" "${scen[@]}" || exit 2
echo "== checks (host)"
check "$out" "${scen[@]}" || rc=1
[ "$(cat "$out/guest_rc")" = 0 ] || { echo "bench: a scenario failed on the bench machine (see $out/console.log)"; rc=1; }
# A run the machine was too loaded to judge (check.py's verdict 'unjudgeable':
# its timing beyond what the checks can bound) is run once more, in a fresh
# boot; that run's checks decide. Both runs stay in OUT (OUT/retry).
mapfile -t again < <(verdicts "$out" unjudgeable "${scen[@]}")
mapfile -t failed < <(verdicts "$out" fail "${scen[@]}")
if [ $rc = 1 ] && [ ${#again[@]} -gt 0 ]; then
  echo "bench: the machine was too loaded to judge ${again[*]}: once more"
  rc=0
  [ ${#failed[@]} = 0 ] && [ "$(cat "$out/guest_rc")" = 0 ] || rc=1
  run_scenarios "$out/retry" "${again[@]}" || exit 2
  echo "== checks (host), second run of ${again[*]}"
  check "$out/retry" "${again[@]}" || rc=1
  [ "$(cat "$out/retry/guest_rc")" = 0 ] || rc=1
fi
if [ $rc = 0 ] && [ "${scen[*]}" = "${all[*]}" ]; then
  echo "== the checks can fail: mutants of these recordings (mutants.py)"
  src="$out"
  [ ${#again[@]} -gt 0 ] && src="$out/retry"
  # the mutants need one passing run of each scenario: merge the retry's over the first
  if [ "$src" != "$out" ]; then
    mkdir -p "$out/passing/results"
    cp -r "$out"/results/* "$out/passing/results/"
    cp -r "$out"/retry/results/* "$out/passing/results/"
    cp "$out"/*.log "$out/passing/"
    src="$out/passing"
  fi
  python3 "$here/mutants.py" --build "$build" --out "$src" || rc=1
fi
echo "bench: total $(elapsed "$T0") s, $([ $rc = 0 ] && echo PASS || echo FAIL)"
exit $rc
