#include "palm/finger/joint_pd.h"

#include <stdexcept>

namespace palm::finger {

void JointPdSettings::Validate() const {
  if (!kp.allFinite() || (kp.array() < 0.0).any()) {
    throw std::invalid_argument("JointPdSettings: kp must be finite and >= 0");
  }
  if (!kd.allFinite() || (kd.array() < 0.0).any()) {
    throw std::invalid_argument("JointPdSettings: kd must be finite and >= 0");
  }
  if (!(dt > 0.0)) throw std::invalid_argument("JointPdSettings: dt must be > 0");
}

JointPd::JointPd(const JointPdSettings& settings) : settings_(settings) {
  settings_.Validate();
}

Eigen::Vector2d JointPd::Compute(const JointPdInput& in) {
  auto clamp = [&](const Eigen::Vector2d& t) -> Eigen::Vector2d {
    return t.cwiseMax(in.tau_min).cwiseMin(in.tau_max);
  };
  const Eigen::Vector2d base =
      in.tau_desired.allFinite() ? in.tau_desired : Eigen::Vector2d::Zero();
  Eigen::Vector2d tau = base;
  switch (settings_.mode) {
    case JointPdMode::kOff:
      break;
    case JointPdMode::kTorqueTracking: {
      if (!in.tau_measured.allFinite() || !in.tau_desired.allFinite()) {
        Reset();
        break;
      }
      const Eigen::Vector2d e = in.tau_desired - in.tau_measured;
      if (!has_previous_) previous_error_ = e;
      tau += settings_.kp.cwiseProduct(e) +
             settings_.kd.cwiseProduct(e - previous_error_) / settings_.dt;
      previous_error_ = e;
      has_previous_ = true;
      break;
    }
    case JointPdMode::kJointImpedance: {
      if (!in.q.allFinite() || !in.qdot.allFinite() || !in.q_desired.allFinite() ||
          !in.qdot_desired.allFinite()) {
        break;
      }
      tau += settings_.kp.cwiseProduct(in.q_desired - in.q) +
             settings_.kd.cwiseProduct(in.qdot_desired - in.qdot);
      break;
    }
  }
  return clamp(tau);
}

}  // namespace palm::finger
