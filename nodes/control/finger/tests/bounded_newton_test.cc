#include "palm/finger/bounded_newton.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <limits>
#include <random>

namespace palm::finger {
namespace {

// Exact 2-D box QP by enumeration: interior optimum, each of the four edges, the four corners.
Eigen::Vector2d BoxQpByEnumeration(const Eigen::Matrix2d& a, const Eigen::Vector2d& f,
                                   const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Eigen::Matrix2d h = a.transpose() * a;
  const Eigen::Vector2d b = a.transpose() * f;
  auto cost = [&](const Eigen::Vector2d& t) { return (a * t - f).squaredNorm(); };
  auto inside = [&](const Eigen::Vector2d& t) {
    return (t.array() >= lo.array() - 1e-12).all() && (t.array() <= hi.array() + 1e-12).all();
  };
  Eigen::Vector2d best = lo;
  double best_cost = std::numeric_limits<double>::infinity();
  auto consider = [&](const Eigen::Vector2d& t) {
    if (inside(t) && cost(t) < best_cost) {
      best = t;
      best_cost = cost(t);
    }
  };
  consider(h.inverse() * b);
  for (int i = 0; i < 2; ++i) {
    const int j = 1 - i;
    for (double fixed : {lo[i], hi[i]}) {
      Eigen::Vector2d t;
      t[i] = fixed;
      t[j] = std::clamp((b[j] - h(j, i) * fixed) / h(j, j), lo[j], hi[j]);
      consider(t);
    }
  }
  for (double x : {lo[0], hi[0]}) {
    for (double y : {lo[1], hi[1]}) consider(Eigen::Vector2d(x, y));
  }
  return best;
}

TEST(BoundedNewtonTest, InsideLimitsIsJTransposeF) {
  const Eigen::Matrix2d j = (Eigen::Matrix2d() << 0.1, -0.05, 0.02, 0.08).finished();
  const Eigen::Vector2d f(3.0, -2.0);
  BoundedNewton solver;
  const auto r = solver.Solve(j, f, Eigen::Vector2d::Constant(-5), Eigen::Vector2d::Constant(5),
                              Eigen::Vector2d::Zero());
  EXPECT_EQ(r.status, BoundedNewtonStatus::kOk);
  EXPECT_NEAR((r.tau - j.transpose() * f).norm(), 0.0, 1e-12);
  EXPECT_NEAR(r.residual, 0.0, 1e-9);
  EXPECT_FALSE(r.saturated);
  EXPECT_LE(r.iterations, 2);
}

TEST(BoundedNewtonTest, ExactlyAtTheLimit) {
  const Eigen::Matrix2d j = Eigen::Matrix2d::Identity() * 0.1;
  const Eigen::Vector2d f(10.0, 0.0);  // needs tau = (1, 0): exactly at tau_max[0]
  BoundedNewton solver;
  const auto r = solver.Solve(j, f, Eigen::Vector2d::Constant(-1), Eigen::Vector2d::Constant(1),
                              Eigen::Vector2d(0.3, 0.3));
  EXPECT_NEAR((r.tau - Eigen::Vector2d(1.0, 0.0)).norm(), 0.0, 1e-12);
  EXPECT_TRUE(r.saturated);
  EXPECT_NEAR(r.residual, 0.0, 1e-9);
}

TEST(BoundedNewtonTest, BeyondLimitsMatchesEnumeratedBoxQpAndGrid) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BoundedNewton solver;
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::Matrix2d j;
    j << 0.1 + 0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng), 0.1 + 0.05 * u(rng);
    const Eigen::Vector2d f(30.0 * u(rng), 30.0 * u(rng));
    const Eigen::Vector2d lo(-1.0 - 0.5 * std::abs(u(rng)), -0.5);
    const Eigen::Vector2d hi(0.8, 1.0 + 0.5 * std::abs(u(rng)));
    const Eigen::Vector2d warm(u(rng), u(rng));
    const auto r = solver.Solve(j, f, lo, hi, warm);
    ASSERT_EQ(r.status, BoundedNewtonStatus::kOk) << trial;
    const Eigen::Matrix2d a = j.transpose().inverse();
    const Eigen::Vector2d exact = BoxQpByEnumeration(a, f, lo, hi);
    EXPECT_NEAR((r.tau - exact).norm(), 0.0, 1e-9) << trial;
    EXPECT_LE(r.iterations, 4) << trial;
    EXPECT_TRUE((r.tau.array() >= lo.array()).all() && (r.tau.array() <= hi.array()).all());
    if (trial < 5) {  // brute-force grid: nothing on it is better than the solution
      double grid_best = std::numeric_limits<double>::infinity();
      for (int ix = 0; ix <= 200; ++ix) {
        for (int iy = 0; iy <= 200; ++iy) {
          const Eigen::Vector2d t(lo[0] + (hi[0] - lo[0]) * ix / 200.0,
                                  lo[1] + (hi[1] - lo[1]) * iy / 200.0);
          grid_best = std::min(grid_best, (a * t - f).norm());
        }
      }
      EXPECT_LE(r.residual, grid_best + 1e-9) << trial;
    }
  }
}

TEST(BoundedNewtonTest, SingularJacobianIsDampedAndFeasible) {
  const Eigen::Matrix2d j = (Eigen::Matrix2d() << 0.1, 0.1, 0.05, 0.05).finished();  // rank 1
  BoundedNewton solver;
  const auto r = solver.Solve(j, Eigen::Vector2d(5.0, 1.0), Eigen::Vector2d::Constant(-1),
                              Eigen::Vector2d::Constant(1), Eigen::Vector2d::Zero());
  EXPECT_EQ(r.status, BoundedNewtonStatus::kIllConditioned);
  EXPECT_TRUE(r.tau.allFinite());
  EXPECT_TRUE((r.tau.array().abs() <= 1.0).all());
}

TEST(BoundedNewtonTest, InvalidInputIsAStatus) {
  BoundedNewton solver;
  Eigen::Matrix2d j = Eigen::Matrix2d::Identity();
  j(0, 1) = std::nan("");
  auto r = solver.Solve(j, Eigen::Vector2d::Ones(), Eigen::Vector2d::Constant(-1),
                        Eigen::Vector2d::Constant(1), Eigen::Vector2d::Zero());
  EXPECT_EQ(r.status, BoundedNewtonStatus::kInvalidInput);
  EXPECT_EQ(r.tau, Eigen::Vector2d::Zero());
  r = solver.Solve(Eigen::Matrix2d::Identity(), Eigen::Vector2d::Ones(),
                   Eigen::Vector2d::Constant(1), Eigen::Vector2d::Constant(-1),
                   Eigen::Vector2d::Zero());
  EXPECT_EQ(r.status, BoundedNewtonStatus::kInvalidInput);
}

TEST(BoundedNewtonTest, RejectsBadSettings) {
  BoundedNewtonSettings s;
  s.max_iterations = 0;
  EXPECT_THROW(BoundedNewton{s}, std::invalid_argument);
  s = {};
  s.damping = 0.0;
  EXPECT_THROW(BoundedNewton{s}, std::invalid_argument);
}

}  // namespace
}  // namespace palm::finger
