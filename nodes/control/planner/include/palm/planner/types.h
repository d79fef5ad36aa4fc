#pragma once

// Object, reference and wrench types of the high level. All quantities are in the world frame
// (x right, y up; gravity along -y), SI units.

#include <Eigen/Core>
#include <vector>

namespace palm::planner {

/// Planar rigid-body state at the centre of mass.
struct ObjectState {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();      // x [m], y [m], theta [rad]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // vx [m/s], vy [m/s], omega [rad/s]
};

/// Wrench (Fx [N], Fy [N], Mz [N m]) applied at the centre of mass, world-aligned. This is the
/// total force the fingers must apply (gravity compensation included).
using Wrench = Eigen::Vector3d;

/// One sample of the desired object motion.
struct ReferencePoint {
  Eigen::Vector3d pose = Eigen::Vector3d::Zero();          // [m, m, rad]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      // [m/s, m/s, rad/s]
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  // [m/s^2, m/s^2, rad/s^2]
};

/// Desired motion over the next steps: points[j] is the reference at t_k + j * dt (j = 0 is the
/// current step). Must hold at least one point; when shorter than the planner's horizon + 1, the
/// last point is held. The caller owns the storage (planners only read it).
struct Reference {
  std::vector<ReferencePoint> points;
};

/// Physical parameters of the object model used by the planners.
struct ObjectParams {
  double mass = 1.0;      // m [kg], > 0
  double inertia = 0.01;  // J about z through the centre of mass [kg m^2], > 0
  double gravity = 9.81;  // g [m/s^2], acts along -y, >= 0
  double dt = 0.005;      // control/integration step [s], > 0

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Wraps an angle to (-pi, pi].
double WrapAngle(double angle);

/// The reference point used at step j (clamped to the last point). `ref.points` must be non-empty.
inline const ReferencePoint& ReferenceAt(const Reference& ref, int j) {
  const auto n = static_cast<int>(ref.points.size());
  return ref.points[static_cast<std::size_t>(j < n ? j : n - 1)];
}

/// Feed-forward wrench m * a_ref + (0, m g, 0) (with J * alpha_ref for the moment) that produces
/// the reference acceleration against gravity.
Wrench FeedforwardWrench(const ObjectParams& params, const Eigen::Vector3d& acceleration);

}  // namespace palm::planner
