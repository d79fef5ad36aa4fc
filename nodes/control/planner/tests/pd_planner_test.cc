#include "palm/planner/pd_planner.h"

#include <gtest/gtest.h>

namespace palm::planner {
namespace {

Reference Ref(const Eigen::Vector3d& pose, const Eigen::Vector3d& accel = Eigen::Vector3d::Zero()) {
  Reference r;
  r.points.push_back({pose, Eigen::Vector3d::Zero(), accel});
  return r;
}

TEST(PdPlannerTest, Equation12KnownValues) {
  ObjectParams p;
  p.mass = 2.0;
  p.dt = 0.01;
  PdPlannerSettings s;
  s.kp = {10.0, 20.0, 3.0};
  s.kd = {1.0, 2.0, 0.5};
  s.gravity_feedforward = false;
  PdPlanner pd(p, s);
  ObjectState state;
  Wrench u;
  // First call: e_{k-1} = e_k, only the proportional term.
  ASSERT_EQ(pd.Plan(state, Ref({0.1, -0.2, 0.3}), &u), PlannerStatus::kOk);
  EXPECT_NEAR(u.x(), 1.0, 1e-12);
  EXPECT_NEAR(u.y(), -4.0, 1e-12);
  EXPECT_NEAR(u.z(), 0.9, 1e-12);
  // Second call: e = (0.11, 0.01, -0.1), de = (0.01, 0.21, -0.4) -> K_p e + K_d de / dt.
  state.pose = {-0.01, -0.21, 0.4};
  ASSERT_EQ(pd.Plan(state, Ref({0.1, -0.2, 0.3}), &u), PlannerStatus::kOk);
  EXPECT_NEAR(u.x(), 10.0 * 0.11 + 1.0 * 0.01 / 0.01, 1e-8);
  EXPECT_NEAR(u.y(), 20.0 * 0.01 + 2.0 * 0.21 / 0.01, 1e-8);
  EXPECT_NEAR(u.z(), 3.0 * -0.1 + 0.5 * -0.4 / 0.01, 1e-8);
}

TEST(PdPlannerTest, FeedforwardAndAngleWrap) {
  ObjectParams p;
  p.mass = 2.0;
  p.inertia = 0.5;
  PdPlannerSettings s;
  s.kp = {0.0, 0.0, 1.0};
  s.kd.setZero();
  s.acceleration_feedforward = true;
  PdPlanner pd(p, s);
  ObjectState state;
  state.pose.z() = M_PI - 0.1;
  Wrench u;
  ASSERT_EQ(pd.Plan(state, Ref({0.0, 0.0, -M_PI + 0.1}, {1.0, 2.0, 4.0}), &u), PlannerStatus::kOk);
  EXPECT_NEAR(u.x(), 2.0, 1e-12);
  EXPECT_NEAR(u.y(), 2.0 * (2.0 + p.gravity), 1e-12);
  EXPECT_NEAR(u.z(), 0.2 + 0.5 * 4.0, 1e-9);  // shortest way round: +0.2 rad
}

TEST(PdPlannerTest, InvalidInputGivesGravityCompensation) {
  ObjectParams p;
  PdPlanner pd(p, PdPlannerSettings{});
  ObjectState state;
  state.pose.x() = std::nan("");
  Wrench u;
  EXPECT_EQ(pd.Plan(state, Ref(Eigen::Vector3d::Zero()), &u), PlannerStatus::kInvalidInput);
  EXPECT_NEAR(u.y(), p.mass * p.gravity, 1e-12);
  EXPECT_EQ(pd.Plan(ObjectState{}, Reference{}, &u), PlannerStatus::kInvalidInput);
  EXPECT_EQ(pd.Plan(ObjectState{}, Ref(Eigen::Vector3d::Zero()), nullptr),
            PlannerStatus::kInvalidInput);
}

TEST(PdPlannerTest, RejectsBadSettings) {
  PdPlannerSettings s;
  s.kp.x() = -1.0;
  EXPECT_THROW(PdPlanner(ObjectParams{}, s), std::invalid_argument);
  ObjectParams p;
  p.mass = 0.0;
  EXPECT_THROW(PdPlanner(p, PdPlannerSettings{}), std::invalid_argument);
}

}  // namespace
}  // namespace palm::planner
