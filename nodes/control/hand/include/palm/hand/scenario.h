#pragma once

// A scenario: everything one run of the hand needs (world and object, fingers, the three levels'
// settings, the reference trajectory, timing and the finger join/leave events), as plain config
// structs with defaults, and its YAML loader. SI units throughout (m, kg, s, N, rad); world frame x
// right, y up, gravity along -y.
//
// YAML layout (every key optional unless marked; unknown keys are errors):
//   name: text                       duration: s (required)       time_step: s
//   seed: integer (initial finger positions)
//   world:   gravity, gravity_on_fingers, contact_tolerance, stabilization, finger_restitution,
//            reach_stops (default true: endpoints stop at their linkage's reach),
//            initial_pose: [x, y, theta],
//            object: {mass, inertia, shape: {kind: circle|ellipse|rounded_rectangle, radius,
//                     semi_axis_x, semi_axis_y, half_width, half_height, corner_radius}},
//            support: {until_contacts, max_time}
//   hand:    count (fingers 0..count-1, evenly spaced round the object), first_angle, standoff,
//            finger: {linkage: {l1, l2, l3, l4, extension, ground_length, assembly_branch,
//                     q1_min, q1_max, q4_min, q4_max, tau1_max, tau4_max},
//                     mass, radius, friction, max_force, start_offset, start_clearance,
//                     control: {bounded_newton, pd: {mode: off|torque|impedance, kp, kd}}}
//   fingers: [{id, angle, join_time, leave_time}]   (per-finger overrides; id < hand.count)
//   planner: {kind: pd|ilqg, pd: {kp, kd, derivative_from_velocity, gravity_feedforward,
//             acceleration_feedforward}, ilqg: {horizon, max_iterations, warm_start,
//             weights: {pose, velocity, control, terminal_factor}}}
//   coordinator: {free_damping, break_hold_steps, edge_margin, min_holding_contacts, break_lift,
//                 lift_off_force, settle_steps, estimated_contact_steps, travel_limit, clearance,
//                 reach_margin, break_lead_time, regrasp_time, prediction_horizon,
//                 closure_margin, slow_time, slow_distance, pause_fraction (time_step: the
//                 scenario's), qp: {regularization, wrench_weights, min_normal_force,
//                 friction_coefficient, max_evaluations}, field: {k_e, length_scale, k_s, a, k_k,
//                 break_weight}, contact_point: {lookahead_time, blend}}
//   reference: {kind: hold|sinusoid|circle|rotation, pose, start_time, ramp_time, amplitude,
//               frequency, phase, radius, circle_frequency, angular_velocity, pause_ramp_time}
//   measures: {settle_time, drop_distance}

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "palm/coordinator/coordinator.h"
#include "palm/finger/finger_controller.h"
#include "palm/planner/ilqg_planner.h"
#include "palm/planner/pd_planner.h"
#include "palm/sim/world.h"

namespace palm::hand {

/// Holds the object fixed (a support it rests on) at the start of the run, until enough fingers
/// touch it or a time has passed, whichever comes first.
struct SupportSettings {
  int until_contacts = 0;  // release when this many fingers touch the object; 0: no support, >= 0
  double max_time = 0.0;   // [s] release at the latest at this time, >= 0
};

/// One finger as the scenario describes it.
struct FingerSpec {
  std::uint32_t id = 0;                     // unique finger id
  Eigen::Vector2d base_position{0.0, 0.0};  // [m] joint 1 in the world
  double base_angle = 0.0;                  // [rad] base frame relative to the world
  sim::LinkageParams linkage;               // ModBot geometry and limits (base frame)
  double mass = 0.05;                       // [kg] effective endpoint point mass, > 0
  double radius = 0.005;                    // [m] end-effector sphere radius, > 0
  double friction = std::numeric_limits<double>::infinity();  // Coulomb mu; inf: sticky
  double max_force = 20.0;                     // [N] bound of the commanded endpoint force, > 0
  Eigen::Vector2d initial_position{0.0, 0.0};  // [m] endpoint at the start (world)
  finger::FingerControllerSettings control;    // low level (bounded Newton, joint PD)
  double join_time = 0.0;                      // [s] the finger is added at this time, >= 0
  double leave_time = std::numeric_limits<double>::infinity();  // [s] removed at this time
};

/// Per-finger changes to the layout (YAML `fingers:`).
struct FingerOverride {
  std::uint32_t id = 0;
  double angle = std::numeric_limits<double>::quiet_NaN();      // [rad] NaN: from the layout
  double join_time = 0.0;                                       // [s] >= 0
  double leave_time = std::numeric_limits<double>::infinity();  // [s] > join_time
};

/// How fingers are laid out: `count` fingers, ids 0..count-1, whose workspace centres sit
/// `standoff` beyond the object's surface at angles first_angle + 2 pi i / count about the
/// object's initial centre, each base behind its workspace centre (sim::PlaceFingerBase).
struct HandLayout {
  int count = 3;                // 1..sim::kMaxFingers
  double first_angle = 1.5708;  // [rad] world angle of finger 0
  double standoff = 0.0;        // [m] workspace centre distance beyond the surface
  double start_offset = 0.015;  // [m] random initial endpoint within this of the workspace centre
  double start_clearance = 0.005;  // [m] initial endpoints at least this far from the object
};

/// The reference trajectory of the object (the planner's scenario).
struct ReferenceSettings {
  enum class Kind { kHold, kSinusoid, kCircle, kRotation };
  Kind kind = Kind::kHold;
  Eigen::Vector3d pose{0.0, 0.0, 0.0};  // [m, m, rad] base pose (held before start_time)
  double start_time = 0.0;              // [s] motion starts here, >= 0
  double ramp_time = 0.0;               // [s] amplitude / speed ramps in smoothly over this, >= 0
  Eigen::Vector3d amplitude{0.0, 0.0, 0.0};  // sinusoid amplitude per axis [m, m, rad]
  Eigen::Vector3d frequency{0.0, 0.0, 0.0};  // sinusoid frequency per axis [Hz], >= 0
  Eigen::Vector3d phase{0.0, 0.0, 0.0};      // sinusoid phase per axis [rad]
  double radius = 0.0;                       // circle radius [m], >= 0 (theta held at pose.z)
  double circle_frequency = 0.0;             // circle revolutions per second [Hz]
  double angular_velocity = 0.0;             // rotation: constant omega [rad/s] (x, y held)
  // The planner slows and pauses the reference's phase when the coordinator's grasp feasibility
  // asks (a finger that may not break nearing its reach); its rate changes by at most 1 per this
  // time [s], >= 0 (0: at once).
  double pause_ramp_time = 0.1;
};

/// Settings of the measures computed over a run (RunRecorder).
struct MeasureSettings {
  double settle_time = 1.0;     // [s] tracking errors are measured from this time on, >= 0
  double drop_distance = 0.03;  // [m] position error beyond which the object counts as dropped
};

/// A whole run.
struct Scenario {
  std::string name = "scenario";
  double duration = 1.0;     // [s] simulated time, > 0
  double time_step = 0.005;  // [s] control and integration step (paper: 5 ms), > 0
  std::uint64_t seed = 1;    // random initial finger positions

  sim::WorldConfig world;  // object and contact model (its time_step is set from time_step)
  SupportSettings support;
  HandLayout layout;
  FingerSpec finger_defaults;             // every finger's settings (id, pose, times: unused)
  std::vector<FingerOverride> overrides;  // per-finger changes, ids < layout.count
  std::vector<FingerSpec> fingers;        // resolved by ResolveFingers(), ascending id

  enum class PlannerChoice { kPd, kIlqg };
  PlannerChoice planner = PlannerChoice::kPd;
  planner::PdPlannerSettings pd;
  planner::IlqgPlannerSettings ilqg;

  coordinator::CoordinatorSettings coordinator;
  ReferenceSettings reference;
  MeasureSettings measures;

  /// The finger with this id, or nullptr.
  const FingerSpec* Finger(std::uint32_t id) const;
  /// Throws std::invalid_argument naming the first bad field (scenario-level checks plus the
  /// sim/planner/coordinator/finger settings' own Validate()).
  void Validate() const;
};

/// The physical range of a numeric scenario key (YAML path, "fingers[].id" for the list), checked
/// by the loader: a value outside it is refused with the key, the value and the range. Vectors
/// (initial_pose, kp, ...) have the range for each entry.
struct ConfigRange {
  const char* key;
  double min;
  double max;
  bool open_min;          // (min, max] rather than [min, max]
  const char* unit;       // and notes
  bool infinite = false;  // .inf is taken too (friction: sticky; leave_time: never)
};
/// Every numeric key's range, as the loader checks them (the one table, in scenario.cc).
std::vector<ConfigRange> ConfigRanges();

/// Refuses (std::invalid_argument, "Scenario: the hand cannot carry the object: ...") a scenario
/// whose hand cannot hold its object against gravity at all: fewer than two fingers, fingers whose
/// max_force sum to less than the weight, or, at the fingers' places in the layout (the direction
/// of each finger's start from the object's centre) and with their friction, less upward force in
/// all than the weight (each finger's force within its friction cone about the inward normal and
/// within its max_force). Necessary conditions only: a scenario that passes may still drop.
/// ParseScenario applies it; gravity 0 or a massless object passes.
void CheckCanCarry(const Scenario& sc);

/// Loads a scenario from a YAML file and validates it.
/// The file is read with a size limit (core::kMaxConfigBytes) and without blocking: a device, a
/// FIFO or a directory is refused before reading.
/// @throws std::invalid_argument "FILE: KEY: reason" for a missing file, one that is not a regular
///         file or too large, malformed YAML, an unknown key, a value of the wrong type or out of
///         its range (ConfigRanges()), or an unknown finger id.
Scenario LoadScenario(const std::string& path);
/// As LoadScenario, from YAML text; `source` names it in error messages.
Scenario ParseScenario(const std::string& yaml_text, const std::string& source);

/// Fills scenario->fingers from the layout, the finger defaults and the overrides: bases placed by
/// sim::PlaceFingerBase, initial endpoints drawn (seeded) near the workspace centres and clear of
/// the object. @throws std::invalid_argument for a bad layout or linkage.
void ResolveFingers(Scenario* scenario);
/// Re-lays out the hand with `n` evenly spaced fingers (the runner's --fingers); overrides of ids
/// >= n are dropped. @throws std::invalid_argument for n out of 1..sim::kMaxFingers.
void ResizeHand(Scenario* scenario, int n);

/// The reference at time t [s] (pose, velocity, acceleration), deterministic and analytic.
struct ReferenceSample {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};
ReferenceSample SampleReference(const ReferenceSettings& reference, double t);

}  // namespace palm::hand
