#pragma once

// The mid level per step: splits the planner's wrench among the fingers in contact (QP, eq. 13),
// drives the others with the Force-Cost field (eqs. 14-17) toward chosen contact points (Fig. 5),
// breaks contact where the field's normal component wins, and springs fingers back into their
// workspaces. State (break hold, warm start) is keyed by finger id, so the finger set may change
// at every step. Sized once for max_fingers; Step() allocates nothing in palm's code.
//
// Breaking in time (the regrasp gait). For every contact the coordinator predicts, from the
// object's motion (its velocity and angular velocity carry the contact point along), how long the
// finger has until its endpoint comes within reach_margin of its workspace boundary (its
// linkage's reach: TimeToLimit). A settled contact is due to break when that time is shorter than
// break_lead_time plus the regrasps it would have to wait for (contacts ranked by their time, most
// urgent first; as many away at once as the fingers beyond the holding bound allow; the regrasp
// time estimated from the settings and then measured, break to holding contact). A finger may break
// only if the contacts left hold the grasp: the contact-force QP without it must stay feasible with
// a margin (the same minimum normal force, friction cone and force bounds shrunk by closure_margin)
// for the wrench asked, and at least min_holding_contacts remain (a lower bound). Every step
// reports the grasp's feasibility (GraspFeasibility): per contact its distance and time to the
// limit and whether it may break now. A contact approaching its limit that may not break asks the
// planner to slow the reference (speed_scale falls linearly over the last slow_distance before the
// limit) and, near the limit, to pause it (held until that finger may break, leaves contact or
// moves away).

#include <Eigen/Core>
#include <array>
#include <limits>
#include <span>

#include "palm/coordinator/contact_force_qp.h"
#include "palm/coordinator/contact_point.h"
#include "palm/coordinator/force_field.h"
#include "palm/coordinator/workspace.h"
#include "palm/sim/object_shape.h"

namespace palm::coordinator {

/// Settings of Coordinator; every field has a default.
struct CoordinatorSettings {
  ContactForceQpSettings qp;           // contact-force QP (max_fingers sizes the coordinator)
  ForceFieldSettings field;            // Force-Cost field gains
  ContactPointSettings contact_point;  // Fig. 5 target choice (used when a shape is given)
  double free_damping = 3.0;           // [N s/m] damping on endpoint velocity in free motion
  double gravity = 9.81;               // [m/s^2] for finger-mass compensation (+m_i g along y)
  int break_hold_steps = 40;           // steps a finger stays out of the QP after a break, >= 0
  // Regrasp gait (continuous rotation). A finger in contact also breaks when it comes within
  // edge_margin of its workspace edge (or leaves the workspace), as the field's switch to eq. 17
  // would make it; no finger breaks, by either rule, while that would leave fewer than
  // min_holding_contacts others in contact. During its break hold a finger with break_lift > 0
  // springs (gain field.k_k) to its new contact target lifted break_lift off the surface, so it
  // leaves the surface before touching down near its workspace centre; with 0 the field moves it.
  double edge_margin = -1.0;     // [m] < 0 disables the edge rule (then only the field breaks)
  int min_holding_contacts = 0;  // contacts that must remain for a break, >= 0
  double break_lift = 0.0;       // [m] >= 0
  // A finger that leaves the QP (break or spring-back) while the world still reports it touching
  // pushes straight off along the outward normal with this force (plus its weight), so that a
  // sticky contact lets go instead of dragging the object tangentially. 0: the break drive as is.
  double lift_off_force = 0.0;  // [N] >= 0
  // After touching down, a finger is exempt from the edge rule for this many steps, so the grasp
  // settles before the next finger lets go.
  int settle_steps = 0;  // >= 0
  // A finger whose contact is estimated (FingerInput::contact_estimated) counts among the
  // min_holding_contacts only once it has been in contact this many steps: an estimate that
  // lasts fewer (a finger hovering at the surface, where the world has no contact yet) never lets
  // another finger go. Measured: 2 keeps a DYNAMIXEL finger's rotation within 2.4 mm (6 of 6);
  // settle_steps (5) there too slowed the all-board rotation's regrasps and dropped it once in 5.
  int estimated_contact_steps = 2;  // >= 0
  // With a shape: a settled finger in contact also breaks when its contact point is farther
  // than travel_limit from its chosen contact target (Fig. 5), so each finger works a sector of
  // the surface around its target instead of sliding on into its neighbours' (large, overlapping
  // workspaces). When more fingers want to break than min_holding_contacts allows, the ones
  // farthest past their limit (edge or travel) break first.
  double travel_limit = -1.0;  // [m] < 0 disables
  // With a shape: a finger in kBreak or kReturnToWorkspace within clearance of the surface has the
  // inward normal part of its drive removed, so a finger on its way back does not run into the
  // object (only kApproach fingers touch down).
  double clearance = 0.0;  // [m] >= 0, 0 disables
  // Breaking in time (see the file comment).
  double time_step = 0.005;         // [s] control period (for the regrasp-time measurement), > 0
  double reach_margin = 0.002;      // [m] the limit: this far inside the workspace boundary, >= 0
  double break_lead_time = 0.05;    // [s] a due contact breaks this long before its limit, >= 0
  double regrasp_time = 0.1;        // [s] first estimate of break to holding contact, > 0
  double prediction_horizon = 1.0;  // [s] how far ahead TimeToLimit looks, > 0
  double closure_margin = 0.2;      // [-] force and friction bounds shrink by this, [0, 1)
  // A contact that may not break slows the reference when its limit is within slow_time at the
  // object's motion and within slow_distance (> the planner's stopping distance, speed times
  // reference.pause_ramp_time / 2, less what the slowing itself takes off: 0.15 m/s and 0.1 s
  // stop within 6 mm).
  double slow_time = 0.25;       // [s] >= 0
  double slow_distance = 0.006;  // [m] > 0
  double pause_fraction = 0.1;   // [-] speed scale below which the reference pauses, [0, 1)

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// One finger as the coordinator sees it (world frame, SI units).
struct FingerInput {
  int id = 0;                                          // unique finger id
  Eigen::Vector2d position = Eigen::Vector2d::Zero();  // endpoint [m]
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();  // endpoint [m/s]
  bool in_contact = false;                             // touching the object
  // The contact is an estimate (a finger without a contact sensor, e.g. on servos or a board):
  // such a contact counts among the min_holding_contacts only once it has lasted
  // (estimated_contact_steps).
  bool contact_estimated = false;
  Eigen::Vector2d contact_point = Eigen::Vector2d::Zero();     // world contact point [m]
  Eigen::Vector2d contact_normal = Eigen::Vector2d::UnitX();   // outward object normal there
  const Workspace* workspace = nullptr;                        // required, not owned
  double max_force = std::numeric_limits<double>::infinity();  // endpoint force bound [N]
  double mass = 0.0;  // endpoint point mass [kg] (0: no gravity compensation)
};

enum class FingerMode {
  kContact,            // applying its QP contact force
  kApproach,           // free, the field brings it to its contact target
  kBreak,              // the field won (or break hold): moving off the surface
  kReturnToWorkspace,  // outside its workspace: spring back (eq. 17)
  kInvalid,            // bad input for this finger: zero force
};

/// Per-finger command, in the order of the input fingers.
struct FingerCommand {
  int id = 0;
  Eigen::Vector2d force = Eigen::Vector2d::Zero();  // endpoint force to apply [N]
  FingerMode mode = FingerMode::kInvalid;
  Eigen::Vector2d contact_force = Eigen::Vector2d::Zero();  // QP force (contact/break) [N]
  Eigen::Vector2d field_force = Eigen::Vector2d::Zero();    // F_t [N]
  double target_theta = 0.0;  // chosen contact angle (body frame) [rad], if a shape is set
};

/// Inputs of one step.
struct CoordinatorInput {
  Eigen::Vector3d wrench = Eigen::Vector3d::Zero();           // desired (Fx, Fy, Mz) at the CoM
  Eigen::Vector3d object_pose = Eigen::Vector3d::Zero();      // (x, y, theta)
  Eigen::Vector3d object_velocity = Eigen::Vector3d::Zero();  // (vx, vy, omega)
  std::span<const FingerInput> fingers;                       // 0..max_fingers
};

enum class CoordinatorStatus {
  kOk,
  kWrenchNotAchievable,  // QP optimum leaves a residual above tolerance (too few contacts...)
  kQpFailed,             // QP solver failed; contact forces are a feasible fallback
  kInvalidInput,         // too many fingers, output too small, or bad object state
};

/// One contact's place in the grasp (GraspFeasibility).
struct ContactFeasibility {
  int id = 0;
  double distance = 0.0;  // [m] from its endpoint to its limit (< 0: past it)
  double time_to_limit = std::numeric_limits<double>::infinity();  // [s] at the object's motion
  bool may_break = false;  // the others hold the grasp without it (closure and holding bound)
};

/// The grasp's feasibility after a step: what the planner needs to keep the hierarchy physical.
struct GraspFeasibility {
  std::array<ContactFeasibility, kMaxFingers> contacts{};  // the fingers left in contact
  int contact_count = 0;
  bool regrasp_possible = false;  // some contact may break now
  double speed_scale = 1.0;       // [0, 1] the rate the reference may advance at
  bool pause = false;             // the reference must stop (speed_scale 0)
  double regrasp_time = 0.0;      // [s] the current estimate of one regrasp
};

/// Time [s] until `point`, carried rigidly with the object at its current velocity (pose
/// (x, y, theta), velocity (vx, vy, omega), held constant), comes within `margin` of the
/// workspace boundary (SignedDistance >= -margin): 0 when it is already, +inf when not within
/// `horizon` [s]. Sampled at `samples` points of the horizon, the first crossing then bisected
/// to 1e-9 of the horizon. Allocation-free.
double TimeToLimit(const Workspace& workspace, const Eigen::Vector2d& point,
                   const Eigen::Vector3d& object_pose, const Eigen::Vector3d& object_velocity,
                   double margin, double horizon, int samples = 64);

/// Diagnostics of the last step.
struct CoordinatorDiagnostics {
  QpResult qp;              // of the final QP solve
  int qp_solves = 0;        // 1, or 2 when a break changed the contact set
  int closure_solves = 0;   // force-closure tests (QPs without a finger)
  int contacts = 0;         // fingers in kContact
  int breaks = 0;           // fingers in kBreak
  int invalid_fingers = 0;  // fingers in kInvalid
  double step_time_s = 0.0;
};

class Coordinator {
 public:
  /// @param shape object boundary for the contact-point choice (not owned, may be null: then the
  ///        attractor is the object centre and the free-finger normal is radial).
  /// Throws std::invalid_argument if `settings` is invalid.
  explicit Coordinator(const CoordinatorSettings& settings = {},
                       const sim::ObjectShape* shape = nullptr);

  /// One step. Writes commands[i] for input.fingers[i]; `commands.size()` must be >=
  /// input.fingers.size(). Never throws.
  CoordinatorStatus Step(const CoordinatorInput& input, std::span<FingerCommand> commands);

  const CoordinatorDiagnostics& diagnostics() const { return diagnostics_; }
  /// The grasp's feasibility after the last Step().
  const GraspFeasibility& feasibility() const { return feasibility_; }
  const CoordinatorSettings& settings() const { return settings_; }
  /// Forgets per-finger memory and QP warm start.
  void Reset();

 private:
  struct FingerMemory {
    int id = 0;
    int break_hold = 0;
    int contact_steps = 0;   // consecutive steps in contact
    int regrasp_steps = -1;  // steps since its last break until settled again (-1: none)
    bool paused = false;     // it holds the reference paused
    bool used = false;
  };
  FingerMemory* Memory(int id);
  // True when the contact slots not in `removed` (and holding) carry `wrench` with the margin.
  bool Closes(const Eigen::Vector3d& wrench, int m, const std::array<bool, kMaxFingers>& removed);

  CoordinatorSettings settings_;
  const sim::ObjectShape* shape_;
  ContactForceQp qp_;
  ForceField field_;
  CoordinatorDiagnostics diagnostics_;
  GraspFeasibility feasibility_;
  ContactForceQp closure_qp_;
  double regrasp_time_ = 0.0;  // measured estimate [s]
  std::array<FingerMemory, kMaxFingers> memory_{};
  std::array<FingerMemory, kMaxFingers> next_memory_{};
  std::array<ContactInput, kMaxFingers> contacts_{};
  std::array<int, kMaxFingers> contact_index_{};  // contact slot -> finger index
  std::array<Eigen::Vector2d, kMaxFingers> forces_{};
  std::array<bool, kMaxFingers> candidate_{};
  std::array<Eigen::Vector2d, kMaxFingers> normals_{};      // per finger index
  std::array<Eigen::Vector2d, kMaxFingers> lift_target_{};  // break target, per finger index
  std::array<Eigen::Vector2d, kMaxFingers> target_{};       // contact target, per finger index
  std::array<double, kMaxFingers> gap_{};                   // distance to the surface [m]
  std::array<double, kMaxFingers> urgency_{};               // past the break limits [m], per slot
  std::array<double, kMaxFingers> distance_{};              // to the limit [m], per slot
  std::array<double, kMaxFingers> time_limit_{};            // to the limit [s], per slot
  std::array<bool, kMaxFingers> holds_{};                   // counts as holding, per slot
  std::array<bool, kMaxFingers> settled_{};                 // past settle_steps, per slot
  std::array<bool, kMaxFingers> removed_{};                 // broken this step, per slot
  std::array<bool, kMaxFingers> refused_{};                 // wanted to break, may not, per slot
  std::array<ContactInput, kMaxFingers> closure_contacts_{};
  std::array<Eigen::Vector2d, kMaxFingers> closure_forces_{};
};

}  // namespace palm::coordinator
