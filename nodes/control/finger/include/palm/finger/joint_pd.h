#pragma once

// The low level's final stage (paper Sec. II E: "a simple PD controller tracks the required joint
// torques"), made precise and switchable:
//   kOff             tau_out = tau_d (feed-through; the paper notes this works too)
//   kTorqueTracking  tau_out = tau_d + Kp (tau_d - tau_meas) + (Kd/dt)(e_k - e_{k-1}),
//                    e = tau_d - tau_meas, using the measured joint torque (e.g. the ModBot's
//                    output-force sensor mapped by J'); corrects transmission/friction errors.
//   kJointImpedance  tau_out = tau_d + Kp (q_d - q) + Kd (qdot_d - qdot); holds joint targets
//                    (e.g. a safe posture while no commands arrive).
// The output is clamped to [tau_min, tau_max].

#include <Eigen/Core>

namespace palm::finger {

enum class JointPdMode { kOff, kTorqueTracking, kJointImpedance };

/// Settings of JointPd; every field has a default.
struct JointPdSettings {
  JointPdMode mode = JointPdMode::kOff;  // see the header comment
  Eigen::Vector2d kp{0.5, 0.5};          // torque tracking: [-]; impedance: [N m/rad], >= 0
  Eigen::Vector2d kd{0.0, 0.0};  // torque tracking: [-] (times 1/dt); impedance: [N m s/rad], >= 0
  double dt = 0.005;             // control period [s], > 0

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Inputs of one JointPd step (joint space, SI units).
struct JointPdInput {
  Eigen::Vector2d tau_desired = Eigen::Vector2d::Zero();      // [N m] (from BoundedNewton)
  Eigen::Vector2d tau_measured = Eigen::Vector2d::Zero();     // [N m] (kTorqueTracking)
  Eigen::Vector2d q = Eigen::Vector2d::Zero();                // [rad] (kJointImpedance)
  Eigen::Vector2d qdot = Eigen::Vector2d::Zero();             // [rad/s]
  Eigen::Vector2d q_desired = Eigen::Vector2d::Zero();        // [rad]
  Eigen::Vector2d qdot_desired = Eigen::Vector2d::Zero();     // [rad/s]
  Eigen::Vector2d tau_min = Eigen::Vector2d::Constant(-1.0);  // [N m]
  Eigen::Vector2d tau_max = Eigen::Vector2d::Constant(1.0);   // [N m]
};

/// Joint PD stage. Compute() allocates nothing and never throws.
class JointPd {
 public:
  /// Throws std::invalid_argument if `settings` is invalid.
  explicit JointPd(const JointPdSettings& settings = {});

  /// Returns the clamped torque command [N m]. Non-finite inputs give the clamped tau_desired
  /// (or zero if that is non-finite too) and reset the derivative memory.
  Eigen::Vector2d Compute(const JointPdInput& in);
  /// Forgets the previous error (no derivative kick on the next step).
  void Reset() { has_previous_ = false; }
  void set_mode(JointPdMode mode) {
    settings_.mode = mode;
    Reset();
  }
  const JointPdSettings& settings() const { return settings_; }

 private:
  JointPdSettings settings_;
  Eigen::Vector2d previous_error_ = Eigen::Vector2d::Zero();
  bool has_previous_ = false;
};

}  // namespace palm::finger
