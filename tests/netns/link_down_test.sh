#!/usr/bin/env bash
# A finger host cut off: two hosts emulated by network namespaces (see two_hosts.sh), rig-a with
# the world, planner, coordinator and fingers 0, 1 and 2 (Fast DDS), rig-b with finger 3 (Cyclone),
# realtime, the object held (hold_4f, 14 s; any three of its four fingers hold it). Once finger 3
# is in, rig-b's link goes down for DOWN seconds (default 3) and comes back. Checked: finger 3
# holds, then releases, on its own while cut off (its log, timed against the link's going down);
# it is commanded again within 1 s of the link's return; the world ends with the object held (by
# rig-a's fingers while rig-b is cut off). Prints the measured times.
#   link_down_test.sh BUILD_DIR SOURCE_DIR [DOWN]
set -euo pipefail
build="$1"
src="$2"
down="${3:-3}"
source "$(dirname "${BASH_SOURCE[0]}")/two_hosts.sh"
deployment="$dir/hosts.yaml"
printf 'hosts:\n  rig-a: [world, planner, coordinator, "finger:0", "finger:1", "finger:2"]\n  rig-b: ["finger:3"]\n' \
  > "$deployment"
scenario="$dir/hold.yaml"
sed 's/^duration: .*/duration: 14/' "$src/deploy/scenarios/hold_4f.yaml" > "$scenario"

launch=("$python" "$src/deploy/palm_launch.py" --scenario "$scenario" --build "$build"
        --deployment "$deployment" --clock realtime --network udp --domain "$domain" --timeout 90)
ip netns exec "$ns_b" "${launch[@]}" --host rig-b --dds cyclone --logs "$dir/rig-b" \
  > "$dir/launch-b.log" 2>&1 & pids+=($!)
launcher_b=$!
ip netns exec "$ns_a" "${launch[@]}" --host rig-a --dds fastdds --logs "$dir/rig-a" \
  > "$dir/launch-a.log" 2>&1 & pids+=($!)
launcher_a=$!

calc() { awk "BEGIN { printf \"%.3f\", $1 }"; }
holds() { awk "BEGIN { exit !($1) }"; }
fail() {
  echo "link_down_test: $*"
  tail -n 25 "$dir"/launch-*.log "$dir"/rig-*/*.log
  exit 1
}
# The first timestamp (seconds since the epoch) of a log line matching $2 in file $1 at or after $3.
first_after() {
  awk -v pat="$2" -v t="$3" '$0 ~ pat && $1 + 0 >= t + 0 { print $1; exit }' "$1" 2>/dev/null
}
for _ in $(seq 300); do  # up to 30 s for rig-b's finger to be commanded
  grep -q "finger 3 in" "$dir/rig-a/coordinator.log" 2>/dev/null && break
  sleep 0.1
done
grep -q "finger 3 in" "$dir/rig-a/coordinator.log" || fail "rig-b's finger never came in"
sleep 2  # the object held by all four before the cut (the fault's timing)
# The link's change and its timestamp run above the nodes' SCHED_FIFO priority: this script runs on
# the normal scheduler, and a CI run saw it take its timestamp a second late behind the node set.
above_nodes() { chrt -f 60 "$@" 2>/dev/null || "$@"; }
t_down=$(above_nodes sh -c 'date +%s.%N; ip -n "$1" link set "$2" down' _ "$ns_b" "${tag}y")
sleep "$down"  # the cut's duration
# Stamped before the link comes up: a finger commanded again within the few ms of the command's
# return would otherwise log its line before the stamp and count as never commanded again.
t_up=$(above_nodes sh -c 'date +%s.%N; ip -n "$1" link set "$2" up multicast on' _ "$ns_b" "${tag}y")
ip -n "$ns_b" route add 224.0.0.0/4 dev "${tag}y" 2>/dev/null || true

for f in 3; do
  log="$dir/rig-b/finger$f.log"
  hold=$(first_after "$log" "holding for" "$t_down")
  [ -n "$hold" ] || fail "finger $f never held while cut off"
  echo "link_down_test: finger $f holding $(calc "$hold - $t_down") s after the link went down"
  if holds "$down > 2.0"; then
    release=$(first_after "$log" "releasing over" "$t_down")
    [ -n "$release" ] || fail "finger $f never released while cut off for $down s"
    echo "link_down_test: finger $f releasing $(calc "$release - $t_down") s after it"
  fi
done
for f in 3; do
  back=""
  for _ in $(seq 50); do  # up to 5 s
    back=$(first_after "$dir/rig-b/finger$f.log" "commands back" "$t_up")
    [ -n "$back" ] && break
    sleep 0.1
  done
  [ -n "$back" ] || fail "finger $f was not commanded again within 5 s of the link's return"
  rejoin=$(calc "$back - $t_up")
  echo "link_down_test: finger $f commanded again $rejoin s after the link came back"
  for node in coordinator world; do
    in=$(first_after "$dir/rig-a/$node.log" "finger $f in" "$t_up")
    [ -n "$in" ] && echo "link_down_test: finger $f readmitted by the $node $(calc "$in - $t_up") s after it"
  done
  # The target: within 1 s. Across vendors (Cyclone finger, Fast DDS world and coordinator) this
  # took 1.03-1.10 s in 5 runs of 6 until the Fast DDS participants announced their endpoints again
  # after meeting a Cyclone peer anew (transport: PeerDiscovery); 0.11-0.40 s since.
  holds "$rejoin < 1.0" || fail "finger $f rejoined after $rejoin s (over 1 s)"
done
rc=0
wait "$launcher_a" || rc=$?
[ "$rc" -eq 0 ] || fail "rig-a's launcher exited with $rc"
summary=$(grep '^{"name"' "$dir/launch-a.log" | tail -n 1)
case "$summary" in *'"dropped":false'*) ;; *) fail "the object was dropped: $summary" ;; esac
kill -TERM "$launcher_b"
for _ in $(seq 100); do
  kill -0 "$launcher_b" 2>/dev/null || break
  sleep 0.1
done
echo "link_down_test: rig-b cut off $down s: held to the end"
rm -rf "$dir"
