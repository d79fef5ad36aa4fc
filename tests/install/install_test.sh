#!/usr/bin/env bash
# `cmake --install` into a fresh prefix outside the source tree, then what a host does with it:
#   1. the installed node set (palm_launch from the prefix, hold_4f shortened, Cyclone, lockstep,
#      127.0.0.1 only, a domain of this run) runs from a directory outside the source and build
#      trees and holds the object (read from the world's JSON summary);
#   2. no installed executable carries the source tree's path;
#   3. with its QoS file gone, a node stops with exit code 2 and an error that names the path it
#      tried and what sets it (--share-dir, $PALM_SHARE_DIR);
#   4. another CMake project configured against the prefix finds palm (find_package) and links
#      the level libraries; its program solves a contact-force QP with them;
#   5. the installed systemd units pass `systemd-analyze verify` (their ExecStart= paths are the
#      prefix's), and their command lines, expanded as systemd does from the installed palm.env
#      (tests/install/run_units.py; this run's domain, loopback, lockstep), run a set that holds
#      and a recorder that writes its MCAP file.
# Usage: install_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)
build=$(cd "$1" && pwd)
src=$(cd "$2" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/palm_install_XXXXXX")
prefix="$tmp/prefix"
domain=$(( 100 + $$ % 120 ))
trap 'rm -rf "$tmp"' EXIT
fail() { echo "install_test: FAIL: $*" >&2; exit 1; }

cmake --install "$build" --prefix "$prefix" --strip > "$tmp/install.log" ||
  { cat "$tmp/install.log"; fail "cmake --install"; }
for f in bin/palm_world bin/palm_planner bin/palm_coordinator bin/palm_finger bin/palm_record \
         bin/palm_monitor bin/palm_launch bin/palm_peers share/palm/dds/palm_qos.xml \
         share/palm/dds/cyclone-unicast.xml share/palm/scenarios/hold_4f.yaml \
         share/palm/security/make_pki.sh share/palm/deployments/two_hosts.yaml \
         share/palm/python/palm_proc.py etc/palm/palm.env etc/palm/scenario.yaml \
         lib/systemd/system/palm-finger@.service lib/systemd/system/palm.target \
         lib/cmake/palm/palmConfig.cmake include/palm/coordinator/contact_force_qp.h; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done
[ -x "$prefix/share/palm/security/make_pki.sh" ] || fail "make_pki.sh lost its execute bit"

# 2. No source-tree path compiled into what the prefix runs.
for exe in "$prefix"/bin/palm_*; do
  if grep -qF "$src" "$exe"; then fail "$exe carries the source tree's path $src"; fi
done

# 1. The installed node set, run outside both trees.
sed 's/^duration: .*/duration: 3.0/' "$prefix/share/palm/scenarios/hold_4f.yaml" > "$tmp/hold.yaml"
mkdir "$tmp/run"
(cd "$tmp/run" && env -u PALM_SHARE_DIR "$prefix/bin/palm_launch" --scenario "$tmp/hold.yaml" \
   --dds cyclone --clock lockstep --domain "$domain" --network loopback --logs "$tmp/logs" \
   --timeout 120 > "$tmp/launch.out" 2>&1) || { cat "$tmp/launch.out"; tail -n 5 "$tmp"/logs/*.log; fail "palm_launch"; }
"$python" "$src/tests/support/world_held.py" "$tmp/logs/world.out" 600 "install_test: installed set" ||
  { cat "$tmp/launch.out"; fail "the installed set did not hold"; }

# 3. A missing QoS file: the error names the path and what sets it.
mv "$prefix/share/palm/dds/palm_qos.xml" "$tmp/palm_qos.xml"
rc=0
(cd "$tmp/run" && env -u PALM_SHARE_DIR "$prefix/bin/palm_world" --config "$tmp/hold.yaml" --dds cyclone \
   --domain "$domain" > /dev/null 2> "$tmp/missing.err") || rc=$?
[ "$rc" -eq 2 ] || fail "a missing QoS file: exit code $rc, expected 2"
grep -qF "$prefix/share/palm/dds/palm_qos.xml" "$tmp/missing.err" || { cat "$tmp/missing.err"; fail "the error does not name the path"; }
grep -qF -- "--share-dir" "$tmp/missing.err" && grep -qF 'PALM_SHARE_DIR' "$tmp/missing.err" ||
  { cat "$tmp/missing.err"; fail "the error does not say what sets the path"; }
# ... and $PALM_SHARE_DIR points a node at another share directory.
mkdir -p "$tmp/share/dds"
cp "$tmp/palm_qos.xml" "$src/deploy/dds/cyclone-loopback.xml" "$tmp/share/dds/"
rc=0
(cd "$tmp/run" && PALM_SHARE_DIR="$tmp/share" "$prefix/bin/palm_world" --config "$tmp/hold.yaml" --dds cyclone \
   --domain "$domain" --start-timeout 0.5 > /dev/null 2> "$tmp/env.err") || rc=$?
[ "$rc" -eq 1 ] || { cat "$tmp/env.err"; fail "PALM_SHARE_DIR: exit code $rc, expected 1 (no node set)"; }
mv "$tmp/palm_qos.xml" "$prefix/share/palm/dds/palm_qos.xml"

# 4. find_package(palm) from another project.
cmake -S "$src/tests/install/consumer" -B "$tmp/consumer" -G Ninja -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE=Release > "$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "consumer configure"; }
cmake --build "$tmp/consumer" > "$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "consumer build"; }
"$tmp/consumer/palm_consumer" > "$tmp/consumer.out" || { cat "$tmp/consumer.out"; fail "consumer run"; }
"$python" -c 'import json,sys; r=json.load(open(sys.argv[1])); assert r["ok"] and abs(sum(r["fy"])-1)<2e-4, r' \
  "$tmp/consumer.out" || fail "consumer result $(cat "$tmp/consumer.out")"
echo "install_test: find_package(palm) consumer: $(cat "$tmp/consumer.out")"

# 5. The units.
if command -v systemd-analyze > /dev/null; then
  (cd "$prefix/lib/systemd/system" && systemd-analyze verify --man=no palm.target palm-world.service \
     palm-planner.service palm-coordinator@1.service palm-finger@2.service palm-record.service) \
     > "$tmp/verify.log" 2>&1 || { cat "$tmp/verify.log"; fail "systemd-analyze verify"; }
  if [ -s "$tmp/verify.log" ]; then cat "$tmp/verify.log"; fail "systemd-analyze verify printed warnings"; fi
  echo "install_test: systemd-analyze verify: 6 units clean"
  # ... and their command lines, expanded as systemd does from the installed palm.env (with this
  # run's domain, 127.0.0.1 only, lockstep, the short scenario), run a set that holds and records.
  cat > "$tmp/override.env" <<ENV
PALM_DOMAIN=$domain
PALM_NETWORK=loopback
PALM_CLOCK=lockstep
PALM_SCENARIO=$tmp/hold.yaml
PALM_RECORD_DIR=$tmp/records
ENV
  mkdir "$tmp/records"
  (cd "$tmp/run" && "$python" "$src/tests/install/run_units.py" "$prefix/lib/systemd/system" \
     "$tmp/override.env" 120 palm-world.service palm-planner.service palm-coordinator@1.service \
     palm-finger@0.service palm-finger@1.service palm-finger@2.service palm-finger@3.service \
     palm-record.service > "$tmp/units.out") || { cat "$tmp/units.out"; fail "the units' set"; }
  "$python" "$src/tests/support/world_held.py" "$tmp/units.out" 600 "install_test: the units' command lines" ||
    { cat "$tmp/units.out"; fail "the units' set did not hold"; }
  ls "$tmp"/records/palm-*.mcap > /dev/null 2>&1 || fail "palm-record.service wrote no recording"
else
  fail "systemd-analyze is missing (deploy/install-deps.sh installs systemd)"
fi
echo "install_test: PASS"
