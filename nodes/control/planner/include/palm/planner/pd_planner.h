#pragma once

#include "palm/planner/planner.h"

namespace palm::planner {

/// Settings of PdPlanner (paper eq. 12), per axis (x, y, theta).
struct PdPlannerSettings {
  Eigen::Vector3d kp{400.0, 400.0, 4.0};  // K_p [N/m, N/m, N m/rad], >= 0
  Eigen::Vector3d kd{40.0, 40.0, 0.4};    // K_d [N s/m, N s/m, N m s/rad], >= 0
  bool derivative_from_velocity = false;  // false: eq. 12 (K_d/dT)(e_k - e_{k-1});
                                          // true: K_d (v_ref - v), no differencing noise
  bool gravity_feedforward = true;        // add (0, m g, 0)
  bool acceleration_feedforward = false;  // add (m a_x, m a_y, J alpha) of ref.points[0]

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Discrete PD on position and (wrapped) angle error, eq. 12:
///   e_k = r_k - y_k,  u_k = K_p e_k + (K_d / dT)(e_k - e_{k-1}) [+ feed-forward].
/// On the first call after construction/Reset() e_{k-1} = e_k (no derivative kick).
class PdPlanner final : public Planner {
 public:
  /// Throws std::invalid_argument if `params` or `settings` are invalid.
  PdPlanner(const ObjectParams& params, const PdPlannerSettings& settings);

  PlannerStatus Plan(const ObjectState& state, const Reference& ref, Wrench* out) override;
  void Reset() override { has_previous_ = false; }
  const PlannerDiagnostics& diagnostics() const override { return diagnostics_; }

  const PdPlannerSettings& settings() const { return settings_; }

 private:
  ObjectParams params_;
  PdPlannerSettings settings_;
  Eigen::Vector3d previous_error_ = Eigen::Vector3d::Zero();
  bool has_previous_ = false;
  PlannerDiagnostics diagnostics_;
};

}  // namespace palm::planner
