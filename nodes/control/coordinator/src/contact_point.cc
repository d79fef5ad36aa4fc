#include "palm/coordinator/contact_point.h"

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>

namespace palm::coordinator {

void ContactPointSettings::Validate() const {
  if (!(lookahead_time >= 0.0 && std::isfinite(lookahead_time))) {
    throw std::invalid_argument("ContactPointSettings: lookahead_time must be finite and >= 0");
  }
  if (!(blend >= 0.0 && blend <= 1.0)) {
    throw std::invalid_argument("ContactPointSettings: blend must be in [0, 1]");
  }
}

ContactTarget ChooseContactPoint(const sim::ObjectShape& shape, const Eigen::Vector3d& pose,
                                 const Eigen::Vector3d& velocity,
                                 const Eigen::Vector2d& workspace_centre,
                                 const ContactPointSettings& settings) {
  const Eigen::Vector3d predicted = pose + settings.lookahead_time * velocity;
  const Eigen::Rotation2Dd r_pred(predicted.z());
  const Eigen::Vector2d local = r_pred.inverse() * (workspace_centre - predicted.head<2>());
  const auto closest = shape.ClosestPoint(local);
  const Eigen::Rotation2Dd r_now(pose.z());
  ContactTarget t;
  t.theta = closest.theta;
  t.point = pose.head<2>() + r_now * shape.Point(closest.theta);
  t.normal = r_now * shape.Normal(closest.theta);
  return t;
}

}  // namespace palm::coordinator
