#include "palm/sim/object_shape.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

namespace palm::sim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * kPi;
constexpr int kDenseSamples = 720;

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

void RequirePositive(double value, const char* field) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("ShapeConfig.") + field +
                                " must be positive and finite, got " + std::to_string(value));
  }
}

std::vector<double> UniformAngles(int n) {
  std::vector<double> angles(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) angles[static_cast<std::size_t>(i)] = kTwoPi * i / n;
  return angles;
}

// Orients `points` counter-clockwise about the origin and checks that they wind once, strictly
// monotonically, about it (which is exactly star-shapedness about the origin for a polygon).
std::vector<Eigen::Vector2d> RequireStarShaped(std::vector<Eigen::Vector2d> points,
                                               const char* what) {
  if (points.size() < 3) {
    throw std::invalid_argument(std::string(what) + ": at least 3 points are needed, got " +
                                std::to_string(points.size()));
  }
  double twice_area = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw std::invalid_argument(std::string(what) + ": point " + std::to_string(i) +
                                  " is not finite");
    }
    twice_area += Cross(points[i], points[(i + 1) % points.size()]);
  }
  if (twice_area < 0.0) std::reverse(points.begin(), points.end());
  double sweep = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector2d& a = points[i];
    const Eigen::Vector2d& b = points[(i + 1) % points.size()];
    const double cross = Cross(a, b);
    if (a.norm() < 1e-12 || !(cross > 1e-12 * a.norm() * b.norm())) {
      throw std::invalid_argument(
          std::string(what) +
          ": shape is not star-shaped about its centre of mass (edge from point " +
          std::to_string(i) + " does not turn strictly counter-clockwise about the CoM)");
    }
    sweep += std::atan2(cross, a.dot(b));
  }
  if (std::abs(sweep - kTwoPi) > 1e-6) {
    throw std::invalid_argument(std::string(what) +
                                ": shape is not star-shaped about its centre of mass (boundary "
                                "winds " +
                                std::to_string(sweep / kTwoPi) + " times about the CoM)");
  }
  return points;
}

// Distance along the unit ray u from the origin to a star-shaped polygon boundary.
double RayPolygon(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& u) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d e = poly[(i + 1) % poly.size()] - a;
    const double denom = Cross(u, e);
    if (std::abs(denom) < 1e-15) continue;
    const double t = Cross(a, e) / denom;
    const double s = Cross(a, u) / denom;
    if (t > 0.0 && s >= -1e-12 && s <= 1.0 + 1e-12) best = std::min(best, t);
  }
  return best;
}

double RoundedRectangleSdf(const ShapeConfig& c, const Eigen::Vector2d& p) {
  const Eigen::Vector2d q(std::abs(p.x()) - (c.half_width - c.corner_radius),
                          std::abs(p.y()) - (c.half_height - c.corner_radius));
  const Eigen::Vector2d qp = q.cwiseMax(0.0);
  return qp.norm() + std::min(std::max(q.x(), q.y()), 0.0) - c.corner_radius;
}

}  // namespace

void ShapeConfig::Validate() const {
  if (num_samples < 8) {
    throw std::invalid_argument("ShapeConfig.num_samples must be >= 8, got " +
                                std::to_string(num_samples));
  }
  switch (kind) {
    case Kind::kCircle:
      RequirePositive(radius, "radius");
      break;
    case Kind::kEllipse:
      RequirePositive(semi_axis_x, "semi_axis_x");
      RequirePositive(semi_axis_y, "semi_axis_y");
      break;
    case Kind::kRoundedRectangle:
      RequirePositive(half_width, "half_width");
      RequirePositive(half_height, "half_height");
      if (!(std::isfinite(corner_radius) && corner_radius >= 0.0 &&
            corner_radius <= std::min(half_width, half_height))) {
        throw std::invalid_argument(
            "ShapeConfig.corner_radius must be in [0, min(half_width, half_height)], got " +
            std::to_string(corner_radius));
      }
      break;
    case Kind::kPolygon:
    case Kind::kSamplePoints:
      if (points.size() < 3) {
        throw std::invalid_argument("ShapeConfig.points must hold at least 3 points, got " +
                                    std::to_string(points.size()) +
                                    (points.empty() ? " (empty shape)" : ""));
      }
      if (!centre_of_mass.allFinite()) {
        throw std::invalid_argument("ShapeConfig.centre_of_mass must be finite");
      }
      break;
  }
}

ObjectShape::ObjectShape(PeriodicSpline spline) : spline_(std::move(spline)) {
  max_radius_ = 0.0;
  min_radius_ = std::numeric_limits<double>::infinity();
  area_ = 0.0;
  for (int i = 0; i < kDenseSamples; ++i) {
    const double r = spline_(kTwoPi * i / kDenseSamples);
    max_radius_ = std::max(max_radius_, r);
    min_radius_ = std::min(min_radius_, r);
    area_ += 0.5 * r * r * kTwoPi / kDenseSamples;
  }
  if (!(min_radius_ > 0.0)) {
    throw std::invalid_argument(
        "ObjectShape: the spline through the samples reaches a non-positive radius (" +
        std::to_string(min_radius_) + " m); give more or smoother samples");
  }
  // The coarse search's boundary points, made once: a closest-point query (every finger, every
  // cycle, in the coordinator and the world) then evaluates the spline only in its Newton steps.
  const int n = std::max<int>(72, static_cast<int>(2 * spline_.values().size()));
  scan_.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) scan_.push_back(Point(kTwoPi * i / n));
}

ObjectShape ObjectShape::FromRadii(std::vector<double> angles, std::vector<double> radii) {
  for (std::size_t i = 0; i < radii.size(); ++i) {
    if (!(std::isfinite(radii[i]) && radii[i] > 0.0)) {
      throw std::invalid_argument("ObjectShape::FromRadii: radius " + std::to_string(i) +
                                  " must be positive and finite, got " + std::to_string(radii[i]));
    }
  }
  return ObjectShape(PeriodicSpline(std::move(angles), std::move(radii)));
}

ObjectShape ObjectShape::FromPoints(const std::vector<Eigen::Vector2d>& points) {
  const std::vector<Eigen::Vector2d> ccw = RequireStarShaped(points, "ObjectShape::FromPoints");
  std::vector<double> angles, radii;
  angles.reserve(ccw.size());
  radii.reserve(ccw.size());
  double angle = std::atan2(ccw[0].y(), ccw[0].x());
  for (std::size_t i = 0; i < ccw.size(); ++i) {
    if (i > 0) angle += std::atan2(Cross(ccw[i - 1], ccw[i]), ccw[i - 1].dot(ccw[i]));
    angles.push_back(angle);
    radii.push_back(ccw[i].norm());
  }
  return FromRadii(std::move(angles), std::move(radii));
}

ObjectShape ObjectShape::FromConfig(const ShapeConfig& config) {
  config.Validate();
  const int n = config.num_samples;
  std::vector<double> angles = UniformAngles(n);
  std::vector<double> radii(angles.size());
  switch (config.kind) {
    case ShapeConfig::Kind::kCircle:
      std::fill(radii.begin(), radii.end(), config.radius);
      break;
    case ShapeConfig::Kind::kEllipse: {
      const double a = config.semi_axis_x;
      const double b = config.semi_axis_y;
      for (std::size_t i = 0; i < angles.size(); ++i) {
        radii[i] = a * b / std::hypot(b * std::cos(angles[i]), a * std::sin(angles[i]));
      }
      break;
    }
    case ShapeConfig::Kind::kRoundedRectangle:
      for (std::size_t i = 0; i < angles.size(); ++i) {
        const Eigen::Vector2d u(std::cos(angles[i]), std::sin(angles[i]));
        double lo = 0.0;
        double hi = config.half_width + config.half_height;
        for (int it = 0; it < 80; ++it) {
          const double mid = 0.5 * (lo + hi);
          (RoundedRectangleSdf(config, mid * u) < 0.0 ? lo : hi) = mid;
        }
        radii[i] = 0.5 * (lo + hi);
      }
      break;
    case ShapeConfig::Kind::kPolygon: {
      std::vector<Eigen::Vector2d> poly;
      poly.reserve(config.points.size());
      for (const auto& p : config.points) poly.push_back(p - config.centre_of_mass);
      poly = RequireStarShaped(std::move(poly), "ShapeConfig.points (polygon)");
      for (std::size_t i = 0; i < angles.size(); ++i) {
        radii[i] = RayPolygon(poly, Eigen::Vector2d(std::cos(angles[i]), std::sin(angles[i])));
      }
      break;
    }
    case ShapeConfig::Kind::kSamplePoints: {
      std::vector<Eigen::Vector2d> pts;
      pts.reserve(config.points.size());
      for (const auto& p : config.points) pts.push_back(p - config.centre_of_mass);
      RequireStarShaped(pts, "ShapeConfig.points (samples)");
      return FromPoints(pts);
    }
  }
  return FromRadii(std::move(angles), std::move(radii));
}

Eigen::Vector2d ObjectShape::Point(double theta) const {
  return spline_(theta) * Eigen::Vector2d(std::cos(theta), std::sin(theta));
}

Eigen::Vector2d ObjectShape::PointDerivative(double theta) const {
  const PeriodicSpline::Sample s = spline_.Evaluate(theta);
  const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
  const Eigen::Vector2d up(-u.y(), u.x());
  return s.first * u + s.value * up;
}

Eigen::Vector2d ObjectShape::Tangent(double theta) const {
  return PointDerivative(theta).normalized();
}

Eigen::Vector2d ObjectShape::Normal(double theta) const {
  const Eigen::Vector2d t = Tangent(theta);
  return Eigen::Vector2d(t.y(), -t.x());
}

double ObjectShape::Curvature(double theta) const {
  const PeriodicSpline::Sample s = spline_.Evaluate(theta);
  const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
  const Eigen::Vector2d up(-u.y(), u.x());
  const Eigen::Vector2d d1 = s.first * u + s.value * up;
  const Eigen::Vector2d d2 = (s.second - s.value) * u + 2.0 * s.first * up;
  const double speed = d1.norm();
  return Cross(d1, d2) / (speed * speed * speed);
}

bool ObjectShape::Contains(const Eigen::Vector2d& p) const {
  const double rho = p.norm();
  if (rho <= min_radius_) return true;
  if (rho > max_radius_) return false;
  return rho <= spline_(std::atan2(p.y(), p.x()));
}

ObjectShape::ClosestPointResult ObjectShape::Refine(const Eigen::Vector2d& p, double theta) const {
  for (int it = 0; it < 20; ++it) {
    const PeriodicSpline::Sample s = spline_.Evaluate(theta);
    const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
    const Eigen::Vector2d up(-u.y(), u.x());
    const Eigen::Vector2d d0 = s.value * u;
    const Eigen::Vector2d d1 = s.first * u + s.value * up;
    const Eigen::Vector2d d2 = (s.second - s.value) * u + 2.0 * s.first * up;
    const Eigen::Vector2d e = d0 - p;
    const double g = e.dot(d1);
    double h = d1.squaredNorm() + e.dot(d2);
    if (h <= 1e-3 * d1.squaredNorm()) h = d1.squaredNorm();  // Gauss-Newton fallback
    const double step = std::clamp(-g / h, -0.25, 0.25);
    theta += step;
    if (std::abs(step) < 1e-13) break;
  }
  theta -= kTwoPi * std::floor(theta / kTwoPi);
  ClosestPointResult r;
  r.theta = theta;
  r.point = Point(theta);
  r.normal = Normal(theta);
  const double dist = (p - r.point).norm();
  r.signed_distance = Contains(p) ? -dist : dist;
  return r;
}

ObjectShape::ClosestPointResult ObjectShape::ClosestPoint(const Eigen::Vector2d& p) const {
  const int n = static_cast<int>(scan_.size());
  int best_i = 0;
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i) {
    const double dist2 = (scan_[static_cast<std::size_t>(i)] - p).squaredNorm();
    if (dist2 < best) {
      best = dist2;
      best_i = i;
    }
  }
  return Refine(p, kTwoPi * best_i / n);
}

ObjectShape::ClosestPointResult ObjectShape::ClosestPointNear(const Eigen::Vector2d& p,
                                                              double theta_guess) const {
  return Refine(p, theta_guess);
}

}  // namespace palm::sim
