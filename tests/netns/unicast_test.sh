#!/usr/bin/env bash
# Discovery without multicast, both vendors mixed, on two hosts emulated by network namespaces
# whose links have multicast switched off and no multicast route (two_hosts.sh with
# two_hosts_multicast=off):
#   1. control: with multicast discovery (--network udp) the world on rig-a never meets finger 2
#      on rig-b; its start report (JSON) names fingers 2 and 3 as missing and sees no participant
#      of rig-b;
#   2. with --network unicast and the peer list taken from the deployment file's addresses
#      (palm_launch --deployment, palm_peers), the same two launcher commands as the README's run
#      hold_4f (shortened to 5 s) in lockstep with --dds mixed on each host: world, fingers 0 and 2
#      on Fast DDS, planner, coordinator, fingers 1 and 3 on Cyclone, so every vendor pairing
#      crosses the link: all 1000 steps run with four fingers and the object is held;
#   3. Fast DDS only, through a Fast DDS Discovery Server on rig-a (ROS_DISCOVERY_SERVER): held;
#   4. the limit of 3: a Cyclone finger on rig-b never meets a Fast DDS world that discovers through
#      the server (its start report misses finger 2 and sees no Cyclone participant).
#   unicast_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build="$1"
src="$2"
two_hosts_multicast=off
source "$(dirname "${BASH_SOURCE[0]}")/two_hosts.sh"

fail() {
  echo "unicast_test: FAIL: $*"
  tail -n 30 "$dir"/*.log "$dir"/rig-*/*.log 2>/dev/null || true
  exit 1
}
for ns in "$ns_a" "$ns_b"; do
  if ip -n "$ns" -o link show | grep -v "LOOPBACK" | grep -q "MULTICAST"; then fail "multicast is on in $ns"; fi
  if [ -n "$(ip -4 -n "$ns" route show table all type multicast)" ] ||
     ip -n "$ns" route get 239.255.0.1 > /dev/null 2>&1; then fail "$ns has a route for multicast"; fi
done

sed 's/^duration: .*/duration: 5.0/' "$src/deploy/scenarios/hold_4f.yaml" > "$dir/hold.yaml"
cat > "$dir/deployment.yaml" <<YAML
hosts:
  rig-a: [world, planner, coordinator, "finger:0", "finger:1"]
  rig-b: ["finger:2", "finger:3"]
addresses:
  rig-a: 10.203.$net.1
  rig-b: 10.203.$net.2
YAML
peers=$("$python" "$src/deploy/palm_peers.py" --deployment "$dir/deployment.yaml")
[ "$peers" = "10.203.$net.1,10.203.$net.2" ] || fail "palm_peers: $peers"

# 1. Control: multicast discovery cannot cross these links.
ip netns exec "$ns_b" "$build/bin/palm_finger" --id 2 --config "$dir/hold.yaml" \
  --dds cyclone --domain "$domain" --clock lockstep --network udp > /dev/null 2> "$dir/control-finger.log" &
pids+=($!)
finger=$!
rc=0
timeout 60 ip netns exec "$ns_a" "$build/bin/palm_world" --config "$dir/hold.yaml" --dds fastdds \
  --domain "$domain" --clock lockstep --network udp --start-timeout 4 > "$dir/control-world.out" \
  2> "$dir/control-world.log" || rc=$?
kill -TERM "$finger"
wait "$finger" || true
[ "$rc" -eq 1 ] || fail "control: the world exited with $rc (expected 1: the set did not come up)"
"$python" - "$dir/control-world.out" <<'PY' || fail "control: start report"
import json, sys
r = [json.loads(l)["palm_world_start"] for l in open(sys.argv[1]) if l.startswith('{"palm_world_start"')][-1]
assert r["timed_out"] and r["network"] == "udp", r
assert r["waiting_for"]["fingers"] == [0, 1, 2, 3], r["waiting_for"]
assert not any(p["name"] == "palm_finger_2" for p in r["seen"]["participants"]), r["seen"]
print("unicast_test: control: multicast discovery did not cross; the world waited for fingers",
      r["waiting_for"]["fingers"])
PY

# 2. Unicast peers from the deployment file, both vendors on both hosts.
launch=("$python" "$src/deploy/palm_launch.py" --scenario "$dir/hold.yaml" --build "$build"
        --deployment "$dir/deployment.yaml" --clock lockstep --network unicast --dds mixed
        --domain "$domain" --timeout 120)
ip netns exec "$ns_b" "${launch[@]}" --host rig-b --logs "$dir/rig-b" > "$dir/launch-b.log" 2>&1 &
pids+=($!)
launcher_b=$!
rc=0
timeout 150 ip netns exec "$ns_a" "${launch[@]}" --host rig-a --logs "$dir/rig-a" > "$dir/launch-a.log" 2>&1 || rc=$?
[ "$rc" -eq 0 ] || fail "rig-a's launcher exited with $rc"
"$python" "$src/tests/support/world_held.py" "$dir/rig-a/world.out" 1000 \
  "unicast_test: mixed vendors, unicast peers, multicast off" || fail "the mixed set without multicast"
stop_launcher() {
  kill -TERM "$1"
  for _ in $(seq 100); do
    kill -0 "$1" 2>/dev/null || break
    sleep 0.1
  done
  ! kill -0 "$1" 2>/dev/null || fail "rig-b's launcher did not stop on SIGTERM"
}
stop_launcher "$launcher_b"

# 3. Fast DDS only, through a Fast DDS Discovery Server on rig-a (ROS_DISCOVERY_SERVER): holds.
ip netns exec "$ns_a" fast-discovery-server -i 0 -l "10.203.$net.1" -p 11811 > "$dir/server.log" 2>&1 &
pids+=($!)
server=$!
export ROS_DISCOVERY_SERVER="10.203.$net.1:11811"
launch=("$python" "$src/deploy/palm_launch.py" --scenario "$dir/hold.yaml" --build "$build"
        --deployment "$dir/deployment.yaml" --clock lockstep --network udp --dds fastdds
        --domain "$domain" --timeout 120)
ip netns exec "$ns_b" "${launch[@]}" --host rig-b --logs "$dir/server-b" > "$dir/server-launch-b.log" 2>&1 &
pids+=($!)
launcher_b=$!
rc=0
timeout 150 ip netns exec "$ns_a" "${launch[@]}" --host rig-a --logs "$dir/server-a" \
  > "$dir/server-launch-a.log" 2>&1 || rc=$?
[ "$rc" -eq 0 ] || fail "Discovery Server: rig-a's launcher exited with $rc"
"$python" "$src/tests/support/world_held.py" "$dir/server-a/world.out" 1000 \
  "unicast_test: Fast DDS only, Discovery Server, multicast off" || fail "the Fast DDS set through the Discovery Server"
stop_launcher "$launcher_b"

# 4. The limit: a Cyclone finger never meets a world that discovers through the server.
ip netns exec "$ns_b" "$build/bin/palm_finger" --id 2 --config "$dir/hold.yaml" \
  --dds cyclone --domain "$domain" --clock lockstep --network udp > /dev/null 2> "$dir/server-finger.log" &
pids+=($!)
finger=$!
rc=0
timeout 60 ip netns exec "$ns_a" "$build/bin/palm_world" --config "$dir/hold.yaml" --dds fastdds \
  --domain "$domain" --clock lockstep --network udp --start-timeout 4 > "$dir/server-world.out" \
  2> "$dir/server-world.log" || rc=$?
kill -TERM "$finger" "$server"
wait "$finger" "$server" || true
[ "$rc" -eq 1 ] || fail "Discovery Server and a Cyclone finger: the world exited with $rc (expected 1)"
"$python" - "$dir/server-world.out" <<'PY' || fail "Discovery Server and a Cyclone finger: start report"
import json, sys
r = [json.loads(l)["palm_world_start"] for l in open(sys.argv[1]) if l.startswith('{"palm_world_start"')][-1]
assert r["timed_out"] and 2 in r["waiting_for"]["fingers"], r["waiting_for"]
assert not any(p["vendor"] == "cyclone" for p in r["seen"]["participants"]), r["seen"]
assert any("Discovery Server" in c for c in r["check"]), r["check"]
print("unicast_test: a Cyclone finger and a Discovery Server world never met (as documented)")
PY
echo "unicast_test: PASS"
rm -rf "$dir"
