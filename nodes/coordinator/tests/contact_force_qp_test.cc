#include "palm/coordinator/contact_force_qp.h"

#include <gtest/gtest.h>

#include <cmath>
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

TEST(ContactForceQpTest, TwoOpposedFingersSplitTheLoadWithFrictionCone) {
  ContactForceQpSettings s;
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

TEST(ContactForceQpTest, StickyContactMinimumNormRespectsMinimumSqueeze) {
  ContactForceQpSettings s;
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

TEST(ContactForceQpTest, ThreeFingersMeetTheTenMilliNewtonTarget) {
  ContactForceQpSettings s;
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

TEST(ContactForceQpTest, NeverPullsAndReportsUnachievableWrench) {
  ContactForceQp qp;
  // One finger on the right side cannot pull the object to the right.
  const std::vector<ContactInput> c = {OnDisc(1, 0.0)};
  std::vector<Eigen::Vector2d> f(1);
  const QpResult r = qp.Solve(Eigen::Vector3d(5.0, 0.0, 0.0), c, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  EXPECT_LE(f[0].dot(c[0].normal), 1e-9);
  EXPECT_NEAR(f[0].norm(), 0.0, 1e-6);  // least-squares best: do nothing
  EXPECT_NEAR(r.force_residual, 5.0, 1e-6);
}

TEST(ContactForceQpTest, ForceBoundGivesLeastSquaresBest) {
  ContactForceQp qp;
  const std::vector<ContactInput> c = {OnDisc(1, -M_PI / 2, 3.0)};  // under the object
  std::vector<Eigen::Vector2d> f(1);
  const QpResult r = qp.Solve(Eigen::Vector3d(0.0, kMass * kG, 0.0), c, f);
  EXPECT_EQ(r.status, QpStatus::kWrenchNotAchievable);
  EXPECT_NEAR(f[0].y(), 3.0, 1e-5) << r.nlopt_code << " it " << r.iterations;
  EXPECT_NEAR(r.force_residual, kMass * kG - 3.0, 1e-5);
}

TEST(ContactForceQpTest, ChangingFingerSetsAndWarmStart) {
  ContactForceQp qp;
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

TEST(ContactForceQpTest, InvalidInputAndSettings) {
  ContactForceQp qp;
  std::vector<ContactInput> c = {OnDisc(1, 0.0)};
  c[0].normal.x() = NAN;
  std::vector<Eigen::Vector2d> f(1);
  EXPECT_EQ(qp.Solve(Eigen::Vector3d::Zero(), c, f).status, QpStatus::kInvalidInput);
  ContactForceQpSettings s;
  s.max_fingers = 0;
  EXPECT_THROW(ContactForceQp{s}, std::invalid_argument);
  s = {};
  s.friction_coefficient = -1.0;
  EXPECT_THROW(ContactForceQp{s}, std::invalid_argument);
}

}  // namespace
}  // namespace palm::coordinator
