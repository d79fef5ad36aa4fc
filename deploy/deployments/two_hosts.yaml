# An example multi-host deployment of demo_rotation.yaml: run on each host
#   deploy/palm_launch.py --scenario deploy/scenarios/demo_rotation.yaml --network default \
#       --deployment deploy/deployments/two_hosts.yaml --host <this host>
# Without multicast, every host's address gives the unicast peer list (palm_peers):
#   deploy/palm_launch.py ... --network unicast --deployment deploy/deployments/two_hosts.yaml --host <this host>
# Nodes: world, planner, coordinator, finger:<id>, fingers:<id>,<id> (a finger host: finger_hosts.yaml).
hosts:
  rig-a: [world, planner, coordinator, "finger:0", "finger:1"]
  rig-b: ["finger:2", "finger:3"]
addresses:
  rig-a: 192.168.10.1
  rig-b: 192.168.10.2
