#include "palm/planner/pd_planner.h"

#include <chrono>
#include <stdexcept>

namespace palm::planner {

void PdPlannerSettings::Validate() const {
  if (!(kp.array() >= 0.0).all() || !kp.allFinite()) {
    throw std::invalid_argument("PdPlannerSettings: kp must be finite and >= 0 on every axis");
  }
  if (!(kd.array() >= 0.0).all() || !kd.allFinite()) {
    throw std::invalid_argument("PdPlannerSettings: kd must be finite and >= 0 on every axis");
  }
}

PdPlanner::PdPlanner(const ObjectParams& params, const PdPlannerSettings& settings)
    : params_(params), settings_(settings) {
  params_.Validate();
  settings_.Validate();
}

PlannerStatus PdPlanner::Plan(const ObjectState& state, const Reference& ref, Wrench* out) {
  const auto start = std::chrono::steady_clock::now();
  if (out == nullptr) return PlannerStatus::kInvalidInput;
  const Wrench gravity_only = FeedforwardWrench(params_, Eigen::Vector3d::Zero());
  if (ref.points.empty() || !state.pose.allFinite() || !state.velocity.allFinite()) {
    *out = gravity_only;
    return PlannerStatus::kInvalidInput;
  }
  const ReferencePoint& r = ref.points.front();
  Eigen::Vector3d error = r.pose - state.pose;
  error.z() = WrapAngle(error.z());
  if (!has_previous_) previous_error_ = error;

  Wrench u = settings_.kp.cwiseProduct(error);
  if (settings_.derivative_from_velocity) {
    u += settings_.kd.cwiseProduct(r.velocity - state.velocity);
  } else {
    Eigen::Vector3d de = error - previous_error_;
    de.z() = WrapAngle(de.z());
    u += settings_.kd.cwiseProduct(de) / params_.dt;
  }
  if (settings_.gravity_feedforward) u += gravity_only;
  if (settings_.acceleration_feedforward) {
    u += FeedforwardWrench(params_, r.acceleration) - gravity_only;
  }
  previous_error_ = error;
  has_previous_ = true;
  *out = u;
  diagnostics_.iterations = 0;
  diagnostics_.cost = 0.0;
  diagnostics_.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return PlannerStatus::kOk;
}

}  // namespace palm::planner
