// The joint <-> servo mapping of the world emulator is the inverse of the plant's (finger.h).

#include "palm/nodes/servo_joint_map.h"

#include <gtest/gtest.h>

namespace palm::nodes {
namespace {

bridge::dxl::FingerConfig Config() {
  bridge::dxl::FingerConfig c;
  c.port = "/dev/null";
  c.gear_ratio = 2.0;
  c.zero_offset = {0.5, -0.25};
  c.direction = {1, -1};
  c.torque_per_amp = 1.5;
  return c;
}

TEST(ServoJointMap, IsTheInverseOfThePlantMapping) {
  const auto c = Config();
  const ServoJointMap map(c);
  for (int j = 0; j < 2; ++j) {
    const double q = 1.2, dq = -0.7, tau = 0.3;
    const auto m = map.ToServo(j, q, dq, tau);
    const int d = c.direction[j];
    // The plant's mapping (finger.h) of the servo state back to the joint.
    EXPECT_NEAR(c.zero_offset[j] + d * m.angle / c.gear_ratio, q, 1e-12);
    EXPECT_NEAR(d * m.speed / c.gear_ratio, dq, 1e-12);
    EXPECT_NEAR(d * c.gear_ratio * c.torque_per_amp * m.current, tau, 1e-12);
    EXPECT_NEAR(map.ToJointTorque(j, m.current), tau, 1e-12);
  }
  EXPECT_LT(map.ToServo(1, 1.0, 0, 0).angle, 0);  // direction -1
}

TEST(ServoJointMap, TakesTheModelTorqueConstantWhenTheConfigGivesNone) {
  auto c = Config();
  c.torque_per_amp = 0;
  EXPECT_DOUBLE_EQ(ServoJointMap(c).torque_per_amp(), c.model_info().torque_per_amp);
  c.gear_ratio = 0;
  EXPECT_THROW(ServoJointMap{c}, std::invalid_argument);
}

}  // namespace
}  // namespace palm::nodes
