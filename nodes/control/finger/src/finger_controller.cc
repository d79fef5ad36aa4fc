#include "palm/finger/finger_controller.h"

namespace palm::finger {

void FingerControllerSettings::Validate() const {
  newton.Validate();
  pd.Validate();
}

FingerController::FingerController(const FingerControllerSettings& settings)
    : settings_(settings), newton_(settings.newton), pd_(settings.pd) {}

void FingerController::Reset() {
  previous_tau_.setZero();
  pd_.Reset();
}

FingerControlOutput FingerController::Step(const FingerControlInput& in) {
  FingerControlOutput out;
  if (settings_.use_bounded_newton) {
    out.newton =
        newton_.Solve(in.jacobian, in.force_desired, in.tau_min, in.tau_max, previous_tau_);
  } else {
    const bool ok = in.jacobian.allFinite() && in.force_desired.allFinite() &&
                    in.tau_min.allFinite() && in.tau_max.allFinite() &&
                    (in.tau_min.array() <= in.tau_max.array()).all();
    if (ok) {
      out.newton.tau =
          (in.jacobian.transpose() * in.force_desired).cwiseMax(in.tau_min).cwiseMin(in.tau_max);
      out.newton.status = BoundedNewtonStatus::kOk;
    } else {
      out.newton.status = BoundedNewtonStatus::kInvalidInput;
    }
  }
  if (out.newton.status == BoundedNewtonStatus::kInvalidInput) {
    pd_.Reset();
    previous_tau_.setZero();
    const bool box_ok = in.tau_min.allFinite() && in.tau_max.allFinite() &&
                        (in.tau_min.array() <= in.tau_max.array()).all();
    out.tau =
        box_ok ? Eigen::Vector2d(Eigen::Vector2d::Zero().cwiseMax(in.tau_min).cwiseMin(in.tau_max))
               : Eigen::Vector2d::Zero();
    return out;
  }
  previous_tau_ = out.newton.tau;
  JointPdInput pd_in;
  pd_in.tau_desired = out.newton.tau;
  pd_in.tau_measured = in.tau_measured;
  pd_in.q = in.q;
  pd_in.qdot = in.qdot;
  pd_in.q_desired = in.q_desired;
  pd_in.qdot_desired = in.qdot_desired;
  pd_in.tau_min = in.tau_min;
  pd_in.tau_max = in.tau_max;
  out.tau = pd_.Compute(pd_in);
  return out;
}

}  // namespace palm::finger
