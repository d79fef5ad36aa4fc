# Four fingers grab the object from random starting positions and hold it at the zero pose. Used by
# the multi-process tests: fingers join and leave while the object is held (any three of the four
# can hold it).
name: hold_4f
duration: 30.0
time_step: 0.005
seed: 11
world:
  gravity: 9.81
  initial_pose: [0.0, 0.0, 0.0]
  object:
    mass: 0.5
    inertia: 6.25e-4
    shape: {kind: circle, radius: 0.05}
  support: {until_contacts: 3, max_time: 1.0}
hand:
  count: 4
  first_angle: 0.7854
  standoff: 0.0
  start_offset: 0.02
  start_clearance: 0.005
  finger:
    mass: 0.05
    radius: 0.005
    max_force: 20.0
planner:
  kind: pd
  # rotational gains sized for J = 6.25e-4 kg m^2 at 5 ms: kd dt / J = 0.64 (the defaults give
  # 3.2 > 2, an angle loop that fingers whose torques arrive a step late, as a servo bus's do,
  # cannot hold)
  pd: {kp: [400.0, 400.0, 1.0], kd: [40.0, 40.0, 0.08]}
reference:
  kind: hold
  pose: [0.0, 0.0, 0.0]
measures:
  settle_time: 1.0
coordinator:
  free_damping: 3.0
  qp: {min_normal_force: 1.0}
  contact_point: {blend: 0.6}
