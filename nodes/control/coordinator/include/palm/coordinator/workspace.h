#pragma once

// A finger's usable workspace as a region of the plane (world frame, metres): a centre x_w and a
// signed distance (negative inside). The sim's linkage workspace can be adapted by sampling its
// boundary into a PolygonWorkspace, or by implementing this interface.

#include <Eigen/Core>
#include <vector>

namespace palm::coordinator {

/// Abstract workspace region.
class Workspace {
 public:
  virtual ~Workspace() = default;
  /// The workspace centre x_w [m] (the spring-back target of eq. 17).
  virtual Eigen::Vector2d centre() const = 0;
  /// Signed distance [m] from p to the workspace boundary: < 0 inside, > 0 outside.
  /// Must not allocate or throw.
  virtual double SignedDistance(const Eigen::Vector2d& p) const = 0;
  /// The point of the workspace nearest p [m]: p itself when inside or on the boundary, else the
  /// nearest boundary point (the farthest a finger heading for p can reach). Must not allocate or
  /// throw; p must be finite.
  virtual Eigen::Vector2d Nearest(const Eigen::Vector2d& p) const = 0;
  /// True when p is inside or on the boundary.
  bool Contains(const Eigen::Vector2d& p) const { return SignedDistance(p) <= 0.0; }
};

/// Disc workspace.
class CircleWorkspace final : public Workspace {
 public:
  /// Throws std::invalid_argument if radius <= 0 or any value is not finite.
  CircleWorkspace(const Eigen::Vector2d& centre, double radius);
  Eigen::Vector2d centre() const override { return centre_; }
  double SignedDistance(const Eigen::Vector2d& p) const override;
  Eigen::Vector2d Nearest(const Eigen::Vector2d& p) const override;
  double radius() const { return radius_; }

 private:
  Eigen::Vector2d centre_;
  double radius_;
};

/// Simple (non-self-intersecting) polygon workspace, vertices in either orientation.
class PolygonWorkspace final : public Workspace {
 public:
  /// @param vertices >= 3 finite vertices [m]. @param centre x_w [m], inside the polygon.
  /// Throws std::invalid_argument on fewer than 3 vertices, non-finite values, zero area, or a
  /// centre outside the polygon.
  PolygonWorkspace(std::vector<Eigen::Vector2d> vertices, const Eigen::Vector2d& centre);
  /// As above with the centre at the polygon's area centroid.
  explicit PolygonWorkspace(std::vector<Eigen::Vector2d> vertices);
  Eigen::Vector2d centre() const override { return centre_; }
  double SignedDistance(const Eigen::Vector2d& p) const override;
  Eigen::Vector2d Nearest(const Eigen::Vector2d& p) const override;
  const std::vector<Eigen::Vector2d>& vertices() const { return vertices_; }

 private:
  std::vector<Eigen::Vector2d> vertices_;
  Eigen::Vector2d centre_;
};

}  // namespace palm::coordinator
