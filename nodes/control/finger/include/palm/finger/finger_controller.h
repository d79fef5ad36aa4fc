#pragma once

// Low level of one finger: endpoint force command -> joint torques (BoundedNewton, or J' f
// clamped when disabled), then JointPd. Independent of the simulator.

#include "palm/finger/bounded_newton.h"
#include "palm/finger/joint_pd.h"

namespace palm::finger {

/// Settings of FingerController.
struct FingerControllerSettings {
  bool use_bounded_newton = true;  // false: tau = clamp(J' f_d) (no optimisation)
  BoundedNewtonSettings newton;    // the torque map
  JointPdSettings pd;              // the PD stage (mode kOff disables it)

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Inputs of one low-level step.
struct FingerControlInput {
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Identity();     // J, v_endpoint = J qdot [m/rad]
  Eigen::Vector2d force_desired = Eigen::Vector2d::Zero();    // endpoint force [N], world-aligned
  Eigen::Vector2d tau_min = Eigen::Vector2d::Constant(-1.0);  // [N m]
  Eigen::Vector2d tau_max = Eigen::Vector2d::Constant(1.0);   // [N m]
  Eigen::Vector2d tau_measured = Eigen::Vector2d::Zero();     // [N m] (PD torque tracking)
  Eigen::Vector2d q = Eigen::Vector2d::Zero();                // [rad]
  Eigen::Vector2d qdot = Eigen::Vector2d::Zero();             // [rad/s]
  Eigen::Vector2d q_desired = Eigen::Vector2d::Zero();        // [rad] (PD joint impedance)
  Eigen::Vector2d qdot_desired = Eigen::Vector2d::Zero();     // [rad/s]
};

/// Output of one low-level step.
struct FingerControlOutput {
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();  // joint torque command [N m], within limits
  BoundedNewtonResult newton;  // torque-map result (tau before PD, residual, status)
};

/// Bounded Newton + PD for one finger; warm-starts the Newton map from its previous torque.
class FingerController {
 public:
  /// Throws std::invalid_argument if `settings` is invalid.
  explicit FingerController(const FingerControllerSettings& settings = {});
  /// One control step; allocates nothing and never throws.
  FingerControlOutput Step(const FingerControlInput& in);
  /// Forgets warm start and PD memory.
  void Reset();

 private:
  FingerControllerSettings settings_;
  BoundedNewton newton_;
  JointPd pd_;
  Eigen::Vector2d previous_tau_ = Eigen::Vector2d::Zero();
};

}  // namespace palm::finger
