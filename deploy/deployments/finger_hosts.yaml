# A deployment of hold_4f (or any four-finger scenario) with the four fingers in one finger host on
# rig-b: one palm_finger process, each finger still its own DDS participant. Run on each host
#   deploy/palm_launch.py --scenario deploy/scenarios/hold_4f.yaml --network default \
#       --deployment deploy/deployments/finger_hosts.yaml --host <this host>
# Nodes: world, planner, coordinator, finger:<id> (a process of its own), fingers:<id>,<id>,...
# (a finger host running those fingers).
hosts:
  rig-a: [world, planner, coordinator]
  rig-b: ["fingers:0,1,2,3"]
addresses:
  rig-a: 192.168.10.1
  rig-b: 192.168.10.2
