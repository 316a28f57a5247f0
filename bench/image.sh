#!/usr/bin/env bash
# Builds (once) the base of the bench's emulated machine, from Debian packages
# only, into the cache:
#   $CACHE/vmlinuz          the kernel of Debian's linux-image-amd64 (apt-get download + dpkg-deb -x)
#   $CACHE/base.cpio.gz     initramfs: busybox-static, can-utils, iproute2's ip, util-linux's chrt,
#                           their shared libraries (per ldd) and the kernel modules
#                           can, can-raw, can-dev, vcan, virtio_pci, virtio_blk (+ dependencies)
#   $CACHE/kernel-version   the package it came from
# The project's own binaries are NOT in it: run.sh appends them as a second
# cpio archive on every run (the kernel unpacks concatenated archives), so a
# rebuild of airbrake never rebuilds this image.
#   bash bench/image.sh [--print-cache]
# Cache: $AIRBRAKE_BENCH_CACHE or ~/.cache/airbrake-bench, then v<IMAGE_VERSION>/.
# Delete it to rebuild.
set -euo pipefail
# Bump IMAGE_VERSION when the contents below change: a new cache directory.
IMAGE_VERSION=2
cache=${AIRBRAKE_BENCH_CACHE:-$HOME/.cache/airbrake-bench}/v$IMAGE_VERSION
if [ "${1:-}" = "--print-cache" ]; then echo "$cache"; exit 0; fi
if [ -s "$cache/base.cpio.gz" ] && [ -s "$cache/vmlinuz" ]; then
  exit 0
fi
for t in cpio busybox candump ip chrt dpkg-deb apt-get; do
  command -v "$t" >/dev/null || { echo "bench image: '$t' missing (bash tools/setup.sh installs .ci/packages)" >&2; exit 1; }
done
[ -x /bin/busybox ] || { echo "bench image: /bin/busybox missing (apt-get install busybox-static)" >&2; exit 1; }
t0=$(date +%s.%N)
mkdir -p "$cache"
work=$(mktemp -d "$cache/build.XXXXXX")
trap 'rm -rf "$work"' EXIT

# ---- kernel: the package linux-image-amd64 depends on, unpacked, not installed
kpkg=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: \(linux-image-[0-9].*-amd64\)$/\1/p' | head -1)
if [ -z "$kpkg" ]; then
  apt-get update -qq
  kpkg=$(apt-cache depends linux-image-amd64 | sed -n 's/^ *Depends: \(linux-image-[0-9].*-amd64\)$/\1/p' | head -1)
fi
[ -n "$kpkg" ] || { echo "bench image: apt-cache knows no linux-image-amd64 dependency" >&2; exit 1; }
echo "bench image: downloading $kpkg (about 70 MB, once)"
(cd "$work" && apt-get download -q "$kpkg" 2>&1 | grep -v 'unsandboxed' || true)
deb=$(ls "$work"/"$kpkg"_*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || { echo "bench image: apt-get download $kpkg failed" >&2; exit 1; }
dpkg-deb -x "$deb" "$work/k"
kver=${kpkg#linux-image-}
moddir="$work/k/lib/modules/$kver/kernel"
[ -d "$moddir" ] || { echo "bench image: $kpkg has no lib/modules/$kver" >&2; exit 1; }

# ---- initramfs tree
r="$work/root"
mkdir -p "$r"/{bin,sbin,usr/bin,usr/sbin,lib64,lib/x86_64-linux-gnu,mod,proc,sys,dev,tmp,out}
cp /bin/busybox "$r/bin/busybox"
tools=(candump cansend canplayer cangen cansequence)
for b in "${tools[@]}"; do cp "$(command -v "$b")" "$r/usr/bin/"; done
cp "$(command -v ip)" "$r/usr/sbin/ip"
copy_libs() {  # copy the shared libraries ldd lists for each argument
  local f lib
  for f in "$@"; do
    while read -r lib; do
      [ -n "$lib" ] && [ -f "$lib" ] || continue
      case "$lib" in
        /lib64/*) cp -L "$lib" "$r/lib64/" ;;
        *) cp -L "$lib" "$r/lib/x86_64-linux-gnu/" ;;
      esac
    done < <(ldd "$f" 2>/dev/null | grep -o '/[^ ]*')
  done
}
copy_libs "$r"/usr/bin/* "$r/usr/sbin/ip"

# modules, dependencies first (read from each .ko's modinfo 'depends=')
declare -A seen=()
order=()
modpath() { find "$moddir" -name "$1.ko" -o -name "$(echo "$1" | tr _ -).ko" | head -1; }
addmod() {
  local m=$1 p d
  [ -n "${seen[$m]:-}" ] && return 0
  seen[$m]=1
  p=$(modpath "$m")
  [ -n "$p" ] || { echo "bench image: module $m not in $kpkg" >&2; exit 1; }
  for d in $(grep -a -o 'depends=[^[:cntrl:]]*' "$p" | head -1 | sed 's/^depends=//' | tr , ' '); do addmod "$d"; done
  cp "$p" "$r/mod/"
  order+=("$(basename "$p")")
}
for m in can can-raw can-dev vcan virtio_pci virtio_blk; do addmod "$m"; done
printf '%s\n' "${order[@]}" > "$r/mod/order"

cp "$work/k/boot/vmlinuz-$kver" "$work/vmlinuz"
(cd "$r" && find . | cpio -o -H newc --quiet | gzip -1 > "$work/base.cpio.gz")
mv "$work/vmlinuz" "$cache/vmlinuz"
mv "$work/base.cpio.gz" "$cache/base.cpio.gz"
echo "$kpkg" > "$cache/kernel-version"
t1=$(date +%s.%N)
printf 'bench image: built %s (%s, modules: %s) in %.1f s\n' "$cache" "$kpkg" "${order[*]}" "$(awk "BEGIN{print $t1-$t0}")"
