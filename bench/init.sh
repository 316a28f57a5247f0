#!/bin/busybox sh
# shellcheck shell=dash
# /init of the bench's emulated machine (run.sh puts it in the initramfs):
# CAN modules, vcan0 (MTU 72: CAN FD frames too), the scenarios named on the
# kernel command line (bench.scenarios=a,b,c), then everything recorded as a
# tar archive on the raw virtio disk /dev/vda, which run.sh unpacks.
/bin/busybox --install -s /bin
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
for m in $(cat /mod/order); do insmod "/mod/$m" || echo "BENCH: insmod $m failed"; done
if /usr/sbin/ip link add dev vcan0 type vcan && /usr/sbin/ip link set vcan0 mtu 72 && /usr/sbin/ip link set up vcan0; then
  :
else
  echo "BENCH: no vcan0"
fi
scen=$(sed -n 's/.*bench.scenarios=\([^ ]*\).*/\1/p' /proc/cmdline | tr , ' ')
echo "BENCH-BOOTED $(cut -d' ' -f1 /proc/uptime)"
mkdir -p /out/results
# shellcheck disable=SC2086
sh /bench/guest.sh /bench /out/results $scen
echo "BENCH-RC $?"
if (cd /out && tar -cf /dev/vda .); then echo "BENCH-TAR ok"; else echo "BENCH-TAR failed"; fi
sync
poweroff -f
