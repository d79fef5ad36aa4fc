#include "palm/sim/linkage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "test_util.h"

namespace palm::sim {
namespace {

constexpr double kPi = std::numbers::pi;

using testing::ErrorOf;

// A non-parallelogram five-bar, to exercise the general loop closure.
LinkageParams FiveBar() {
  LinkageParams p;
  p.l1 = 0.05;
  p.l2 = 0.08;
  p.l3 = 0.07;
  p.l4 = 0.05;
  p.ground_length = 0.03;
  p.extension = 0.02;
  p.assembly_branch = +1;
  p.q1_min = 0.3;
  p.q1_max = 2.6;
  p.q4_min = 0.3;
  p.q4_max = 2.6;
  return p;
}

TEST(LinkageTest, DefaultParallelogramMatchesClosedForm) {
  const Linkage linkage{LinkageParams{}};
  const LinkageParams& p = linkage.params();
  for (double q1 = p.q1_min; q1 <= p.q1_max; q1 += 0.1) {
    for (double q4 = p.q4_min; q4 <= p.q4_max; q4 += 0.1) {
      LinkagePose pose;
      ASSERT_TRUE(linkage.ForwardKinematics({q1, q4}, &pose));
      const Eigen::Vector2d expected =
          p.l1 * Eigen::Vector2d(std::cos(q1), std::sin(q1)) +
          (p.l2 + p.extension) * Eigen::Vector2d(std::cos(q4), std::sin(q4));
      EXPECT_NEAR((pose.endpoint - expected).norm(), 0.0, 1e-12);
      EXPECT_NEAR((pose.passive - pose.elbow1).norm(), p.l2, 1e-12);
      EXPECT_NEAR((pose.passive - pose.elbow4).norm(), p.l3, 1e-12);
    }
  }
}

TEST(LinkageTest, JacobianMatchesFiniteDifferences) {
  for (const LinkageParams& params : {LinkageParams{}, FiveBar()}) {
    const Linkage linkage(params);
    const double h = 1e-7;
    int checked = 0;
    for (double q1 = params.q1_min; q1 <= params.q1_max; q1 += 0.13) {
      for (double q4 = params.q4_min; q4 <= params.q4_max; q4 += 0.13) {
        const Eigen::Vector2d q(q1, q4);
        if (linkage.IsSingular(q)) continue;
        Eigen::Matrix2d jac;
        ASSERT_TRUE(linkage.Jacobian(q, &jac));
        for (int j = 0; j < 2; ++j) {
          Eigen::Vector2d dq = Eigen::Vector2d::Zero();
          dq[j] = h;
          LinkagePose plus, minus;
          ASSERT_TRUE(linkage.ForwardKinematics(q + dq, &plus));
          ASSERT_TRUE(linkage.ForwardKinematics(q - dq, &minus));
          const Eigen::Vector2d fd = (plus.endpoint - minus.endpoint) / (2 * h);
          EXPECT_NEAR((jac.col(j) - fd).norm(), 0.0, 1e-6 * std::max(1.0, fd.norm()));
        }
        ++checked;
      }
    }
    EXPECT_GT(checked, 50);
  }
}

TEST(LinkageTest, InverseKinematicsRoundTripsOnTheConfiguredBranch) {
  for (const LinkageParams& params : {LinkageParams{}, FiveBar()}) {
    const Linkage linkage(params);
    int checked = 0;
    for (double q1 = params.q1_min + 0.01; q1 <= params.q1_max; q1 += 0.17) {
      for (double q4 = params.q4_min + 0.01; q4 <= params.q4_max; q4 += 0.17) {
        const Eigen::Vector2d q(q1, q4);
        LinkagePose pose;
        if (!linkage.ForwardKinematics(q, &pose) || linkage.IsSingular(q)) continue;
        Eigen::Vector2d solved;
        ASSERT_TRUE(linkage.InverseKinematics(pose.endpoint, q, &solved));
        EXPECT_NEAR((solved - q).norm(), 0.0, 1e-9) << q.transpose();
        ++checked;
      }
    }
    EXPECT_GT(checked, 50);
  }
}

TEST(LinkageTest, DetectsSingularConfigurations) {
  const Linkage linkage{LinkageParams{}};
  // Parallelogram folded flat: links 2 and 3 collinear, Jacobian columns parallel.
  EXPECT_TRUE(linkage.IsSingular({1.2, 1.2}));
  EXPECT_NEAR(linkage.SingularityMeasure({1.2, 1.2}), 0.0, 1e-6);
  EXPECT_FALSE(linkage.IsSingular({kPi / 2, 0.0}));
  EXPECT_NEAR(linkage.SingularityMeasure({kPi / 2, 0.0}), 1.0, 1e-9);
}

TEST(LinkageTest, EndpointForceSatisfiesStaticsAndClipsTorques) {
  const Linkage linkage(FiveBar());
  const Eigen::Vector2d q(1.4, 1.0);
  ASSERT_FALSE(linkage.IsSingular(q));
  Eigen::Matrix2d jac;
  ASSERT_TRUE(linkage.Jacobian(q, &jac));
  const Eigen::Vector2d tau(0.3, -0.2);
  const Eigen::Vector2d b = linkage.EndpointForce(q, tau);
  EXPECT_NEAR((jac.transpose() * b - tau).norm(), 0.0, 1e-12);
  const Eigen::Vector2d big = linkage.EndpointForce(q, {50.0, -50.0});
  const Eigen::Vector2d clipped = jac.transpose() * big;
  EXPECT_NEAR(clipped.x(), linkage.params().tau1_max, 1e-12);
  EXPECT_NEAR(clipped.y(), -linkage.params().tau4_max, 1e-12);
  EXPECT_EQ(linkage.ClipTorques({std::nan(""), 0.1}), Eigen::Vector2d(0.0, 0.1));
}

TEST(LinkageTest, WorkspaceIsReachableAndBounded) {
  const Linkage linkage{LinkageParams{}};
  const Eigen::Vector2d c = linkage.WorkspaceCentre();
  EXPECT_TRUE(linkage.IsReachable(c));
  EXPECT_TRUE(linkage.InWorkspace(c));
  EXPECT_GT(linkage.WorkspaceDistance(c), 0.005);
  EXPECT_FALSE(linkage.InWorkspace(c + Eigen::Vector2d(1.0, 0.0)));
  EXPECT_LT(linkage.WorkspaceDistance(c + Eigen::Vector2d(1.0, 0.0)), -0.5);
  // Every point inside the usable boundary is reachable (checked on a grid).
  int inside = 0;
  for (double x = -0.2; x <= 0.2; x += 0.004) {
    for (double y = -0.2; y <= 0.2; y += 0.004) {
      const Eigen::Vector2d p(x, y);
      if (!linkage.InWorkspace(p) || linkage.WorkspaceDistance(p) < 1e-3) continue;
      EXPECT_TRUE(linkage.IsReachable(p)) << p.transpose();
      ++inside;
    }
  }
  EXPECT_GT(inside, 30);
  EXPECT_FALSE(linkage.ReachableSamples().empty());
}

TEST(LinkageTest, RejectsBadParams) {
  LinkageParams p;
  p.l1 = -0.01;
  EXPECT_NE(ErrorOf([&] { Linkage{p}; }).find("LinkageParams.l1"), std::string::npos);
  p = LinkageParams{};
  p.q1_min = 2.0;
  p.q1_max = 1.0;
  EXPECT_NE(ErrorOf([&] { Linkage{p}; }).find("q1_min"), std::string::npos);
  p = LinkageParams{};
  p.tau4_max = 0.0;
  EXPECT_NE(ErrorOf([&] { Linkage{p}; }).find("tau4_max"), std::string::npos);
  // Links 2 and 3 far too short to meet: the loop cannot close.
  p = LinkageParams{};
  p.ground_length = 0.5;
  p.l2 = 0.01;
  p.l3 = 0.01;
  EXPECT_NE(ErrorOf([&] { Linkage{p}; }).find("cannot close"), std::string::npos);
}

}  // namespace
}  // namespace palm::sim
