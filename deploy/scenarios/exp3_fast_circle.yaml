# Fig. 6d: grab from random starts, then push the object round a fast circle (1.5 rev/s, 1 cm
# radius) while keeping it horizontal; the force split of Fig. 6a-c is measured on this run.
name: exp3_fast_circle
duration: 3.5
time_step: 0.005
seed: 7
world:
  gravity: 9.81
  initial_pose: [0.004, -0.003, 0.05]
  object:
    mass: 0.5
    inertia: 6.25e-4
    shape: {kind: circle, radius: 0.05}
  support: {until_contacts: 3, max_time: 1.0}
hand:
  count: 3
  first_angle: 1.5708
  standoff: 0.0
  start_offset: 0.02
  start_clearance: 0.005
  finger:
    mass: 0.05
    radius: 0.005
    max_force: 20.0
planner:
  kind: pd
reference:
  kind: circle
  pose: [0.0, 0.0, 0.0]
  start_time: 1.0
  ramp_time: 0.5
  radius: 0.01
  circle_frequency: 1.5
measures:
  settle_time: 1.0
coordinator:
  free_damping: 3.0
  qp: {min_normal_force: 1.0}
  contact_point: {blend: 0.6}
