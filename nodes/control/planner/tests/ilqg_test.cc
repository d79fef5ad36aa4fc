// iLQG on a linear model with quadratic cost must reproduce the finite-horizon LQR solution.

#include "palm/planner/ilqg.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <vector>

namespace palm::planner {
namespace {

constexpr int kNx = 2;
constexpr int kNu = 1;
using Mx = Eigen::Matrix<double, kNx, kNx>;
using Mu = Eigen::Matrix<double, kNx, kNu>;
using Vx = Eigen::Matrix<double, kNx, 1>;
using Vu = Eigen::Matrix<double, kNu, 1>;

class LinearDynamics final : public DynamicsModel<kNx, kNu> {
 public:
  LinearDynamics(const Mx& a, const Mu& b) : a_(a), b_(b) {}
  void Step(const State& x, const Control& u, State* x_next) const override {
    *x_next = a_ * x + b_ * u;
  }
  void Linearize(const State&, const Control&, StateJacobian* fx,
                 ControlJacobian* fu) const override {
    *fx = a_;
    *fu = b_;
  }

 private:
  Mx a_;
  Mu b_;
};

class QuadraticCost final : public CostModel<kNx, kNu> {
 public:
  QuadraticCost(const Mx& q, const Eigen::Matrix<double, kNu, kNu>& r, const Mx& qf)
      : q_(q), r_(r), qf_(qf) {}
  double Running(int, const State& x, const Control& u) const override {
    return 0.5 * x.dot(q_ * x) + 0.5 * u.dot(r_ * u);
  }
  void RunningDerivatives(int, const State& x, const Control& u,
                          CostDerivatives<kNx, kNu>* d) const override {
    d->lx = q_ * x;
    d->lu = r_ * u;
    d->lxx = q_;
    d->luu = r_;
    d->lux.setZero();
  }
  double Terminal(const State& x) const override { return 0.5 * x.dot(qf_ * x); }
  void TerminalDerivatives(const State& x, Vx* vx, Mx* vxx) const override {
    *vx = qf_ * x;
    *vxx = qf_;
  }

 private:
  Mx q_;
  Eigen::Matrix<double, kNu, kNu> r_;
  Mx qf_;
};

struct LqrProblem {
  Mx a = (Mx() << 1.0, 0.1, 0.0, 1.0).finished();
  Mu b = (Mu() << 0.005, 0.1).finished();
  Mx q = (Mx() << 2.0, 0.0, 0.0, 0.5).finished();
  Eigen::Matrix<double, 1, 1> r = Eigen::Matrix<double, 1, 1>::Constant(0.1);
  Mx qf = (Mx() << 20.0, 0.0, 0.0, 5.0).finished();
};

// Finite-horizon discrete LQR by the Riccati recursion: u_k = -K_k x_k.
std::vector<Eigen::Matrix<double, kNu, kNx>> RiccatiGains(const LqrProblem& p, int n) {
  std::vector<Eigen::Matrix<double, kNu, kNx>> gains(static_cast<std::size_t>(n));
  Mx s = p.qf;
  for (int k = n - 1; k >= 0; --k) {
    const Eigen::Matrix<double, 1, 1> m = p.r + p.b.transpose() * s * p.b;
    gains[k] = m.inverse() * p.b.transpose() * s * p.a;
    s = p.q + p.a.transpose() * s * (p.a - p.b * gains[k]);
  }
  return gains;
}

TEST(IlqgSolverTest, LinearQuadraticMatchesFiniteHorizonLqr) {
  const LqrProblem p;
  const int n = 10;
  LinearDynamics dynamics(p.a, p.b);
  QuadraticCost cost(p.q, p.r, p.qf);
  IlqgSolver<kNx, kNu> solver(dynamics, cost, n);
  const Vx x0(1.0, -0.5);
  const IlqgResult result = solver.Solve(x0);
  EXPECT_EQ(result.status, IlqgStatus::kConverged);
  EXPECT_LE(result.iterations, 2);  // exact after one Newton step, confirmed by the second

  const auto gains = RiccatiGains(p, n);
  Vx x = x0;
  for (int k = 0; k < n; ++k) {
    const Vu u = -gains[k] * x;
    EXPECT_NEAR(solver.controls()[k][0], u[0], 1e-9) << "k = " << k;
    EXPECT_NEAR((solver.gains()[k] + gains[k]).norm(), 0.0, 1e-9) << "k = " << k;
    x = p.a * x + p.b * u;
    EXPECT_NEAR((solver.states()[k + 1] - x).norm(), 0.0, 1e-9) << "k = " << k;
  }
}

TEST(IlqgSolverTest, WarmStartAtOptimumConvergesInOneIteration) {
  const LqrProblem p;
  LinearDynamics dynamics(p.a, p.b);
  QuadraticCost cost(p.q, p.r, p.qf);
  IlqgSolver<kNx, kNu> solver(dynamics, cost, 10);
  const Vx x0(1.0, -0.5);
  const IlqgResult first = solver.Solve(x0);
  const IlqgResult second = solver.Solve(x0);
  EXPECT_EQ(second.status, IlqgStatus::kConverged);
  EXPECT_EQ(second.iterations, 1);
  EXPECT_NEAR(second.cost, first.cost, 1e-12);
}

TEST(IlqgSolverTest, ShiftControlsDropsFirstAndRepeatsLast) {
  const LqrProblem p;
  LinearDynamics dynamics(p.a, p.b);
  QuadraticCost cost(p.q, p.r, p.qf);
  IlqgSolver<kNx, kNu> solver(dynamics, cost, 3);
  for (int k = 0; k < 3; ++k) solver.SetControl(k, Vu::Constant(k + 1.0));
  solver.ShiftControls();
  EXPECT_EQ(solver.controls()[0][0], 2.0);
  EXPECT_EQ(solver.controls()[1][0], 3.0);
  EXPECT_EQ(solver.controls()[2][0], 3.0);
}

TEST(IlqgSolverTest, RejectsBadConfiguration) {
  const LqrProblem p;
  LinearDynamics dynamics(p.a, p.b);
  QuadraticCost cost(p.q, p.r, p.qf);
  EXPECT_THROW((IlqgSolver<kNx, kNu>(dynamics, cost, 0)), std::invalid_argument);
  IlqgSettings bad;
  bad.regularization_factor = 1.0;
  EXPECT_THROW((IlqgSolver<kNx, kNu>(dynamics, cost, 5, bad)), std::invalid_argument);
}

TEST(IlqgSolverTest, NonFiniteInitialStateIsReported) {
  const LqrProblem p;
  LinearDynamics dynamics(p.a, p.b);
  QuadraticCost cost(p.q, p.r, p.qf);
  IlqgSolver<kNx, kNu> solver(dynamics, cost, 5);
  const IlqgResult r = solver.Solve(Vx(std::nan(""), 0.0));
  EXPECT_EQ(r.status, IlqgStatus::kNonFinite);
}

}  // namespace
}  // namespace palm::planner
