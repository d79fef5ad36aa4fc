#include "palm/sim/object_shape.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "test_util.h"

namespace palm::sim {
namespace {

constexpr double kPi = std::numbers::pi;

ShapeConfig Circle(double r) {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kCircle;
  c.radius = r;
  return c;
}

ShapeConfig Ellipse(double a, double b) {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kEllipse;
  c.semi_axis_x = a;
  c.semi_axis_y = b;
  return c;
}

ShapeConfig RoundedBox() {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kRoundedRectangle;
  return c;
}

using testing::ErrorOf;

TEST(PeriodicSplineTest, InterpolatesKnotsAndIsPeriodic) {
  std::vector<double> x{0.0, 1.0, 2.5, 4.0, 5.5};
  std::vector<double> y;
  for (double xi : x) y.push_back(std::sin(xi) + 2.0);
  const PeriodicSpline s(x, y);
  for (std::size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(s(x[i]), y[i], 1e-14);
  for (double t : {0.3, 2.0, 5.9}) {
    const auto a = s.Evaluate(t);
    const auto b = s.Evaluate(t + 2.0 * kPi);
    const auto c = s.Evaluate(t - 4.0 * kPi);
    EXPECT_NEAR(a.value, b.value, 1e-12);
    EXPECT_NEAR(a.first, c.first, 1e-12);
  }
  // C² across the wrap-around (just before 2π+x0 and just after x0).
  const auto before = s.Evaluate(2.0 * kPi - 1e-9);
  const auto after = s.Evaluate(1e-9);
  EXPECT_NEAR(before.value, after.value, 1e-8);
  EXPECT_NEAR(before.first, after.first, 1e-7);
  EXPECT_NEAR(before.second, after.second, 1e-6);
}

TEST(PeriodicSplineTest, DerivativesMatchFiniteDifferences) {
  std::vector<double> x, y;
  for (int i = 0; i < 9; ++i) {
    x.push_back(2.0 * kPi * i / 9 + 0.1 * std::sin(i));
    y.push_back(1.0 + 0.3 * std::cos(2.0 * x.back()));
  }
  const PeriodicSpline s(x, y);
  const double h = 1e-6;
  for (double t = 0.05; t < 2.0 * kPi; t += 0.37) {
    EXPECT_NEAR(s.Evaluate(t).first, (s(t + h) - s(t - h)) / (2 * h), 1e-7);
    EXPECT_NEAR(s.Evaluate(t).second, (s.Evaluate(t + h).first - s.Evaluate(t - h).first) / (2 * h),
                1e-6);
  }
}

TEST(PeriodicSplineTest, RejectsBadKnots) {
  EXPECT_THROW(PeriodicSpline({0.0, 1.0}, {1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(PeriodicSpline({0.0, 1.0, 1.0}, {1.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(PeriodicSpline({0.0, 1.0, 7.0}, {1.0, 1.0, 1.0}), std::invalid_argument);
  EXPECT_THROW(PeriodicSpline({0.0, 1.0, 2.0}, {1.0, 1.0}), std::invalid_argument);
}

TEST(ObjectShapeTest, CircleIsExact) {
  const double r = 0.05;
  const ObjectShape shape = ObjectShape::FromConfig(Circle(r));
  for (double t = -3.0; t < 9.0; t += 0.0137) {
    EXPECT_NEAR(shape.Radius(t), r, 1e-9);
    EXPECT_NEAR((shape.Point(t) - r * Eigen::Vector2d(std::cos(t), std::sin(t))).norm(), 0.0, 1e-9);
    EXPECT_NEAR((shape.Normal(t) - Eigen::Vector2d(std::cos(t), std::sin(t))).norm(), 0.0, 1e-9);
    EXPECT_NEAR(shape.Curvature(t), 1.0 / r, 1e-6);
  }
  EXPECT_NEAR(shape.Area(), kPi * r * r, 1e-9);
}

TEST(ObjectShapeTest, CircleFromFewSamplePointsIsClose) {
  // A "learnt" circle from 16 boundary samples: spline error is O(h^4).
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kSamplePoints;
  for (int i = 0; i < 16; ++i) {
    const double t = 2.0 * kPi * i / 16;
    c.points.push_back(0.05 * Eigen::Vector2d(std::cos(t), std::sin(t)) + Eigen::Vector2d(1, 2));
  }
  c.centre_of_mass = Eigen::Vector2d(1, 2);
  const ObjectShape shape = ObjectShape::FromConfig(c);
  for (double t = 0; t < 2 * kPi; t += 0.01) EXPECT_NEAR(shape.Radius(t), 0.05, 1e-9);
}

TEST(ObjectShapeTest, EllipseMatchesAnalyticRadius) {
  const double a = 0.06, b = 0.04;
  const ObjectShape shape = ObjectShape::FromConfig(Ellipse(a, b));
  for (double t = 0.0; t < 2 * kPi; t += 0.05) {
    const double exact = a * b / std::hypot(b * std::cos(t), a * std::sin(t));
    EXPECT_NEAR(shape.Radius(t), exact, 1e-7);
  }
  EXPECT_NEAR(shape.Area(), kPi * a * b, 1e-7);
  // Curvature at the end of the major axis: a/b².
  EXPECT_NEAR(shape.Curvature(0.0), a / (b * b), 1e-2 * a / (b * b));
}

TEST(ObjectShapeTest, NormalAndTangentMatchFiniteDifferences) {
  for (const ShapeConfig& config : {Ellipse(0.06, 0.04), RoundedBox()}) {
    const ObjectShape shape = ObjectShape::FromConfig(config);
    const double h = 1e-6;
    for (double t = 0.01; t < 2 * kPi; t += 0.21) {
      const Eigen::Vector2d fd = (shape.Point(t + h) - shape.Point(t - h)) / (2 * h);
      EXPECT_NEAR((shape.PointDerivative(t) - fd).norm(), 0.0, 1e-8);
      EXPECT_NEAR((shape.Tangent(t) - fd.normalized()).norm(), 0.0, 1e-7);
      EXPECT_NEAR(shape.Normal(t).dot(fd), 0.0, 1e-8);
      // Outward: a step along the normal leaves the shape, a step against it stays inside.
      EXPECT_FALSE(shape.Contains(shape.Point(t) + 1e-4 * shape.Normal(t)));
      EXPECT_TRUE(shape.Contains(shape.Point(t) - 1e-4 * shape.Normal(t)));
      // Curvature = dφ/ds with φ the tangent angle.
      const auto angle = [&](double s) {
        const Eigen::Vector2d tt = shape.Tangent(s);
        return std::atan2(tt.y(), tt.x());
      };
      double dphi = angle(t + h) - angle(t - h);
      dphi = std::remainder(dphi, 2 * kPi);
      EXPECT_NEAR(shape.Curvature(t), dphi / (2 * h * fd.norm()),
                  1e-4 * std::max(1.0, std::abs(shape.Curvature(t))));
    }
  }
}

TEST(ObjectShapeTest, RoundedRectangleExtents) {
  const ShapeConfig c = RoundedBox();
  const ObjectShape shape = ObjectShape::FromConfig(c);
  EXPECT_NEAR(shape.Radius(0.0), c.half_width, 1e-9);
  EXPECT_NEAR(shape.Radius(kPi / 2), c.half_height, 1e-9);
  EXPECT_TRUE(shape.Contains({0.049, 0.0}));
  EXPECT_FALSE(shape.Contains({0.051, 0.0}));
  EXPECT_FALSE(shape.Contains({0.0499, 0.0349}));  // cut off by the rounded corner
}

TEST(ObjectShapeTest, ClosestPointOnCircleAndEllipse) {
  const ObjectShape circle = ObjectShape::FromConfig(Circle(0.05));
  const auto r = circle.ClosestPoint({0.1, 0.1});
  EXPECT_NEAR(r.theta, kPi / 4, 1e-9);
  EXPECT_NEAR(r.signed_distance, std::sqrt(0.02) - 0.05, 1e-9);
  EXPECT_NEAR(circle.ClosestPoint({0.01, 0.0}).signed_distance, -0.04, 1e-9);

  const ObjectShape ellipse = ObjectShape::FromConfig(Ellipse(0.06, 0.04));
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(0.08, 0.03), Eigen::Vector2d(-0.02, -0.07), Eigen::Vector2d(0.01, 0.01)}) {
    const auto c = ellipse.ClosestPoint(p);
    // Optimality: the offset is along the normal, and no dense sample is closer.
    EXPECT_NEAR(std::abs((p - c.point).normalized().dot(c.normal)), 1.0, 1e-8);
    double best = 1e9;
    for (double t = 0; t < 2 * kPi; t += 1e-4) best = std::min(best, (ellipse.Point(t) - p).norm());
    EXPECT_NEAR(std::abs(c.signed_distance), best, 1e-8);
    EXPECT_EQ(c.signed_distance < 0, ellipse.Contains(p));
  }
}

TEST(ObjectShapeTest, StarShapedPolygonAcceptedInEitherOrientation) {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kPolygon;
  c.points = {{0.04, -0.03}, {0.04, 0.03}, {-0.04, 0.03}, {-0.04, -0.03}};
  const ObjectShape ccw = ObjectShape::FromConfig(c);
  std::reverse(c.points.begin(), c.points.end());
  const ObjectShape cw = ObjectShape::FromConfig(c);
  EXPECT_NEAR(ccw.Radius(0.0), 0.04, 1e-9);
  EXPECT_NEAR(cw.Radius(kPi / 2), 0.03, 1e-9);
}

TEST(ObjectShapeTest, RefusesNonStarShapedAndBadConfigs) {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kPolygon;
  // A "C" shape: the CoM (origin) sees some edges from behind.
  c.points = {{0.05, 0.05},  {-0.05, 0.05},  {-0.05, -0.05}, {0.05, -0.05},
              {0.05, -0.03}, {-0.03, -0.03}, {-0.03, 0.03},  {0.05, 0.03}};
  EXPECT_NE(ErrorOf([&] { ObjectShape::FromConfig(c); }).find("not star-shaped"),
            std::string::npos);
  // Star-shaped polygon, but about a point other than the given centre of mass.
  c.points = {{0.01, 0.0}, {0.02, 0.0}, {0.02, 0.01}};
  EXPECT_NE(ErrorOf([&] { ObjectShape::FromConfig(c); }).find("not star-shaped"),
            std::string::npos);
  c.points.clear();
  EXPECT_NE(ErrorOf([&] { ObjectShape::FromConfig(c); }).find("ShapeConfig.points"),
            std::string::npos);
  EXPECT_NE(ErrorOf([] { ObjectShape::FromConfig(Circle(-0.01)); }).find("ShapeConfig.radius"),
            std::string::npos);
  ShapeConfig box = RoundedBox();
  box.corner_radius = 0.04;
  EXPECT_NE(ErrorOf([&] { box.Validate(); }).find("corner_radius"), std::string::npos);
}

}  // namespace
}  // namespace palm::sim
