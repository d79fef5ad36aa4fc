# Experiment 1, second sub-case (paper Sec. III; Fig. 7b) with the model-predictive high level:
# iLQG over a horizon of ten steps (paper Sec. II) instead of PD; grab, then track sinusoids in
# x, y and theta at once.
name: exp2_sine_pose_ilqg
duration: 4.0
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
  kind: ilqg
reference:
  kind: sinusoid
  pose: [0.0, 0.0, 0.0]
  start_time: 1.0
  ramp_time: 0.5
  amplitude: [0.008, 0.006, 0.25]
  frequency: [0.6, 0.8, 0.5]
  phase: [0.0, 0.0, 0.0]
measures:
  settle_time: 1.0
coordinator:
  free_damping: 3.0
  qp: {min_normal_force: 1.0}
  contact_point: {blend: 0.6}
