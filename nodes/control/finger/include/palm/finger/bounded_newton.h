#pragma once

// Endpoint force -> joint torques of a two-joint finger (paper Sec. II E): the torques within the
// actuator box that map most closely to the desired endpoint force,
//   min_tau || A tau - f_d ||^2  s.t.  tau_min <= tau <= tau_max,   A = J^{-T},
// by a projected (bounded) Newton method warm-started at the previous torque. Independent of the
// simulator: J is an input, so the same code runs on a real finger's controller.

#include <Eigen/Core>

namespace palm::finger {

/// Settings of BoundedNewton; every field has a default.
struct BoundedNewtonSettings {
  int max_iterations = 10;            // Newton iterations, >= 1 (a box QP in 2-D needs <= 3)
  double gradient_tolerance = 1e-12;  // stop when the projected gradient norm is below [N^2/(N m)]
  double min_singular_value = 1e-6;   // sigma_min(J) [m] below which J is treated as singular
  double max_condition = 1e6;         // sigma_max/sigma_min above which J is ill-conditioned
  double damping = 1e-3;              // lambda [m] of the damped inverse (J J' + l^2 I)^-1 J
  double armijo = 1e-4;               // sufficient-decrease factor of the projected line search
  int line_search_steps = 20;         // backtracking halvings, >= 1

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Outcome of BoundedNewton::Solve().
enum class BoundedNewtonStatus {
  kOk,              // converged with a well-conditioned J
  kIllConditioned,  // J near singular: A replaced by the damped inverse; result is feasible
  kMaxIterations,   // iteration limit hit; result is feasible but may be suboptimal
  kInvalidInput,    // NaN/Inf input or tau_min > tau_max; torque set to the clamped zero
};

/// Result of one solve.
struct BoundedNewtonResult {
  Eigen::Vector2d tau = Eigen::Vector2d::Zero();    // joint torques [N m], within the box
  Eigen::Vector2d force = Eigen::Vector2d::Zero();  // endpoint force A tau produced [N]
  double residual = 0.0;                            // || A tau - f_d || [N]
  int iterations = 0;
  bool saturated = false;  // some torque is at a limit
  BoundedNewtonStatus status = BoundedNewtonStatus::kOk;
};

/// Projected Newton box-QP solver for the torque map. Holds only settings; Solve() is const,
/// allocates nothing and never throws.
class BoundedNewton {
 public:
  /// Throws std::invalid_argument if `settings` is invalid.
  explicit BoundedNewton(const BoundedNewtonSettings& settings = {});

  /// @param jacobian J (2x2) with v_endpoint = J qdot; tau = J' f (world-aligned force).
  /// @param force_desired f_d [N], endpoint force in the frame of J's rows.
  /// @param tau_min, tau_max joint torque limits [N m], tau_min <= tau_max per joint.
  /// @param tau_initial warm start (e.g. the previous torque); projected onto the box.
  BoundedNewtonResult Solve(const Eigen::Matrix2d& jacobian, const Eigen::Vector2d& force_desired,
                            const Eigen::Vector2d& tau_min, const Eigen::Vector2d& tau_max,
                            const Eigen::Vector2d& tau_initial) const;

  const BoundedNewtonSettings& settings() const { return settings_; }

 private:
  BoundedNewtonSettings settings_;
};

}  // namespace palm::finger
