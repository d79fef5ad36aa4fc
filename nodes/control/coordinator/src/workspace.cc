#include "palm/coordinator/workspace.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace palm::coordinator {
namespace {

double SignedArea(const std::vector<Eigen::Vector2d>& v) {
  double a = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Eigen::Vector2d& p = v[i];
    const Eigen::Vector2d& q = v[(i + 1) % v.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

Eigen::Vector2d Centroid(const std::vector<Eigen::Vector2d>& v) {
  if (v.size() < 3) throw std::invalid_argument("PolygonWorkspace: needs at least 3 vertices");
  const double area = SignedArea(v);
  if (!(std::abs(area) > 0.0)) throw std::invalid_argument("PolygonWorkspace: zero area");
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < v.size(); ++i) {
    const Eigen::Vector2d& p = v[i];
    const Eigen::Vector2d& q = v[(i + 1) % v.size()];
    c += (p + q) * (p.x() * q.y() - q.x() * p.y());
  }
  return c / (6.0 * area);
}

}  // namespace

CircleWorkspace::CircleWorkspace(const Eigen::Vector2d& centre, double radius)
    : centre_(centre), radius_(radius) {
  if (!centre.allFinite()) throw std::invalid_argument("CircleWorkspace: centre must be finite");
  if (!(radius > 0.0 && std::isfinite(radius))) {
    throw std::invalid_argument("CircleWorkspace: radius must be finite and > 0");
  }
}

double CircleWorkspace::SignedDistance(const Eigen::Vector2d& p) const {
  return (p - centre_).norm() - radius_;
}

Eigen::Vector2d CircleWorkspace::Nearest(const Eigen::Vector2d& p) const {
  const Eigen::Vector2d d = p - centre_;
  const double r = d.norm();
  return r <= radius_ ? p : Eigen::Vector2d(centre_ + (radius_ / r) * d);
}

PolygonWorkspace::PolygonWorkspace(std::vector<Eigen::Vector2d> vertices)
    : PolygonWorkspace(vertices, Centroid(vertices)) {}

PolygonWorkspace::PolygonWorkspace(std::vector<Eigen::Vector2d> vertices,
                                   const Eigen::Vector2d& centre)
    : vertices_(std::move(vertices)), centre_(centre) {
  if (vertices_.size() < 3)
    throw std::invalid_argument("PolygonWorkspace: needs at least 3 vertices");
  for (const auto& v : vertices_) {
    if (!v.allFinite()) throw std::invalid_argument("PolygonWorkspace: vertices must be finite");
  }
  if (!(std::abs(SignedArea(vertices_)) > 0.0)) {
    throw std::invalid_argument("PolygonWorkspace: zero area");
  }
  if (!centre_.allFinite() || SignedDistance(centre_) > 0.0) {
    throw std::invalid_argument("PolygonWorkspace: centre must be finite and inside the polygon");
  }
}

double PolygonWorkspace::SignedDistance(const Eigen::Vector2d& p) const {
  double best = std::numeric_limits<double>::infinity();
  bool inside = false;
  const std::size_t n = vertices_.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = vertices_[j];
    const Eigen::Vector2d& b = vertices_[i];
    const Eigen::Vector2d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).norm());
    if ((b.y() > p.y()) != (a.y() > p.y()) &&
        p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x()) {
      inside = !inside;
    }
  }
  return inside ? -best : best;
}

Eigen::Vector2d PolygonWorkspace::Nearest(const Eigen::Vector2d& p) const {
  if (SignedDistance(p) <= 0.0) return p;
  Eigen::Vector2d nearest = vertices_.front();
  double best = std::numeric_limits<double>::infinity();
  const std::size_t n = vertices_.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = vertices_[j];
    const Eigen::Vector2d ab = vertices_[i] - a;
    const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
    const Eigen::Vector2d q = a + t * ab;
    if (const double d = (q - p).squaredNorm(); d < best) {
      best = d;
      nearest = q;
    }
  }
  return nearest;
}

}  // namespace palm::coordinator
