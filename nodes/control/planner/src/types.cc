#include "palm/planner/types.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace palm::planner {

void ObjectParams::Validate() const {
  if (!(mass > 0.0 && std::isfinite(mass))) {
    throw std::invalid_argument("ObjectParams: mass must be finite and > 0");
  }
  if (!(inertia > 0.0 && std::isfinite(inertia))) {
    throw std::invalid_argument("ObjectParams: inertia must be finite and > 0");
  }
  if (!(gravity >= 0.0 && std::isfinite(gravity))) {
    throw std::invalid_argument("ObjectParams: gravity must be finite and >= 0");
  }
  if (!(dt > 0.0 && std::isfinite(dt))) {
    throw std::invalid_argument("ObjectParams: dt must be finite and > 0");
  }
}

double WrapAngle(double angle) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double a = std::remainder(angle, kTwoPi);  // [-pi, pi]
  if (a <= -std::numbers::pi) a += kTwoPi;
  return a;
}

Wrench FeedforwardWrench(const ObjectParams& params, const Eigen::Vector3d& acceleration) {
  return {params.mass * acceleration.x(), params.mass * (acceleration.y() + params.gravity),
          params.inertia * acceleration.z()};
}

}  // namespace palm::planner
