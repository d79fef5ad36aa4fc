#include "palm/nodes/servo_joint_map.h"

namespace palm::nodes {

ServoJointMap::ServoJointMap(const bridge::dxl::FingerConfig& config)
    : c_((config.Validate(), config)),
      kt_(c_.torque_per_amp > 0 ? c_.torque_per_amp : c_.model_info().torque_per_amp) {}

bridge::dxl::MotorState ServoJointMap::ToServo(int j, double q, double dq, double tau) const {
  const double d = c_.direction[j], g = c_.gear_ratio;
  return {.angle = d * (q - c_.zero_offset[j]) * g,
          .speed = d * dq * g,
          .current = d * tau / (g * kt_)};
}

double ServoJointMap::ToJointTorque(int j, double current) const {
  return c_.direction[j] * c_.gear_ratio * kt_ * current;
}

}  // namespace palm::nodes
