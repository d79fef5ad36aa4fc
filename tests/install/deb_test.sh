#!/usr/bin/env bash
# The Debian packages made by CPack (`cpack -G DEB`), checked as dpkg sees them and run from a
# scratch root they are unpacked into (`dpkg -x`, outside the source and build trees):
#   1. palm's Depends (from dpkg-shlibdeps) name the DDS vendors' and the other libraries the
#      executables link; its conffiles are the settings under /etc/palm; its postinst makes the
#      system user palm; palm-dev holds the CMake package;
#   2. the unpacked node set (palm_launch from the root's /usr/bin, hold_4f shortened, Cyclone,
#      lockstep, 127.0.0.1 only, a domain of this run) holds the object;
#   3. the package's systemd units pass `systemd-analyze verify --root` on the unpacked root.
# Usage: deb_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/palm_deb_XXXXXX")
domain=$(( 100 + ($$ + 53) % 120 ))
trap 'rm -rf "$tmp"' EXIT
fail() { echo "deb_test: FAIL: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$tmp/pkg" > "$tmp/cpack.log" 2>&1) || { cat "$tmp/cpack.log"; fail "cpack -G DEB"; }
deb=$(ls "$tmp"/pkg/palm_*.deb)
dev=$(ls "$tmp"/pkg/palm-dev_*.deb)
echo "deb_test: $(basename "$deb") $(du -h "$deb" | cut -f1), $(basename "$dev") $(du -h "$dev" | cut -f1)"

# 1. What dpkg sees.
depends=$(dpkg-deb -f "$deb" Depends)
echo "deb_test: Depends: $depends"
for lib in libfastrtps2.9 libddsc0debian libyaml-cpp0.7 libnlopt0 libtinyxml2-9 libssl3 libzstd1 python3-yaml adduser; do
  [[ ",$depends," == *"$lib"* ]] || fail "Depends lacks $lib"
done
dpkg-deb --ctrl-tarfile "$deb" | tar -x -C "$tmp" ./conffiles ./postinst ./postrm
for f in /etc/palm/palm.env /etc/palm/plant.env /etc/palm/scenario.yaml /etc/palm/deployment.yaml \
         /etc/security/limits.d/palm.conf; do
  grep -qx "$f" "$tmp/conffiles" || fail "not a conffile: $f"
done
grep -q "adduser --system" "$tmp/postinst" || fail "postinst makes no system user"
sh -n "$tmp/postinst" && sh -n "$tmp/postrm" || fail "maintainer scripts do not parse"
dpkg-deb -c "$dev" > "$tmp/dev.list"
dpkg-deb -c "$deb" > "$tmp/deb.list"
grep -q "usr/lib/cmake/palm/palmConfig.cmake" "$tmp/dev.list" || fail "palm-dev has no palmConfig.cmake"
if grep -q "usr/include/" "$tmp/deb.list"; then fail "palm carries headers (palm-dev's)"; fi

# 2. The unpacked node set.
root="$tmp/root"
dpkg -x "$deb" "$root"
for f in usr/bin/palm_world usr/bin/palm_finger usr/share/palm/dds/palm_qos.xml etc/palm/palm.env \
         usr/lib/systemd/system/palm-finger@.service; do
  [ -e "$root/$f" ] || fail "not in the package: /$f"
done
grep -q "^ExecStart=/usr/bin/palm_finger --id %i" "$root/usr/lib/systemd/system/palm-finger@.service" ||
  fail "palm-finger@.service does not start /usr/bin/palm_finger"
grep -q "^EnvironmentFile=/etc/palm/palm.env" "$root/usr/lib/systemd/system/palm-world.service" ||
  fail "palm-world.service does not read /etc/palm/palm.env"
for exe in "$root"/usr/bin/palm_*; do
  if grep -qF "$src" "$exe"; then fail "$exe carries the source tree's path $src"; fi
done
sed 's/^duration: .*/duration: 3.0/' "$root/usr/share/palm/scenarios/hold_4f.yaml" > "$tmp/hold.yaml"
mkdir "$tmp/run"
(cd "$tmp/run" && env -u PALM_SHARE_DIR "$root/usr/bin/palm_launch" --scenario "$tmp/hold.yaml" \
   --dds cyclone --clock lockstep --domain "$domain" --network loopback --logs "$tmp/logs" \
   --timeout 120 > "$tmp/launch.out" 2>&1) || { cat "$tmp/launch.out"; tail -n 5 "$tmp"/logs/*.log; fail "palm_launch"; }
"$python" "$src/tests/support/world_held.py" "$tmp/logs/world.out" 600 "deb_test: unpacked set" ||
  { cat "$tmp/launch.out"; fail "the unpacked set did not hold"; }

# 3. The package's units against the unpacked root, with this machine's own system units (the
#    targets they order against) and shell beside them, as on a host.
cp -rn /usr/lib/systemd/system/. "$root/usr/lib/systemd/system/"
mkdir -p "$root/bin"
cp /bin/sh "$root/bin/sh"
(cd "$tmp" && systemd-analyze verify --man=no --root="$root" palm.target palm-world.service \
   palm-planner.service palm-coordinator@1.service palm-finger@2.service palm-record.service) \
   > "$tmp/verify.log" 2>&1 || { cat "$tmp/verify.log"; fail "systemd-analyze verify --root"; }
if [ -s "$tmp/verify.log" ]; then cat "$tmp/verify.log"; fail "systemd-analyze verify printed warnings"; fi
echo "deb_test: systemd-analyze verify --root: 6 units clean"
echo "deb_test: PASS"
