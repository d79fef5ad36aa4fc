# Two emulated hosts for the netns tests (sourced): network namespaces "$ns_a" and "$ns_b" that
# the test creates and removes, joined by a veth pair with multicast (or without:
# two_hosts_multicast=off), traffic only inside them; addresses 10.203.$net.1 and .2.
# Sets tag, ns_a, ns_b, domain, dir, pids; the EXIT trap ends every process in pids by PID, then
# every process left in the namespaces, and deletes them.

tag="palm$$"
ns_a="${tag}a"
ns_b="${tag}b"
net=$(( $$ % 250 ))
domain=$(( 1 + $$ % 200 ))
dir=$(mktemp -d "${TMPDIR:-/tmp}/palm_netns_XXXXXX")
pids=()
python="${PALM_PYTHON3:-/usr/bin/python3}"  # Debian's interpreter, as the tests' (CMake's PALM_PYTHON3)

two_hosts_cleanup() {
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null || true; done
  for _ in $(seq 50); do  # up to 5 s for a clean stop
    alive=0
    for p in "${pids[@]}"; do kill -0 "$p" 2>/dev/null && alive=1; done
    [ "$alive" -eq 0 ] && break
    sleep 0.1
  done
  for p in "${pids[@]}"; do kill -KILL "$p" 2>/dev/null || true; done
  for ns in "$ns_a" "$ns_b"; do
    for p in $(ip netns pids "$ns" 2>/dev/null); do kill -KILL "$p" 2>/dev/null || true; done
    ip netns del "$ns" 2>/dev/null || true
  done
}
trap two_hosts_cleanup EXIT

if [ "$(id -u)" -ne 0 ] || ! command -v ip > /dev/null; then
  echo "$(basename "$0"): skipped: needs root and iproute2 for ip netns"
  exit 77
fi

ip netns add "$ns_a"
ip netns add "$ns_b"
ip link add "${tag}x" type veth peer name "${tag}y"
ip link set "${tag}x" netns "$ns_a"
ip link set "${tag}y" netns "$ns_b"
ip -n "$ns_a" addr add "10.203.$net.1/24" dev "${tag}x"
ip -n "$ns_b" addr add "10.203.$net.2/24" dev "${tag}y"
for ns in "$ns_a" "$ns_b"; do
  ip -n "$ns" link set lo up
done
# two_hosts_multicast=off (set before sourcing): a network without multicast, the links' MULTICAST
# flag off and no multicast route (a sender to 239.255.0.1 gets ENETUNREACH).
if [ "${two_hosts_multicast:-on}" = off ]; then
  ip -n "$ns_a" link set "${tag}x" up multicast off
  ip -n "$ns_b" link set "${tag}y" up multicast off
  for ns in "$ns_a" "$ns_b"; do ip -n "$ns" link set lo multicast off; done
else
  ip -n "$ns_a" link set "${tag}x" up multicast on
  ip -n "$ns_b" link set "${tag}y" up multicast on
  ip -n "$ns_a" route add 224.0.0.0/4 dev "${tag}x"
  ip -n "$ns_b" route add 224.0.0.0/4 dev "${tag}y"
fi
