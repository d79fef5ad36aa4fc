#include "palm/coordinator/contact_force_qp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <random>
#include <string>
#include <vector>

namespace palm::coordinator {
namespace {

constexpr double kRadius = 0.03;
constexpr double kMass = 1.0;
constexpr double kG = 9.81;

// A contact on a disc of radius kRadius at polar angle theta (world = body, no rotation).
ContactInput OnDisc(int id, double theta, double max_force = INFINITY) {
  ContactInput c;
  c.id = id;
  c.normal = {std::cos(theta), std::sin(theta)};
  c.offset = kRadius * c.normal;
  c.max_force = max_force;
  return c;
}

Eigen::Vector3d WrenchOf(const std::vector<ContactInput>& c,
                         const std::vector<Eigen::Vector2d>& f) {
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < c.size(); ++i) {
    w += Eigen::Vector3d(f[i].x(), f[i].y(),
                         -f[i].x() * c[i].offset.y() + f[i].y() * c[i].offset.x());
  }
  return w;
}

// Every behavioural test runs with both solvers.
class ContactForceQpTest : public ::testing::TestWithParam<QpSolver> {
 protected:
  ContactForceQpSettings Settings() const {
    ContactForceQpSettings s;
    s.solver = GetParam();
    return s;
  }
};

std::string SolverName(const ::testing::TestParamInfo<QpSolver>& info) {
  return info.param == QpSolver::kActiveSet ? "ActiveSet" : "Slsqp";
}

TEST_P(ContactForceQpTest, TwoOpposedFingersSplitTheLoadWithFrictionCone) {
  ContactForceQpSettings s = Settings();
  s.friction_coefficient = 0.5;
  ContactForceQp qp(s);
  const std::vector<ContactInput> c = {OnDisc(1, 0.0), OnDisc(2, M_PI)};
  std::vector<Eigen::Vector2d> f(2);
  const Eigen::Vector3d w(0.0, kMass * kG, 0.0);
  const QpResult r = qp.Solve(w, c, f);
  EXPECT_EQ(r.status, QpStatus::kOk);
  EXPECT_LT(r.force_residual, 1e-3);
  // Each finger carries half the weight; the minimal squeeze puts both on the cone edge.
  EXPECT_NEAR(f[0].y(), 0.5 * kMass * kG, 1e-3);
  EXPECT_NEAR(f[1].y(), 0.5 * kMass * kG, 1e-3);
  EXPECT_NEAR(f[0].x(), -0.5 * kMass * kG / 0.5, 1e-3);
  EXPECT_NEAR(f[0].x(), -f[1].x(), 1e-6);  // normal components equal and opposite
}

TEST_P(ContactForceQpTest, StickyContactMinimumNormRespectsMinimumSqueeze) {
  ContactForceQpSettings s = Settings();
  s.min_normal_force = 0.5;
  ContactForceQp qp(s);
  const std::vector<ContactInput> c = {OnDisc(1, 0.0), OnDisc(2, M_PI)};
  std::vector<Eigen::Vector2d> f(2);
  const QpResult r = qp.Solve(Eigen::Vector3d(0.0, kMass * kG, 0.0), c, f);
  EXPECT_EQ(r.status, QpStatus::kOk);
  EXPECT_NEAR(f[0].y(), 0.5 * kMass * kG, 1e-3);
  EXPECT_NEAR(f[1].y(), 0.5 * kMass * kG, 1e-3);
  EXPECT_NEAR(f[0].x(), -0.5, 1e-6);
  EXPECT_NEAR(f[1].x(), 0.5, 1e-6);
}

TEST_P(ContactForceQpTest, ThreeFingersMeetTheTenMilliNewtonTarget) {
  ContactForceQpSettings s = Settings();
  s.friction_coefficient = 0.8;
  s.min_normal_force = 0.2;
  ContactForceQp qp(s);
  const std::vector<ContactInput> c = {OnDisc(4, -0.4), OnDisc(7, M_PI + 0.3),
                                       OnDisc(9, -M_PI / 2)};
  std::vector<Eigen::Vector2d> f(3);
  for (int k = 0; k < 50; ++k) {
    const double t = 0.02 * k;
    const Eigen::Vector3d w(3.0 * std::sin(t), kMass * kG + 5.0 * std::cos(t),
                            0.05 * std::sin(2 * t));
    const QpResult r = qp.Solve(w, c, f);
    ASSERT_EQ(r.status, QpStatus::kOk) << k;
    EXPECT_LT(r.force_residual, 0.01) << k;
    EXPECT_NEAR((WrenchOf(c, f) - r.wrench).norm(), 0.0, 1e-12);
    for (std::size_t i = 0; i < c.size(); ++i) {
      EXPECT_LE(f[i].dot(c[i].normal), -0.2 + 1e-9);
      const double ft = f[i].dot(Eigen::Vector2d(-c[i].normal.y(), c[i].normal.x()));
      EXPECT_LE(std::abs(ft), 0.8 * -f[i].dot(c[i].normal) + 1e-9);
    }
  }
}

TEST_P(ContactForceQpTest, NeverPullsAndReportsUnachievableWrench) {
  ContactForceQp qp(Settings());
  // One finger on the right side cannot pull the object to the right.
  const std::vector<ContactInput> c = {OnDisc(1, 0.0)};
  std::vector<Eigen::Vector2d> f(1);
  const QpResult r = qp.Solve(Eigen::Vector3d(5.0, 0.0, 0.0), c, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  EXPECT_LE(f[0].dot(c[0].normal), 1e-9);
  EXPECT_NEAR(f[0].norm(), 0.0, 1e-6);  // least-squares best: do nothing
  EXPECT_NEAR(r.force_residual, 5.0, 1e-6);
}

TEST_P(ContactForceQpTest, ForceBoundGivesLeastSquaresBest) {
  ContactForceQp qp(Settings());
  const std::vector<ContactInput> c = {OnDisc(1, -M_PI / 2, 3.0)};  // under the object
  std::vector<Eigen::Vector2d> f(1);
  const QpResult r = qp.Solve(Eigen::Vector3d(0.0, kMass * kG, 0.0), c, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  EXPECT_NEAR(f[0].y(), 3.0, 1e-5) << r.nlopt_code << " it " << r.iterations;
  EXPECT_NEAR(r.force_residual, kMass * kG - 3.0, 1e-5);
}

TEST_P(ContactForceQpTest, ChangingFingerSetsAndWarmStart) {
  ContactForceQp qp(Settings());
  std::vector<Eigen::Vector2d> f(kMaxFingers);
  const Eigen::Vector3d w(0.5, kMass * kG, 0.01);
  std::vector<ContactInput> c = {OnDisc(1, 0.2), OnDisc(2, M_PI - 0.2), OnDisc(3, -M_PI / 2)};
  QpResult first = qp.Solve(w, c, f);
  ASSERT_EQ(first.status, QpStatus::kOk);
  QpResult again = qp.Solve(w, c, f);
  ASSERT_EQ(again.status, QpStatus::kOk);
  EXPECT_LE(again.iterations, first.iterations);
  // Finger 2 leaves, finger 5 joins, order changes.
  c = {OnDisc(5, M_PI / 2 + 1.0), OnDisc(3, -M_PI / 2), OnDisc(1, 0.2)};
  QpResult r = qp.Solve(w, c, f);
  EXPECT_EQ(r.status, QpStatus::kOk);
  EXPECT_LT(r.force_residual, 0.01);
  // Zero fingers, then sixteen.
  r = qp.Solve(w, std::span<const ContactInput>{}, f);
  EXPECT_EQ(r.status, QpStatus::kNoContacts);
  c.clear();
  for (int i = 0; i < kMaxFingers; ++i) c.push_back(OnDisc(100 + i, 2.0 * M_PI * i / kMaxFingers));
  r = qp.Solve(w, c, f);
  EXPECT_EQ(r.status, QpStatus::kOk);
  EXPECT_LT(r.force_residual, 0.01);
  c.push_back(OnDisc(200, 0.1));
  std::vector<Eigen::Vector2d> big(c.size());
  EXPECT_EQ(qp.Solve(w, c, big).status, QpStatus::kInvalidInput);  // 17 > max_fingers
}

TEST_P(ContactForceQpTest, InvalidInputAndSettings) {
  ContactForceQp qp(Settings());
  std::vector<ContactInput> c = {OnDisc(1, 0.0)};
  c[0].normal.x() = NAN;
  std::vector<Eigen::Vector2d> f(1);
  EXPECT_EQ(qp.Solve(Eigen::Vector3d::Zero(), c, f).status, QpStatus::kInvalidInput);
  ContactForceQpSettings s = Settings();
  s.max_fingers = 0;
  EXPECT_THROW(ContactForceQp{s}, std::invalid_argument);
  s = Settings();
  s.friction_coefficient = -1.0;
  EXPECT_THROW(ContactForceQp{s}, std::invalid_argument);
}

TEST_P(ContactForceQpTest, KnownAnswerOpposedFingersWithRegularization) {
  // Fingers at (+-R, 0), sticky, no squeeze: f_i = (0, w_y / (2 + lambda)) exactly.
  ContactForceQpSettings s = Settings();
  s.regularization = 0.1;
  ContactForceQp qp(s);
  const std::vector<ContactInput> c = {OnDisc(1, 0.0), OnDisc(2, M_PI)};
  std::vector<Eigen::Vector2d> f(2);
  const QpResult r = qp.Solve(Eigen::Vector3d(0.0, kMass * kG, 0.0), c, f);
  const double tol = GetParam() == QpSolver::kActiveSet ? 1e-12 : 1e-6;
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);  // lambda = 0.1 leaves 0.44 N short
  for (int i = 0; i < 2; ++i) {
    EXPECT_NEAR(f[i].x(), 0.0, tol);
    EXPECT_NEAR(f[i].y(), kMass * kG / 2.1, tol);
  }
}

TEST_P(ContactForceQpTest, KnownAnswerForceBoundOnTheArc) {
  // A contact at the centre of mass (no moment arm) under the object: the objective is isotropic
  // in f, so the optimum is the radial projection of w / (1 + lambda) onto the disk of radius 3.
  ContactForceQp qp(Settings());
  ContactInput c;
  c.id = 3;
  c.offset.setZero();
  c.normal = {0.0, -1.0};
  c.max_force = 3.0;
  const std::vector<ContactInput> cs = {c};
  std::vector<Eigen::Vector2d> f(1);
  const Eigen::Vector2d target(1.0, kMass * kG);
  const QpResult r = qp.Solve(Eigen::Vector3d(target.x(), target.y(), 0.0), cs, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  const Eigen::Vector2d expected = 3.0 * target.normalized();
  const double tol = GetParam() == QpSolver::kActiveSet ? 1e-12 : 1e-5;
  EXPECT_NEAR(f[0].x(), expected.x(), tol);
  EXPECT_NEAR(f[0].y(), expected.y(), tol);
  EXPECT_LE(f[0].norm(), 3.0 + 1e-12);
}

TEST_P(ContactForceQpTest, KnownAnswerInfeasibleFrictionDemand) {
  // One contact at the centre of mass with normal +x and mu = 0.5 cannot hold the weight without
  // a net push in x: the optimum projects (0, w_y) / (1 + lambda) onto the cone side
  // f = s (-1, 0.5), s = 0.5 w_y / (1.25 (1 + lambda)).
  ContactForceQpSettings s = Settings();
  s.friction_coefficient = 0.5;
  ContactForceQp qp(s);
  ContactInput c;
  c.offset.setZero();
  c.normal = {1.0, 0.0};
  const std::vector<ContactInput> cs = {c};
  std::vector<Eigen::Vector2d> f(1);
  const QpResult r = qp.Solve(Eigen::Vector3d(0.0, kMass * kG, 0.0), cs, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  const double scale = 0.5 * kMass * kG / (1.25 * (1.0 + s.regularization));
  // The active-set solver is exact to roundoff of its dual point z = W r / lambda (~1e6 here).
  const double tol = GetParam() == QpSolver::kActiveSet ? 1e-9 : 1e-5;
  EXPECT_NEAR(f[0].x(), -scale, tol);
  EXPECT_NEAR(f[0].y(), 0.5 * scale, tol);
}

TEST_P(ContactForceQpTest, NanInputsAndNoContacts) {
  ContactForceQp qp(Settings());
  std::vector<Eigen::Vector2d> f(2, Eigen::Vector2d::Constant(7.0));
  std::vector<ContactInput> c = {OnDisc(1, 0.0), OnDisc(2, M_PI)};
  EXPECT_EQ(qp.Solve(Eigen::Vector3d(0.0, NAN, 0.0), c, f).status, QpStatus::kInvalidInput);
  EXPECT_EQ(f[0], Eigen::Vector2d::Zero());
  c[1].offset.y() = NAN;
  EXPECT_EQ(qp.Solve(Eigen::Vector3d(0.0, 1.0, 0.0), c, f).status, QpStatus::kInvalidInput);
  c[1] = OnDisc(2, M_PI);
  c[0].max_force = NAN;
  EXPECT_EQ(qp.Solve(Eigen::Vector3d(0.0, 1.0, 0.0), c, f).status, QpStatus::kInvalidInput);
  c[0].max_force = INFINITY;
  std::vector<Eigen::Vector2d> small(1);
  EXPECT_EQ(qp.Solve(Eigen::Vector3d(0.0, 1.0, 0.0), c, small).status, QpStatus::kInvalidInput);
  // After refused inputs the solver still works; zero contacts report the whole wrench.
  EXPECT_EQ(qp.Solve(Eigen::Vector3d(0.0, 1.0, 0.0), c, f).status, QpStatus::kOk);
  const QpResult none = qp.Solve(Eigen::Vector3d(3.0, 4.0, 0.0), {}, f);
  EXPECT_EQ(none.status, QpStatus::kNoContacts);
  EXPECT_DOUBLE_EQ(none.residual, 5.0);
}

INSTANTIATE_TEST_SUITE_P(Solvers, ContactForceQpTest,
                         ::testing::Values(QpSolver::kActiveSet, QpSolver::kSlsqp), SolverName);

// ---- the active-set solver against SLSQP on random instances ----

struct Instance {
  ContactForceQpSettings settings;
  std::vector<ContactInput> contacts;
  Eigen::Vector3d wrench = Eigen::Vector3d::Zero();
};

double Objective(const Instance& p, const std::vector<Eigen::Vector2d>& f) {
  const Eigen::Vector3d r = p.wrench - WrenchOf(p.contacts, f);
  double reg = 0.0;
  for (std::size_t i = 0; i < p.contacts.size(); ++i) reg += f[i].squaredNorm();
  return r.dot(p.settings.wrench_weights.cwiseProduct(r)) + p.settings.regularization * reg;
}

// Largest violation of the constraints of eq. 13 (the minimum push is capped at f_max / 2).
double Violation(const Instance& p, const std::vector<Eigen::Vector2d>& f) {
  double v = 0.0;
  const double mu = p.settings.friction_coefficient;
  for (std::size_t i = 0; i < p.contacts.size(); ++i) {
    const ContactInput& c = p.contacts[i];
    const Eigen::Vector2d n = c.normal.normalized();
    const double fn = f[i].dot(n);
    const double ft = f[i].dot(Eigen::Vector2d(-n.y(), n.x()));
    v = std::max(v, fn + std::min(p.settings.min_normal_force, 0.5 * c.max_force));
    if (std::isfinite(mu)) v = std::max(v, std::abs(ft) + mu * fn);
    if (std::isfinite(c.max_force)) v = std::max(v, f[i].norm() - c.max_force);
  }
  return v;
}

// First-order optimality, independent of both solvers. The feasible set is a product of the
// per-finger sets C_i, so f is optimal iff, for every finger, min over c in C_i of
// g_i . (c - f_i) >= 0 with g_i = dJ/df_i. The minimum of a linear function over C_i is at a
// vertex, at -R g/|g| on the disk, or -infinity along a direction of recession. Returns the most
// negative of these (scaled by 1 / (1 + |g_i| (1 + |f_i|))).
double FirstOrderGap(const Instance& p, const std::vector<Eigen::Vector2d>& f) {
  const Eigen::Vector3d r = p.wrench - WrenchOf(p.contacts, f);
  const Eigen::Vector3d wr = p.settings.wrench_weights.cwiseProduct(r);
  const double mu = p.settings.friction_coefficient;
  double worst = 0.0;
  for (std::size_t i = 0; i < p.contacts.size(); ++i) {
    const ContactInput& c = p.contacts[i];
    const Eigen::Vector2d n = c.normal.normalized();
    const Eigen::Vector2d t(-n.y(), n.x());
    const Eigen::Vector2d& d = c.offset;
    const Eigen::Vector2d g =
        -2.0 * Eigen::Vector2d(wr.x() - wr.z() * d.y(), wr.y() + wr.z() * d.x()) +
        2.0 * p.settings.regularization * f[i];
    const double m = std::min(p.settings.min_normal_force, 0.5 * c.max_force);
    const double big = c.max_force;
    // Local coordinates (u, v) = (-n.x, t.x).
    const Eigen::Vector2d gl(-g.dot(n), g.dot(t));
    const Eigen::Vector2d fl(-f[i].dot(n), f[i].dot(t));
    auto feasible = [&](const Eigen::Vector2d& q) {
      const double tol = 1e-12 * (1.0 + q.norm());
      return q.x() >= m - tol && (!std::isfinite(mu) || std::abs(q.y()) <= mu * q.x() + tol) &&
             (!std::isfinite(big) || q.norm() <= big + tol);
    };
    double best = 0.0;  // c = f_i
    auto consider = [&](const Eigen::Vector2d& q) {
      if (feasible(q)) best = std::min(best, gl.dot(q - fl));
    };
    if (std::isfinite(big)) {
      if (gl.norm() > 0.0) consider(-big * gl.normalized());
      const double vm =
          std::min(std::isfinite(mu) ? mu * m : INFINITY, std::sqrt(big * big - m * m));
      consider({m, vm});
      consider({m, -vm});
      if (std::isfinite(mu)) {
        const double s = std::sqrt(1.0 + mu * mu);
        consider({big / s, big * mu / s});
        consider({big / s, -big * mu / s});
        consider({m, mu * m});
        consider({m, -mu * m});
      }
    } else {
      // Along a direction of recession g must not descend (to roundoff of its terms).
      const double scale = 1e-9 * (1.0 + 2.0 * wr.norm() * (1.0 + d.norm()) +
                                   2.0 * p.settings.regularization * f[i].norm());
      if (std::isfinite(mu)) {
        const double s = std::sqrt(1.0 + mu * mu);
        consider({m, mu * m});
        consider({m, -mu * m});
        if (gl.dot(Eigen::Vector2d(1.0, mu) / s) < -scale ||
            gl.dot(Eigen::Vector2d(1.0, -mu) / s) < -scale) {
          best = -INFINITY;
        }
      } else {
        consider({m, fl.y()});
        if (std::abs(gl.y()) > scale || gl.x() < -scale) best = -INFINITY;
      }
    }
    worst = std::min(worst, best / (1.0 + gl.norm() * (1.0 + fl.norm())));
  }
  return worst;
}

// A feasible force for contact c (for achievable wrenches).
Eigen::Vector2d RandomFeasible(const Instance& p, const ContactInput& c, std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const Eigen::Vector2d n = c.normal.normalized();
  const Eigen::Vector2d t(-n.y(), n.x());
  const double fmin = std::min(p.settings.min_normal_force, 0.5 * c.max_force);
  const double cap = std::isfinite(c.max_force) ? c.max_force : 20.0;
  const double push = fmin + unit(rng) * 0.5 * (cap - fmin);
  const double mu = std::min(p.settings.friction_coefficient, 2.0);
  Eigen::Vector2d f = -push * n + (2.0 * unit(rng) - 1.0) * mu * push * t;
  if (f.norm() > cap) f *= cap / f.norm();
  if (f.dot(n) > -fmin) f = -fmin * n;
  return f;
}

Instance RandomInstance(std::mt19937& rng) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::uniform_int_distribution<int> fingers(1, kMaxFingers);
  Instance p;
  ContactForceQpSettings& s = p.settings;
  s.warm_start = false;
  const double pick = unit(rng);
  s.regularization = pick < 0.15 ? 0.0 : pick < 0.6 ? 1e-5 : pick < 0.8 ? 1e-3 : 0.1;
  if (unit(rng) < 0.3)
    s.wrench_weights = {0.5 + unit(rng), 0.5 + unit(rng), 10.0 + 200 * unit(rng)};
  if (unit(rng) < 0.5) s.friction_coefficient = 0.2 + 1.3 * unit(rng);
  if (unit(rng) < 0.3) s.min_normal_force = 2.0 * unit(rng);
  const bool bounded = unit(rng) < 0.6;
  const int n = fingers(rng);
  for (int i = 0; i < n; ++i) {
    ContactInput c;
    c.id = 10 + i;
    const double th = 2.0 * M_PI * unit(rng);
    const double radius = 0.01 + 0.04 * unit(rng);
    c.offset = radius * Eigen::Vector2d(std::cos(th), std::sin(th));
    const double tilt = 0.6 * (unit(rng) - 0.5);
    c.normal = (1.0 + unit(rng)) * Eigen::Vector2d(std::cos(th + tilt), std::sin(th + tilt));
    if (bounded && unit(rng) < 0.8) c.max_force = 0.5 + 15.0 * unit(rng);
    p.contacts.push_back(c);
  }
  if (unit(rng) < 0.5) {
    std::vector<Eigen::Vector2d> f;
    for (const ContactInput& c : p.contacts) f.push_back(RandomFeasible(p, c, rng));
    p.wrench = WrenchOf(p.contacts, f);  // achievable
  } else {
    p.wrench = {30.0 * (unit(rng) - 0.5), 30.0 * (unit(rng) - 0.5), 1.0 * (unit(rng) - 0.5)};
  }
  return p;
}

TEST(ContactForceQpCompareTest, ActiveSetIsAtLeastAsGoodAsSlsqpOnRandomInstances) {
  std::mt19937 rng(20261212);
  int unique_compared = 0;
  int slsqp_failed = 0;
  int unachievable = 0;
  double worst_force_gap = 0.0;
  double worst_gap = 0.0;
  double worst_gap_slsqp = 0.0;
  for (int k = 0; k < 600; ++k) {
    Instance p = RandomInstance(rng);
    const std::size_t n = p.contacts.size();
    ContactForceQpSettings sa = p.settings;
    sa.solver = QpSolver::kActiveSet;
    ContactForceQpSettings ss = p.settings;
    ss.solver = QpSolver::kSlsqp;
    ContactForceQp active(sa);
    ContactForceQp slsqp(ss);
    std::vector<Eigen::Vector2d> fa(n), fs(n);
    const QpResult ra = active.Solve(p.wrench, p.contacts, fa);
    const QpResult rs = slsqp.Solve(p.wrench, p.contacts, fs);
    ASSERT_TRUE(ra.status == QpStatus::kOk || ra.status == QpStatus::kWrenchNotAchievable)
        << "instance " << k << " n " << n << " iterations " << ra.iterations;
    EXPECT_EQ(ra.nlopt_code, 0);
    const double ja = Objective(p, fa);
    const double js = Objective(p, fs);
    EXPECT_LE(ja, js + 1e-9 * std::abs(js) + 1e-12)
        << "instance " << k << " n " << n << " lambda " << p.settings.regularization
        << " slsqp status " << static_cast<int>(rs.status);
    EXPECT_LE(Violation(p, fa), 1e-9) << "instance " << k;
    // (Scaled; over 24000 instances of other seeds the worst was -7e-9, roundoff of z.)
    EXPECT_GE(FirstOrderGap(p, fa), -1e-8) << "instance " << k;
    EXPECT_NEAR((WrenchOf(p.contacts, fa) - ra.wrench).norm(), 0.0, 1e-9);
    worst_gap = std::min(worst_gap, FirstOrderGap(p, fa));
    worst_gap_slsqp = std::min(worst_gap_slsqp, FirstOrderGap(p, fs));
    if (rs.status == QpStatus::kSolverFailed) ++slsqp_failed;
    if (ra.status == QpStatus::kWrenchNotAchievable) ++unachievable;
    // lambda > 0: J is 2 lambda-strongly convex, so J(f) - J* >= lambda ||f - f*||^2 for any
    // feasible f; SLSQP's forces must lie within that distance of the active-set optimum.
    const double lambda = p.settings.regularization;
    if (lambda > 0.0 && rs.status != QpStatus::kSolverFailed) {
      double gap2 = 0.0;
      for (std::size_t i = 0; i < n; ++i) gap2 += (fa[i] - fs[i]).squaredNorm();
      const double allowed = std::max(0.0, js - ja) / lambda;
      EXPECT_LE(gap2, allowed + 1e-12 * (1.0 + 1.0 / lambda)) << "instance " << k;
      worst_force_gap = std::max(worst_force_gap, std::sqrt(gap2));
      ++unique_compared;
    }
  }
  std::cout << "unique optima compared: " << unique_compared << ", SLSQP failed: " << slsqp_failed
            << ", unachievable: " << unachievable
            << ", largest ||f_active - f_slsqp||: " << worst_force_gap
            << " N, worst scaled first-order gap: active set " << worst_gap << ", SLSQP "
            << worst_gap_slsqp << "\n";
  EXPECT_GT(unique_compared, 300);
  EXPECT_GT(unachievable, 100);
}

// Warm-started sequences with a slowly varying wrench and fingers coming and going: every solve
// still matches a cold SLSQP solve.
TEST(ContactForceQpCompareTest, WarmStartedSequencesMatchColdSlsqp) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int run = 0; run < 20; ++run) {
    Instance p = RandomInstance(rng);
    p.settings.regularization = 1e-5;
    ContactForceQpSettings sa = p.settings;
    sa.solver = QpSolver::kActiveSet;
    sa.warm_start = true;
    ContactForceQp active(sa);
    ContactForceQpSettings ss = p.settings;
    ss.solver = QpSolver::kSlsqp;
    const Eigen::Vector3d base = p.wrench;
    const std::vector<ContactInput> all = p.contacts;
    for (int k = 0; k < 40; ++k) {
      p.contacts = all;
      if (all.size() > 1 && k % 10 >= 5) {
        p.contacts.erase(p.contacts.begin() + (k % static_cast<int>(all.size())));  // one leaves
      }
      p.wrench = base + Eigen::Vector3d(std::sin(0.1 * k), std::cos(0.1 * k), 0.01 * k);
      std::vector<Eigen::Vector2d> fa(p.contacts.size()), fs(p.contacts.size());
      const QpResult ra = active.Solve(p.wrench, p.contacts, fa);
      ContactForceQp slsqp(ss);
      slsqp.Solve(p.wrench, p.contacts, fs);
      ASSERT_NE(ra.status, QpStatus::kSolverFailed) << run << " " << k;
      const double ja = Objective(p, fa);
      const double js = Objective(p, fs);
      EXPECT_LE(ja, js + 1e-9 * std::abs(js) + 1e-12) << run << " " << k;
      EXPECT_LE(Violation(p, fa), 1e-9) << run << " " << k;
    }
  }
}

TEST(ContactForceQpCompareTest, WarmStartNeedsFewerNewtonSteps) {
  ContactForceQpSettings s;
  s.friction_coefficient = 0.8;
  s.min_normal_force = 0.3;
  ContactForceQp qp(s);
  std::vector<ContactInput> c;
  for (int i = 0; i < 8; ++i) c.push_back(OnDisc(i, 2.0 * M_PI * i / 8 + 0.1, 8.0));
  std::vector<Eigen::Vector2d> f(c.size());
  int first = 0;
  int later = 0;
  for (int k = 0; k < 200; ++k) {
    const double t = 0.005 * k;
    const QpResult r = qp.Solve(
        Eigen::Vector3d(2.0 * std::sin(t), 9.81 + 3.0 * std::cos(t), 0.02 * std::sin(t)), c, f);
    ASSERT_EQ(r.status, QpStatus::kOk) << k;
    if (k == 0) first = r.iterations;
    later = std::max(later, r.iterations);
  }
  EXPECT_LE(later, std::max(first, 3));
}

}  // namespace
}  // namespace palm::coordinator
