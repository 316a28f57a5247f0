#!/usr/bin/env bash
# The Debian package: built by CPack from this build, unpacked into a scratch
# root (dpkg -x, no root rights or chroot needed), and the installed binary
# run with an empty environment from / (away from the source and build
# trees): `airbrake response`, and the offline chain pedal -> replay ->
# compare on the built-in DBC and map. The binary must not name the source
# tree outside its debug information, its data must be where GNUInstallDirs
# puts it, and every package it depends on must be a Debian package present
# here (a fresh Debian 12 with .ci/packages has them).
# Usage: deb.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "$1" && pwd) src=$(cd "$2" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
(cd "$tmp" && cpack -G DEB --config "$build/CPackConfig.cmake" >"$tmp/cpack.txt" 2>&1) ||
  { cat "$tmp/cpack.txt"; exit 1; }
deb=$(ls "$tmp"/airbrake_*_amd64.deb 2>/dev/null || ls "$tmp"/airbrake_*.deb)
echo "package: $(basename "$deb")"
dpkg-deb -c "$deb" | awk '{print $6}' >"$tmp/files"
for f in ./usr/bin/airbrake ./usr/share/airbrake/dbc/airbrake.dbc ./usr/share/airbrake/dbc/airbrake.map \
  ./usr/share/airbrake/vehicles/serial.ini ./usr/share/doc/airbrake/README.md; do
  grep -qx "$f" "$tmp/files" || { echo "missing in the package: $f"; cat "$tmp/files"; exit 1; }
done
deps=$(dpkg-deb -f "$deb" Depends)
echo "depends: $deps"
for p in $(echo "$deps" | tr ',' '\n' | sed 's/(.*)//; s/|.*//' | tr -d ' '); do
  dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q "install ok installed" ||
    { echo "dependency $p is not an installed Debian package here"; exit 1; }
done
root="$tmp/root"
dpkg -x "$deb" "$root"
ab="$root/usr/bin/airbrake"
# nothing of the source tree is compiled in (debug information aside)
objcopy --strip-debug "$ab" "$tmp/ab.nodebug"
if strings -a "$tmp/ab.nodebug" | grep -F -e "$src" -e "$build"; then
  echo "the installed binary names the source or build tree"; exit 1
fi
work="$tmp/run"
mkdir -p "$work"
cd /
env -i "$ab" response >"$tmp/response.txt" || { cat "$tmp/response.txt"; exit 1; }
grep -q "^front " "$tmp/response.txt" && grep -q "^rear " "$tmp/response.txt" || { cat "$tmp/response.txt"; exit 1; }
env -i "$ab" pedal --pedal ramp:at=0.5,time=0.2,level=100,hold=2 --duration 3 --out "$work/in.log" 2>/dev/null
env -i "$ab" replay --in "$work/in.log" --out "$work/out.log" >/dev/null 2>&1
env -i "$ab" compare --measured "$work/out.log" --pedal ramp:at=0.5,time=0.2,level=100,hold=2 >"$tmp/compare.txt" 2>&1 ||
  { cat "$tmp/compare.txt"; exit 1; }
env -i "$ab" dbc show "$root/usr/share/airbrake/dbc/airbrake.dbc" --strict >/dev/null
env -i "$ab" response --vehicle "$root/usr/share/airbrake/vehicles/prototype.ini" >/dev/null
echo "package_deb: installed binary runs response, pedal/replay/compare (built-in DBC) from / with an empty environment"
