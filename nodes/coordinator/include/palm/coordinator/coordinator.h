#pragma once

// The mid level per step: splits the planner's wrench among the fingers in contact (QP, eq. 13),
// drives the others with the Force-Cost field (eqs. 14-17) toward chosen contact points (Fig. 5),
// breaks contact where the field's normal component wins, and springs fingers back into their
// workspaces. State (break hold, warm start) is keyed by finger id, so the finger set may change
// at every step. Sized once for max_fingers; Step() allocates nothing in palm's code.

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

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// One finger as the coordinator sees it (world frame, SI units).
struct FingerInput {
  int id = 0;                                                  // unique finger id
  Eigen::Vector2d position = Eigen::Vector2d::Zero();          // endpoint [m]
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();          // endpoint [m/s]
  bool in_contact = false;                                     // touching the object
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

/// Diagnostics of the last step.
struct CoordinatorDiagnostics {
  QpResult qp;              // of the final QP solve
  int qp_solves = 0;        // 1, or 2 when a break changed the contact set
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
  const CoordinatorSettings& settings() const { return settings_; }
  /// Forgets per-finger memory and QP warm start.
  void Reset();

 private:
  struct FingerMemory {
    int id = 0;
    int break_hold = 0;
    int contact_steps = 0;  // consecutive steps in contact
    bool used = false;
  };
  FingerMemory* Memory(int id);

  CoordinatorSettings settings_;
  const sim::ObjectShape* shape_;
  ContactForceQp qp_;
  ForceField field_;
  CoordinatorDiagnostics diagnostics_;
  std::array<FingerMemory, kMaxFingers> memory_{};
  std::array<FingerMemory, kMaxFingers> next_memory_{};
  std::array<ContactInput, kMaxFingers> contacts_{};
  std::array<int, kMaxFingers> contact_index_{};  // contact slot -> finger index
  std::array<Eigen::Vector2d, kMaxFingers> forces_{};
  std::array<bool, kMaxFingers> candidate_{};
  std::array<Eigen::Vector2d, kMaxFingers> normals_{};      // per finger index
  std::array<Eigen::Vector2d, kMaxFingers> lift_target_{};  // break target, per finger index
  std::array<bool, kMaxFingers> pending_{};                 // broken in the last pass
  std::array<FingerMode, kMaxFingers> pending_mode_{};      // their mode before the break
  std::array<Eigen::Vector2d, kMaxFingers> target_{};       // contact target, per finger index
  std::array<double, kMaxFingers> gap_{};                   // distance to the surface [m]
  std::array<double, kMaxFingers> urgency_{};               // past the break limits [m], per slot
};

}  // namespace palm::coordinator
