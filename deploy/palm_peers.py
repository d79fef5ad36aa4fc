#!/usr/bin/python3
"""palm_peers: the unicast peer list of a deployment file, for --network unicast.

A deployment file names the nodes of each host and, for discovery without multicast, each host's
address:

    hosts:
      rig-a: [world, planner, coordinator, finger:0, finger:1]
      rig-b: [finger:2, finger:3]
    addresses:
      rig-a: 10.0.0.1
      rig-b: 10.0.0.2

Every node of the set then gets every host's address (its own host's too) as --peers: Cyclone's
<Peers> and Fast DDS's initial peers (deploy/dds/cyclone-unicast.xml, palm.participant.unicast).
Prints the list (ADDR,ADDR), or with --env the line PALM_PEERS=ADDR,ADDR for /etc/palm/palm.env.
"""

import argparse
import ipaddress
import sys

import yaml


def peers(deployment, path="the deployment file"):
    """Every host's address, in the order of `hosts`; raises ValueError naming what is wrong."""
    if not isinstance(deployment, dict) or not isinstance(deployment.get("hosts"), dict):
        raise ValueError(f"{path}: expected a mapping with 'hosts'")
    addresses = deployment.get("addresses")
    if not isinstance(addresses, dict):
        raise ValueError(f"{path}: no 'addresses' (each host's IPv4 address, for unicast discovery)")
    unknown = sorted(set(addresses) - set(deployment["hosts"]))
    if unknown:
        raise ValueError(f"{path}: addresses: unknown host(s) {', '.join(unknown)}")
    result = []
    for host in deployment["hosts"]:
        if host not in addresses:
            raise ValueError(f"{path}: addresses: no address for host '{host}'")
        try:
            address = str(ipaddress.IPv4Address(str(addresses[host])))
        except ipaddress.AddressValueError:
            raise ValueError(f"{path}: addresses.{host}: '{addresses[host]}' is not an IPv4 address") from None
        if address not in result:
            result.append(address)
    return result


def load(path):
    try:
        with open(path) as f:
            return yaml.safe_load(f)
    except (OSError, yaml.YAMLError) as e:
        raise ValueError(f"cannot read the deployment file {path}: {e}") from None


def main(argv):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--deployment", required=True, help="deployment file with hosts and addresses")
    p.add_argument("--env", action="store_true", help="print PALM_PEERS=... (a line of /etc/palm/palm.env)")
    a = p.parse_args(argv)
    try:
        line = ",".join(peers(load(a.deployment), a.deployment))
    except ValueError as e:
        print(f"palm_peers: {e}", file=sys.stderr)
        return 2
    print(f"PALM_PEERS={line}" if a.env else line)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
