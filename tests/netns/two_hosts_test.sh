#!/usr/bin/env bash
# Two emulated hosts: network namespaces that this test creates (and removes), joined by a veth
# pair, traffic only inside them. Host A runs palm_world (Fast DDS), palm_planner and
# palm_coordinator; host B runs the three fingers (Cyclone DDS), all on the "udp" network profile
# (multicast discovery on the veth, no shared memory). The lockstep run must equal the in-process
# run bit for bit, as it does on one host.
#   two_hosts_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
src="$2"
scenario="$src/deploy/scenarios/exp1_grab_sine_angle.yaml"
source "$(dirname "${BASH_SOURCE[0]}")/two_hosts.sh"

"$build/bin/palm_run" --scenario "$scenario" --record "$dir/inprocess.csv" --quiet > /dev/null

common=(--config "$scenario" --domain "$domain" --clock lockstep --network udp)
ip netns exec "$ns_a" "$build/bin/palm_planner" "${common[@]}" --dds fastdds \
  > "$dir/planner.log" 2>&1 & pids+=($!)
ip netns exec "$ns_a" "$build/bin/palm_coordinator" "${common[@]}" --dds fastdds \
  > "$dir/coordinator.log" 2>&1 & pids+=($!)
for i in 0 1 2; do
  ip netns exec "$ns_b" "$build/bin/palm_finger" --id "$i" "${common[@]}" --dds cyclone \
    > "$dir/finger$i.log" 2>&1 & pids+=($!)
done
rc=0
timeout 120 ip netns exec "$ns_a" "$build/bin/palm_world" "${common[@]}" --dds fastdds \
  --start-timeout 30 --record "$dir/world.csv" > "$dir/world.log" 2>&1 || rc=$?
if [ "$rc" -ne 0 ]; then
  echo "two_hosts_test: palm_world exited with $rc"
  tail -n 20 "$dir"/*.log
  exit 1
fi
# The object's state columns (x .. omega), every step, compared exactly.
if ! diff <(cut -d, -f2-8 "$dir/inprocess.csv") <(cut -d, -f2-8 "$dir/world.csv") > "$dir/diff.txt"; then
  echo "two_hosts_test: the two-host run differs from the in-process run:"
  head -n 5 "$dir/diff.txt"
  exit 1
fi
steps=$(( $(wc -l < "$dir/world.csv") - 1 ))
echo "two_hosts_test: $steps steps across two namespaces equal the in-process run"
rm -rf "$dir"
