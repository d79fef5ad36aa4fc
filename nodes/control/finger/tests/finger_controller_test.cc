#include "palm/finger/finger_controller.h"

#include <gtest/gtest.h>

#include <Eigen/LU>

#include "palm/finger/joint_pd.h"

namespace palm::finger {
namespace {

TEST(JointPdTest, OffIsClampedFeedThrough) {
  JointPd pd;
  JointPdInput in;
  in.tau_desired = {0.4, -3.0};
  EXPECT_EQ(pd.Compute(in), Eigen::Vector2d(0.4, -1.0));
}

TEST(JointPdTest, TorqueTrackingKnownValues) {
  JointPdSettings s;
  s.mode = JointPdMode::kTorqueTracking;
  s.kp = {0.5, 1.0};
  s.kd = {0.01, 0.0};
  s.dt = 0.01;
  JointPd pd(s);
  JointPdInput in;
  in.tau_desired = {0.2, 0.1};
  in.tau_measured = {0.1, 0.2};
  // First step: no derivative kick. tau = 0.2 + 0.5 * 0.1, 0.1 + 1.0 * -0.1.
  Eigen::Vector2d t = pd.Compute(in);
  EXPECT_NEAR(t[0], 0.25, 1e-12);
  EXPECT_NEAR(t[1], 0.0, 1e-12);
  in.tau_measured = {0.15, 0.2};  // e0: 0.1 -> 0.05
  t = pd.Compute(in);
  EXPECT_NEAR(t[0], 0.2 + 0.5 * 0.05 + 0.01 * (-0.05) / 0.01, 1e-12);
}

TEST(JointPdTest, JointImpedanceKnownValues) {
  JointPdSettings s;
  s.mode = JointPdMode::kJointImpedance;
  s.kp = {2.0, 3.0};
  s.kd = {0.1, 0.2};
  JointPd pd(s);
  JointPdInput in;
  in.q = {0.1, -0.1};
  in.qdot = {1.0, 0.0};
  in.q_desired = {0.2, 0.0};
  const Eigen::Vector2d t = pd.Compute(in);
  EXPECT_NEAR(t[0], 2.0 * 0.1 - 0.1 * 1.0, 1e-12);
  EXPECT_NEAR(t[1], 3.0 * 0.1, 1e-12);
}

TEST(FingerControllerTest, NewtonOnOrOffGivesSameUnsaturatedTorque) {
  FingerControlInput in;
  in.jacobian << 0.1, 0.02, -0.03, 0.09;
  in.force_desired = {2.0, 3.0};
  FingerControllerSettings on;
  FingerControllerSettings off;
  off.use_bounded_newton = false;
  FingerController a(on), b(off);
  const auto ra = a.Step(in);
  const auto rb = b.Step(in);
  EXPECT_NEAR((ra.tau - in.jacobian.transpose() * in.force_desired).norm(), 0.0, 1e-12);
  EXPECT_NEAR((ra.tau - rb.tau).norm(), 0.0, 1e-12);
}

TEST(FingerControllerTest, SaturatedNewtonBeatsClampedTranspose) {
  FingerControlInput in;
  in.jacobian << 0.1, 0.08, -0.02, 0.1;
  in.force_desired = {30.0, -10.0};
  in.tau_min = {-1.0, -1.0};
  in.tau_max = {1.0, 1.0};
  FingerControllerSettings off;
  off.use_bounded_newton = false;
  FingerController newton{FingerControllerSettings{}}, clamp(off);
  const auto rn = newton.Step(in);
  const auto rc = clamp.Step(in);
  const Eigen::Matrix2d a = in.jacobian.transpose().inverse();
  EXPECT_LE((a * rn.tau - in.force_desired).norm(), (a * rc.tau - in.force_desired).norm() + 1e-12);
}

TEST(FingerControllerTest, InvalidInputGivesZeroTorque) {
  FingerController c;
  FingerControlInput in;
  in.force_desired.x() = std::nan("");
  EXPECT_EQ(c.Step(in).tau, Eigen::Vector2d::Zero());
}

}  // namespace
}  // namespace palm::finger
