#pragma once

#include <Eigen/Core>
#include <vector>

#include "palm/sim/periodic_spline.h"

namespace palm::sim {

/// How an object boundary is described in configuration. All lengths in metres, all points in the
/// object's body frame (origin at `centre_of_mass`, which the shape is re-expressed about).
struct ShapeConfig {
  enum class Kind {
    kCircle,            ///< `radius`.
    kEllipse,           ///< `semi_axis_x`, `semi_axis_y`.
    kRoundedRectangle,  ///< `half_width`, `half_height`, `corner_radius`.
    kPolygon,           ///< Straight-edged polygon with vertices `points` (either orientation).
    kSamplePoints,      ///< Boundary samples `points` interpolated directly by the spline
                        ///< (a "learnt" shape); ordered by angle about the centre of mass.
  };
  Kind kind = Kind::kCircle;    ///< Which description is used.
  double radius = 0.05;         ///< [m] circle radius.
  double semi_axis_x = 0.06;    ///< [m] ellipse semi-axis along body x.
  double semi_axis_y = 0.04;    ///< [m] ellipse semi-axis along body y.
  double half_width = 0.05;     ///< [m] rounded rectangle half extent along body x.
  double half_height = 0.035;   ///< [m] rounded rectangle half extent along body y.
  double corner_radius = 0.01;  ///< [m] rounded rectangle corner radius, <= both half extents.
  std::vector<Eigen::Vector2d> points;       ///< [m] polygon vertices / boundary samples.
  Eigen::Vector2d centre_of_mass{0.0, 0.0};  ///< [m] for kPolygon/kSamplePoints: CoM in the
                                             ///< frame of `points`.
  int num_samples = 128;  ///< Spline knots for kCircle/kEllipse/kRoundedRectangle/kPolygon (>= 8).

  /// @throws std::invalid_argument naming the offending field (non-positive or non-finite
  ///         dimension, corner radius too large, fewer than 3 points, num_samples < 8).
  ///         Star-shapedness is checked when the shape is built (ObjectShape::FromConfig).
  void Validate() const;
};

/// A closed planar boundary that is star-shaped about the object's centre of mass, stored as a
/// periodic cubic spline of radius over angle: d(θ) = r(θ) [cos θ, sin θ]ᵀ in the body frame.
///
/// θ is the paper's contact-location angle (body frame, from body +x, counter-clockwise). All
/// queries take and return body-frame quantities in metres; none allocates.
class ObjectShape {
 public:
  /// Result of a closest-point query.
  struct ClosestPointResult {
    double theta{};            ///< [rad] angle of the closest boundary point, in [0, 2π).
    Eigen::Vector2d point;     ///< [m] closest boundary point d(θ).
    Eigen::Vector2d normal;    ///< Unit outward normal at that point.
    double signed_distance{};  ///< [m] distance to the boundary, negative inside.
  };

  /// Boundary from radii r_k [m] > 0 at angles θ_k [rad] (strictly increasing, span < 2π).
  /// @throws std::invalid_argument on sizes, fewer than 3 samples, non-positive radii.
  static ObjectShape FromRadii(std::vector<double> angles, std::vector<double> radii);

  /// Boundary through sample points [m] given about the centre of mass, which must be ordered
  /// counter-clockwise or clockwise by angle about the origin, winding exactly once.
  /// @throws std::invalid_argument if fewer than 3 points, a point is at the origin, or the points
  ///         do not wind once monotonically about the origin (not star-shaped about the CoM).
  static ObjectShape FromPoints(const std::vector<Eigen::Vector2d>& points);

  /// Builds a shape from configuration (validates it first).
  /// @throws std::invalid_argument from Validate(), or "not star-shaped about its centre of mass"
  ///         for a polygon/sample set some ray from the CoM leaves more than once.
  static ObjectShape FromConfig(const ShapeConfig& config);

  /// r(θ) [m].
  double Radius(double theta) const { return spline_(theta); }
  /// d(θ) [m], boundary point in the body frame.
  Eigen::Vector2d Point(double theta) const;
  /// dd/dθ [m/rad].
  Eigen::Vector2d PointDerivative(double theta) const;
  /// Unit tangent at d(θ), pointing towards increasing θ (counter-clockwise).
  Eigen::Vector2d Tangent(double theta) const;
  /// Unit outward normal at d(θ) (the tangent turned clockwise by 90°).
  Eigen::Vector2d Normal(double theta) const;
  /// Signed curvature [1/m] at d(θ); positive where the boundary is convex (1/R for a circle).
  double Curvature(double theta) const;

  /// True if p [m] (body frame) is inside or on the boundary.
  bool Contains(const Eigen::Vector2d& p) const;
  /// Closest boundary point to p [m] (body frame): coarse search over boundary points made with
  /// the shape (at least 72, twice the knots), then Newton.
  ClosestPointResult ClosestPoint(const Eigen::Vector2d& p) const;
  /// As ClosestPoint(), but only a local Newton search from `theta_guess` [rad] (cheaper; exact
  /// when the guess is in the basin of the closest point, e.g. a previous answer).
  ClosestPointResult ClosestPointNear(const Eigen::Vector2d& p, double theta_guess) const;

  /// Largest radius [m] over all θ (bounding circle about the CoM, sampled densely).
  double MaxRadius() const { return max_radius_; }
  /// Smallest radius [m] over all θ (sampled densely).
  double MinRadius() const { return min_radius_; }
  /// Enclosed area [m²] (numerical quadrature of ½∫r²dθ).
  double Area() const { return area_; }
  /// The underlying spline r(θ).
  const PeriodicSpline& spline() const { return spline_; }

 private:
  explicit ObjectShape(PeriodicSpline spline);
  ClosestPointResult Refine(const Eigen::Vector2d& p, double theta) const;

  PeriodicSpline spline_;
  std::vector<Eigen::Vector2d> scan_;  // [m] d(2πi/n), the coarse search's points
  double max_radius_{};
  double min_radius_{};
  double area_{};
};

}  // namespace palm::sim
