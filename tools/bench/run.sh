#!/usr/bin/env bash
# The vcan bench: the HIL node (airbrake hil) on a real SocketCAN vcan0,
# driven and recorded with can-utils, checked on the host through the DBC.
#
#   bash tools/bench/run.sh [options] [SCENARIO...|all|main]
#     SCENARIO   apply timeout badtraffic replay shutdown socketcan (tools/bench/scenarios/)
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
top=$(cd "$(dirname "$0")/../.." && pwd)
here="$top/tools/bench"
out="$top/build/bench"
build="$top/build"
force_vm=0
scen=()
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --vm) force_vm=1; shift ;;
    -h|--help) sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "bench: unknown option '$1' (see --help)" >&2; exit 2 ;;
    *) scen+=("$1"); shift ;;
  esac
done
out=$(realpath -m "$out")
build=$(realpath -m "$build")
all=(apply timeout badtraffic replay shutdown socketcan)
main=0
[ ${#scen[@]} -eq 0 ] && scen=(all)
if [ "${scen[*]}" = all ]; then scen=("${all[@]}"); fi
if [ "${scen[*]}" = main ]; then scen=(apply); main=1; fi
for s in "${scen[@]}"; do
  [ -f "$here/scenarios/$s.sh" ] || { echo "bench: unknown scenario '$s' (valid: ${all[*]}, all, main)" >&2; exit 2; }
done
bins=("$build/airbrake" "$build/canerr-inject" "$build/tests/can/test_socketcan_vcan")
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
# pedal logs (profiles: see pedal.py); each also as the staircase CSV the offline model reads
P="python3 $here/pedal.py"
$P 'hold:level=0,time=0.5/ramp:to=100,time=0.2/hold:level=100,time=2/ramp:to=0,time=0.3/hold:level=0,time=1.5' \
  --log "$stage/bench/data/apply.log" --csv "$out/apply.csv" > "$out/apply.pedal"
$P 'hold:level=0,time=0.3/ramp:to=60,time=0.2/hold:level=60,time=1.5' --log "$stage/bench/data/timeout_a.log" >/dev/null
$P 'hold:level=60,time=1.5/ramp:to=0,time=0.3/hold:level=0,time=0.5' --log "$stage/bench/data/timeout_b.log" >/dev/null
$P 'hold:level=0,time=0.3/ramp:to=50,time=0.2/hold:level=50,time=8.5' \
  --log "$stage/bench/data/steady.log" --csv "$out/steady.csv" >/dev/null
$P 'hold:level=50,time=3' --log "$stage/bench/data/steady_short.log" >/dev/null
$P 'hold:level=0,time=0.3/ramp:to=40,time=0.3/hold:level=40,time=1/ramp:to=80,time=0.2/hold:level=80,time=1/ramp:to=0,time=0.4/hold:level=0,time=1' \
  --log "$stage/bench/data/replay.log" >/dev/null
python3 "$here/badlog.py" "$stage/bench/data/bad.log" "$stage/bench/data/bad.counts"
cp "$stage/bench/data/"*.log "$out/"

host_vcan() {  # 0 when this kernel gives us a vcan0 we may use
  [ "$force_vm" = 0 ] || return 1
  if ip link show vcan0 >/dev/null 2>&1; then return 0; fi
  [ "$(id -u)" = 0 ] || return 1
  modprobe vcan 2>/dev/null || true
  ip link add dev vcan0 type vcan 2>/dev/null || return 1
  ip link set vcan0 mtu 72 && ip link set up vcan0
}

rc=0
if host_vcan; then
  echo "bench: this kernel has vcan: running on the host's vcan0 ($(uname -r))"
  echo "where host" > "$out/where"
  T1=$(tnow)
  sh "$stage/bench/guest.sh" "$stage/bench" "$out/results" "${scen[@]}" | tee "$out/console.log" || rc=$?
  echo "bench: scenarios ran in $(elapsed "$T1") s"
else
  command -v qemu-system-x86_64 >/dev/null || { echo "bench: no vcan here and qemu-system-x86_64 missing (apt-get install qemu-system-x86)" >&2; exit 2; }
  cache=$(bash "$here/image.sh" --print-cache)
  Ti=$(tnow)
  bash "$here/image.sh"
  echo "bench: image ready in $(elapsed "$Ti") s ($(cat "$cache/kernel-version"), cache $cache)"
  echo "where vm $(cat "$cache/kernel-version")" > "$out/where"
  # the project's archive: binaries, their libraries (ldd), the scenarios, /init
  r="$stage"
  mkdir -p "$r/lib/x86_64-linux-gnu" "$r/lib64"
  for b in "${bins[@]}"; do
    ldd "$b" | grep -o '/[^ ]*' | while read -r lib; do
      [ -f "$lib" ] || continue
      case "$lib" in /lib64/*) cp -L "$lib" "$r/lib64/" ;; *) cp -L "$lib" "$r/lib/x86_64-linux-gnu/" ;; esac
    done
  done
  cat > "$r/init" <<'EOF'
#!/bin/busybox sh
/bin/busybox --install -s /bin
mount -t proc proc /proc; mount -t sysfs sys /sys; mount -t devtmpfs dev /dev
for m in $(cat /mod/order); do insmod /mod/$m || echo "BENCH: insmod $m failed"; done
/usr/sbin/ip link add dev vcan0 type vcan && /usr/sbin/ip link set vcan0 mtu 72 && /usr/sbin/ip link set up vcan0 || echo "BENCH: no vcan0"
scen=$(sed -n 's/.*bench.scenarios=\([^ ]*\).*/\1/p' /proc/cmdline | tr , ' ')
echo "BENCH-BOOTED $(cut -d' ' -f1 /proc/uptime)"
mkdir -p /out/results
# shellcheck disable=SC2086
sh /bench/guest.sh /bench /out/results $scen
echo "BENCH-RC $?"
cp /proc/cpuinfo /out/cpuinfo 2>/dev/null
(cd /out && tar -cf /dev/vda .) && echo "BENCH-TAR ok" || echo "BENCH-TAR failed"
sync
poweroff -f
EOF
  chmod +x "$r/init"
  (cd "$r" && find init bench lib lib64 | cpio -o -H newc --quiet | gzip -1 > "$out/project.cpio.gz")
  cat "$cache/base.cpio.gz" "$out/project.cpio.gz" > "$out/initrd.gz"
  rm -f "$out/disk.img"
  truncate -s 512M "$out/disk.img"
  list=$(IFS=,; echo "${scen[*]}")
  echo "bench: booting the emulated machine (qemu, tcg, ${AIRBRAKE_BENCH_SMP:-2} CPUs) for: ${scen[*]}"
  Tb=$(tnow)
  set +e
  timeout 280 qemu-system-x86_64 -accel tcg,thread=multi -smp "${AIRBRAKE_BENCH_SMP:-2}" -m 768 -no-reboot \
    -display none -monitor none -serial "file:$out/console.log" \
    -kernel "$cache/vmlinuz" -initrd "$out/initrd.gz" \
    -drive "file=$out/disk.img,format=raw,if=virtio" \
    -append "console=ttyS0 quiet panic=-1 bench.scenarios=$list" > "$out/qemu.out" 2>&1
  qrc=$?
  set -e
  echo "bench: machine ran $(elapsed "$Tb") s (boot to scenarios: $(sed -n 's/^BENCH-BOOTED \([0-9.]*\).*/\1/p' "$out/console.log" | tr -d '\r') s guest uptime)"
  if [ $qrc -ne 0 ]; then echo "bench: qemu exited $qrc (124 = timeout 280 s)"; cat "$out/qemu.out"; tail -30 "$out/console.log"; exit 2; fi
  grep -q 'BENCH-TAR ok' "$out/console.log" || { echo "bench: the machine did not write its results:"; tail -40 "$out/console.log"; exit 2; }
  mkdir -p "$out/vm"
  tar -xf "$out/disk.img" -C "$out/vm"
  mv "$out/vm/results" "$out/results"
  rm -f "$out/disk.img" "$out/initrd.gz"
  tr -d '\r' < "$out/console.log" | sed -n '/=== BENCH-SCENARIO /,$p' | grep -v '^BENCH-TAR\|reboot: Power' || true
  grc=$(sed -n 's/^BENCH-RC \([0-9]*\).*/\1/p' "$out/console.log" | tr -d '\r')
  [ "$grc" = 0 ] || rc=1
fi

echo "== checks (host)"
args=()
[ "$main" = 1 ] && args+=(--plot)
python3 "$here/check.py" --build "$build" --out "$out" "${args[@]}" "${scen[@]}" || rc=1
echo "bench: total $(elapsed "$T0") s, $([ $rc = 0 ] && echo PASS || echo FAIL)"
exit $rc
