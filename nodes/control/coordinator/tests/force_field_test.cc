#include "palm/coordinator/force_field.h"

#include <gtest/gtest.h>

#include <cmath>

#include "palm/coordinator/contact_point.h"
#include "palm/coordinator/workspace.h"

namespace palm::coordinator {
namespace {

// Fig. 4 regions: workspace disc at the origin (radius 5 cm), object centre 4 cm to the right.
class ForceFieldRegionsTest : public ::testing::Test {
 protected:
  CircleWorkspace workspace_{Eigen::Vector2d::Zero(), 0.05};
  ForceFieldSettings settings_;
  ForceField field_{settings_};
  Eigen::Vector2d object_{0.04, 0.0};
};

TEST_F(ForceFieldRegionsTest, PullsTowardObjectFarFromTheEdge) {
  // Finger at the workspace centre, far from the object: F_e = K_e (x_c - x), F_s negligible.
  const FieldOutput out =
      field_.Evaluate({Eigen::Vector2d::Zero(), object_, object_, {-1.0, 0.0}}, workspace_);
  EXPECT_EQ(out.region, FieldRegion::kInside);
  EXPECT_NEAR((out.attraction - settings_.k_e * object_).norm(), 0.0, 1e-12);
  EXPECT_NEAR(out.push_off.norm(), 0.0, 1e-12);  // ||x - x_w|| = 0
  EXPECT_GT(out.force.x(), 0.0);
}

TEST_F(ForceFieldRegionsTest, PushesOffTheSurfaceNearTheEdge) {
  // Finger on the object's left surface (r = 1.5 cm) near the workspace edge, normal pointing -x
  // toward... use the surface point facing +y at 4.5 cm from x_w.
  const Eigen::Vector2d x(0.04, 0.015);
  const Eigen::Vector2d n(0.0, 1.0);
  const FieldOutput out = field_.Evaluate({x, object_, object_, n}, workspace_);
  EXPECT_EQ(out.region, FieldRegion::kInside);
  const double dw = x.norm();
  const double expected_push = settings_.k_s * dw * std::exp(-settings_.a * 0.015 * 0.015);
  EXPECT_NEAR(out.push_off.y(), expected_push, 1e-9);
  const double l2 = settings_.length_scale * settings_.length_scale;
  EXPECT_NEAR(out.attraction.y(), settings_.k_e * -0.015 / (1.0 + dw * dw / l2), 1e-9);
  EXPECT_GT(out.force.dot(n), 0.0);  // net outward: the finger leaves the surface
  // ... and it wins against a light grip, loses against a firm one.
  EXPECT_TRUE(field_.FieldWins(out.force, Eigen::Vector2d(0.0, -0.5), n));
  EXPECT_FALSE(field_.FieldWins(out.force, Eigen::Vector2d(0.0, -50.0), n));
}

TEST_F(ForceFieldRegionsTest, SpringsBackOutsideTheWorkspace) {
  const Eigen::Vector2d x(0.0, -0.08);
  const FieldOutput out = field_.Evaluate({x, object_, object_, {0.0, -1.0}}, workspace_);
  EXPECT_EQ(out.region, FieldRegion::kOutside);
  EXPECT_NEAR((out.force - settings_.k_k * (Eigen::Vector2d::Zero() - x)).norm(), 0.0, 1e-12);
  EXPECT_GT(out.force.y(), 0.0);
}

TEST(WorkspaceTest, PolygonSignedDistanceAndCentre) {
  const PolygonWorkspace square({{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}, {0.0, 0.1}});
  EXPECT_NEAR((square.centre() - Eigen::Vector2d(0.05, 0.05)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(square.SignedDistance({0.05, 0.05}), -0.05, 1e-12);
  EXPECT_NEAR(square.SignedDistance({0.15, 0.05}), 0.05, 1e-12);
  EXPECT_TRUE(square.Contains({0.01, 0.09}));
  EXPECT_THROW(PolygonWorkspace({{0.0, 0.0}, {1.0, 0.0}}), std::invalid_argument);
  EXPECT_THROW(PolygonWorkspace({{0.0, 0.0}, {0.1, 0.0}, {0.0, 0.1}}, {1.0, 1.0}),
               std::invalid_argument);
  EXPECT_THROW(CircleWorkspace({0.0, 0.0}, 0.0), std::invalid_argument);
}

// The nearest point of a workspace: the point itself inside, else the boundary's nearest (known
// answers on a square and a disc).
TEST(WorkspaceTest, NearestPointWithinTheWorkspace) {
  const PolygonWorkspace square({{0.0, 0.0}, {0.1, 0.0}, {0.1, 0.1}, {0.0, 0.1}});
  EXPECT_EQ(square.Nearest({0.03, 0.04}), Eigen::Vector2d(0.03, 0.04));
  EXPECT_TRUE(square.Nearest({0.05, -50.0}).isApprox(Eigen::Vector2d(0.05, 0.0)));
  EXPECT_TRUE(square.Nearest({0.3, 0.07}).isApprox(Eigen::Vector2d(0.1, 0.07)));
  EXPECT_TRUE(square.Nearest({-1.0, 2.0}).isApprox(Eigen::Vector2d(0.0, 0.1)));  // a corner
  const CircleWorkspace disc({0.1, 0.0}, 0.05);
  EXPECT_EQ(disc.Nearest({0.12, 0.01}), Eigen::Vector2d(0.12, 0.01));
  EXPECT_TRUE(disc.Nearest({0.1, -3.0}).isApprox(Eigen::Vector2d(0.1, -0.05)));
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(7.0, -9.0), Eigen::Vector2d(-0.2, 0.05)}) {
    EXPECT_NEAR(square.SignedDistance(square.Nearest(p)), 0.0, 1e-12);
    EXPECT_NEAR(disc.SignedDistance(disc.Nearest(p)), 0.0, 1e-12);
  }
}

TEST(ContactPointTest, ChoosesBoundaryPointNearestWorkspaceCentre) {
  const auto disc = sim::ObjectShape::FromRadii({0.0, 2.0, 4.0}, {0.03, 0.03, 0.03});
  ContactPointSettings s;
  // Workspace centre straight above the object at (0.1, 0.2); object at (0.1, 0.1) rotated 0.5.
  const ContactTarget t =
      ChooseContactPoint(disc, {0.1, 0.1, 0.5}, Eigen::Vector3d::Zero(), {0.1, 0.2}, s);
  EXPECT_NEAR((t.point - Eigen::Vector2d(0.1, 0.13)).norm(), 0.0, 1e-4);
  EXPECT_NEAR((t.normal - Eigen::Vector2d(0.0, 1.0)).norm(), 0.0, 1e-3);
  EXPECT_NEAR(std::remainder(t.theta - (M_PI / 2 - 0.5), 2 * M_PI), 0.0, 1e-3);
  // Skewed by the predicted rotation: spinning at 1 rad/s with 0.2 s lookahead picks the material
  // point that will be on top then, currently 0.2 rad clockwise of the top.
  s.lookahead_time = 0.2;
  const ContactTarget skewed =
      ChooseContactPoint(disc, {0.1, 0.1, 0.5}, {0.0, 0.0, 1.0}, {0.1, 0.2}, s);
  EXPECT_NEAR(std::remainder(skewed.theta - (M_PI / 2 - 0.7), 2 * M_PI), 0.0, 1e-3);
}

TEST(ForceFieldTest, RejectsBadSettings) {
  ForceFieldSettings s;
  s.length_scale = 0.0;
  EXPECT_THROW(ForceField{s}, std::invalid_argument);
  s = {};
  s.k_k = -1.0;
  EXPECT_THROW(ForceField{s}, std::invalid_argument);
}

}  // namespace
}  // namespace palm::coordinator
