# 5-finger variant of exp4_rotation.yaml. Experiment 2 (paper Sec. III; Fig. 8): grab, then rotate the object continuously at a constant
# angular velocity with its centre held fixed; the fingers regrasp as they reach the edges of
# their workspaces (break contact, move back, touch down near the workspace centre).
name: exp4_rotation_5f
duration: 6.5
time_step: 0.005
seed: 7
world:
  gravity: 9.81
  initial_pose: [0.004, -0.003, 0.05]
  object:
    mass: 0.5
    inertia: 6.25e-4
    shape: {kind: circle, radius: 0.05}
  support: {until_contacts: 5, max_time: 1.0}
hand:
  count: 5
  first_angle: 1.5708
  standoff: 0.0
  start_offset: 0.01
  start_clearance: 0.005
  finger:
    mass: 0.05
    radius: 0.005
    max_force: 20.0
planner:
  kind: pd
  # rotational gains sized for J = 6.25e-4 kg m^2 at 5 ms: kd dt / J = 0.64 (the defaults,
  # 0.4 N m s/rad, give 3.2 > 2 and the angle loop oscillates when a finger lets go)
  pd: {kp: [400.0, 400.0, 1.0], kd: [40.0, 40.0, 0.08]}
reference:
  kind: rotation
  pose: [0.0, 0.0, 0.0]
  start_time: 1.0
  ramp_time: 0.5
  angular_velocity: 3.0
measures:
  settle_time: 1.5
coordinator:
  free_damping: 3.0
  break_hold_steps: 8
  edge_margin: 0.015
  # a lower bound; force closure decides: three contacts hold the object while two regrasp
  # (with four, one finger at a time cannot keep up with 3 rad/s and the reference slows)
  min_holding_contacts: 3
  break_lift: 0.005
  lift_off_force: 2.0
  settle_steps: 5
  # each finger works +-15 mm of surface around its contact target, and a finger on its way
  # back keeps 1 cm clear of the surface until it approaches again (without them, 4 and 5
  # fingers slide into each other's sectors and returning fingers knock the object)
  travel_limit: 0.015
  clearance: 0.01
  qp: {min_normal_force: 1.0}
  contact_point: {blend: 0.6}
