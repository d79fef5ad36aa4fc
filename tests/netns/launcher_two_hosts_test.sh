#!/usr/bin/env bash
# The launcher's multi-host deployment, in realtime, on two hosts emulated by network namespaces
# (see two_hosts.sh): the same palm_launch.py command with deploy/deployments/two_hosts.yaml on
# each host, --host rig-a (world, planner, coordinator, fingers 0 and 1, Fast DDS) and --host rig-b
# (fingers 2 and 3, Cyclone DDS), the demo scenario: finger 3 joins at 2.5 s and finger 1 leaves at
# 4.5 s while the object turns. The world must finish with the object held, use both changes, and
# each launcher must leave no process behind (rig-b's is stopped with SIGTERM once the world ended).
#   launcher_two_hosts_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
src="$2"
scenario="$src/deploy/scenarios/demo_rotation.yaml"
deployment="$src/deploy/deployments/two_hosts.yaml"
source "$(dirname "${BASH_SOURCE[0]}")/two_hosts.sh"

launch=("$python" "$src/deploy/palm_launch.py" --scenario "$scenario" --build "$build"
        --deployment "$deployment" --clock realtime --network udp --domain "$domain" --timeout 90)
ip netns exec "$ns_b" "${launch[@]}" --host rig-b --dds cyclone --logs "$dir/rig-b" \
  > "$dir/launch-b.log" 2>&1 & pids+=($!)
launcher_b=$!
rc=0
timeout 120 ip netns exec "$ns_a" "${launch[@]}" --host rig-a --dds fastdds --logs "$dir/rig-a" \
  > "$dir/launch-a.log" 2>&1 || rc=$?

fail() {
  echo "launcher_two_hosts_test: $*"
  tail -n 30 "$dir"/launch-*.log "$dir"/rig-*/*.log
  exit 1
}
[ "$rc" -eq 0 ] || fail "rig-a's launcher exited with $rc"
summary=$(grep '^{"name"' "$dir/launch-a.log" | tail -n 1)
[ -n "$summary" ] || fail "no summary from the world"
case "$summary" in *'"dropped":false'*) ;; *) fail "the object was dropped: $summary" ;; esac
grep -q "finger 3 in" "$dir/rig-a/world.log" || fail "the world never used finger 3 (joined on rig-b)"
grep -q "finger 1 out" "$dir/rig-a/world.log" || fail "the world never let finger 1 go (left on rig-a)"
grep -q "finger 2 in" "$dir/rig-a/coordinator.log" || fail "the coordinator never used finger 2"

# rig-a's launcher stopped its nodes when the world ended; rig-b's stops its own on SIGTERM.
[ -z "$(ip netns pids "$ns_a")" ] || fail "rig-a's launcher left processes: $(ip netns pids "$ns_a")"
kill -TERM "$launcher_b"
for _ in $(seq 100); do  # the nodes' grace period is 3 s
  kill -0 "$launcher_b" 2>/dev/null || break
  sleep 0.1
done
! kill -0 "$launcher_b" 2>/dev/null || fail "rig-b's launcher did not stop on SIGTERM"
[ -z "$(ip netns pids "$ns_b")" ] || fail "rig-b's launcher left processes: $(ip netns pids "$ns_b")"
turns=$(printf '%s' "$summary" | sed -n 's/.*"turns":\([-0-9.e]*\).*/\1/p')
echo "launcher_two_hosts_test: held through a join on rig-b and a leave on rig-a, $turns turns"
rm -rf "$dir"
