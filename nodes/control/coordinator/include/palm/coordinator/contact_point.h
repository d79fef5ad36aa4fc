#pragma once

// Contact-point choice (paper Fig. 5): the boundary point that keeps a finger nearest its
// workspace centre, optionally skewed by the object's predicted motion.

#include <Eigen/Core>

#include "palm/sim/object_shape.h"

namespace palm::coordinator {

/// Settings of the contact-point choice.
struct ContactPointSettings {
  double lookahead_time = 0.0;  // [s] predict the object pose this far ahead (0: current pose)
  double blend = 1.0;           // approach attractor = x_o + blend (target - x_o), in [0, 1]

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// A chosen contact target.
struct ContactTarget {
  double theta = 0.0;                                 // body-frame boundary angle [rad]
  Eigen::Vector2d point = Eigen::Vector2d::Zero();    // world position now [m]
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();  // world outward normal now
};

/// Picks theta minimising the distance from the (predicted) boundary point to x_w: the closest
/// boundary point to x_w in the predicted body frame. Returns the material point theta at the
/// object's current pose. `pose` = (x, y, theta) [m, m, rad], `velocity` its rate. No allocation.
ContactTarget ChooseContactPoint(const sim::ObjectShape& shape, const Eigen::Vector3d& pose,
                                 const Eigen::Vector3d& velocity,
                                 const Eigen::Vector2d& workspace_centre,
                                 const ContactPointSettings& settings);

}  // namespace palm::coordinator
