// Analytic derivatives of the object model checked against central finite differences.

#include "palm/planner/object_model.h"

#include <gtest/gtest.h>

namespace palm::planner {
namespace {

using State = ObjectDynamics::State;
using Control = ObjectDynamics::Control;
constexpr double kStep = 1e-6;

ObjectParams Params() {
  ObjectParams p;
  p.mass = 0.7;
  p.inertia = 0.004;
  return p;
}

State SomeState() {
  State x;
  x << 0.1, -0.2, 2.9, 0.3, -0.1, 1.5;
  return x;
}

TEST(ObjectDynamicsTest, FreeFallKnownStep) {
  const ObjectParams p = Params();
  ObjectDynamics dyn(p);
  State next;
  dyn.Step(State::Zero(), Control::Zero(), &next);
  EXPECT_NEAR(next[4], -p.gravity * p.dt, 1e-15);
  EXPECT_NEAR(next[1], -p.gravity * p.dt * p.dt, 1e-15);  // symplectic: uses v+
  dyn.Step(State::Zero(), Control(0.0, p.mass * p.gravity, 0.0), &next);
  EXPECT_NEAR(next.norm(), 0.0, 1e-15);  // gravity compensation holds the object
}

TEST(ObjectDynamicsTest, JacobiansMatchFiniteDifferences) {
  ObjectDynamics dyn(Params());
  const State x = SomeState();
  const Control u(0.4, 7.0, -0.01);
  ObjectDynamics::StateJacobian fx;
  ObjectDynamics::ControlJacobian fu;
  dyn.Linearize(x, u, &fx, &fu);
  for (int i = 0; i < 6; ++i) {
    State xp = x, xm = x, fp, fm;
    xp[i] += kStep;
    xm[i] -= kStep;
    dyn.Step(xp, u, &fp);
    dyn.Step(xm, u, &fm);
    EXPECT_NEAR(((fp - fm) / (2 * kStep) - fx.col(i)).norm(), 0.0, 1e-6) << i;
  }
  for (int i = 0; i < 3; ++i) {
    Control up = u, um = u;
    State fp, fm;
    up[i] += kStep;
    um[i] -= kStep;
    dyn.Step(x, up, &fp);
    dyn.Step(x, um, &fm);
    EXPECT_NEAR(((fp - fm) / (2 * kStep) - fu.col(i)).norm(), 0.0, 1e-6) << i;
  }
}

class TrackingCostDerivativesTest : public ::testing::TestWithParam<bool> {};

TEST_P(TrackingCostDerivativesTest, MatchFiniteDifferences) {
  TrackingCostWeights w;
  w.periodic_angle = GetParam();
  TrackingCost cost(Params(), w, 4);
  Reference ref;
  ref.points.push_back({{0.0, 0.1, -3.0}, {0.1, 0.0, 0.5}, {1.0, -2.0, 3.0}});
  ref.points.push_back({{0.05, 0.1, -2.9}, {0.1, 0.0, 0.5}, {0.0, 0.0, 0.0}});
  cost.SetReference(ref);
  const State x = SomeState();
  const Control u(0.4, 7.0, -0.01);
  for (int k : {0, 3}) {
    CostDerivatives<6, 3> d;
    cost.RunningDerivatives(k, x, u, &d);
    for (int i = 0; i < 6; ++i) {
      State xp = x, xm = x;
      xp[i] += kStep;
      xm[i] -= kStep;
      const double g = (cost.Running(k, xp, u) - cost.Running(k, xm, u)) / (2 * kStep);
      EXPECT_NEAR(g, d.lx[i], 1e-4 * (1.0 + std::abs(g))) << "k " << k << " x " << i;
      CostDerivatives<6, 3> dp, dm;
      cost.RunningDerivatives(k, xp, u, &dp);
      cost.RunningDerivatives(k, xm, u, &dm);
      EXPECT_NEAR(((dp.lx - dm.lx) / (2 * kStep) - d.lxx.col(i)).norm(), 0.0, 1e-4);
      EXPECT_NEAR(((dp.lu - dm.lu) / (2 * kStep) - d.lux.col(i)).norm(), 0.0, 1e-4);
    }
    for (int i = 0; i < 3; ++i) {
      Control up = u, um = u;
      up[i] += kStep;
      um[i] -= kStep;
      const double g = (cost.Running(k, x, up) - cost.Running(k, x, um)) / (2 * kStep);
      EXPECT_NEAR(g, d.lu[i], 1e-4 * (1.0 + std::abs(g))) << "k " << k << " u " << i;
      CostDerivatives<6, 3> dp, dm;
      cost.RunningDerivatives(k, x, up, &dp);
      cost.RunningDerivatives(k, x, um, &dm);
      EXPECT_NEAR(((dp.lu - dm.lu) / (2 * kStep) - d.luu.col(i)).norm(), 0.0, 1e-4);
    }
  }
  Eigen::Matrix<double, 6, 1> vx;
  Eigen::Matrix<double, 6, 6> vxx;
  cost.TerminalDerivatives(x, &vx, &vxx);
  for (int i = 0; i < 6; ++i) {
    State xp = x, xm = x;
    xp[i] += kStep;
    xm[i] -= kStep;
    const double g = (cost.Terminal(xp) - cost.Terminal(xm)) / (2 * kStep);
    EXPECT_NEAR(g, vx[i], 1e-4 * (1.0 + std::abs(g))) << i;
    Eigen::Matrix<double, 6, 1> gp, gm;
    Eigen::Matrix<double, 6, 6> h;
    cost.TerminalDerivatives(xp, &gp, &h);
    cost.TerminalDerivatives(xm, &gm, &h);
    EXPECT_NEAR(((gp - gm) / (2 * kStep) - vxx.col(i)).norm(), 0.0, 1e-3 * (1.0 + vxx.norm()));
  }
}

INSTANTIATE_TEST_SUITE_P(AngleCost, TrackingCostDerivativesTest, ::testing::Bool());

TEST(TrackingCostTest, PeriodicAngleCostIgnoresFullTurns) {
  TrackingCost cost(Params(), TrackingCostWeights{}, 2);
  Reference ref;
  ref.points.push_back({});
  cost.SetReference(ref);
  State a = State::Zero();
  State b = State::Zero();
  b[2] = 2.0 * M_PI;
  const Control u = cost.feedforward(0);
  EXPECT_NEAR(cost.Running(0, a, u), cost.Running(0, b, u), 1e-9);
  EXPECT_NEAR(cost.Running(0, a, u), 0.0, 1e-12);
}

TEST(TrackingCostTest, RejectsBadWeights) {
  TrackingCostWeights w;
  w.control.z() = 0.0;
  EXPECT_THROW(TrackingCost(Params(), w, 3), std::invalid_argument);
  EXPECT_THROW(TrackingCost(Params(), TrackingCostWeights{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace palm::planner
