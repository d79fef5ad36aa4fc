#include "palm/hand/contact_estimator.h"

#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace palm::hand {

void ContactEstimatorSettings::Validate() const {
  auto bad = [](const char* field, const char* why) {
    throw std::invalid_argument(std::string("contact estimate: ") + field + ": " + why);
  };
  if (!std::isfinite(enter_gap) || enter_gap < 0.0) bad("enter_gap", "must be finite and >= 0");
  if (!std::isfinite(leave_gap) || leave_gap < enter_gap) bad("leave_gap", "must be >= enter_gap");
  if (!std::isfinite(max_age_s) || max_age_s <= 0.0) bad("max_age_s", "must be finite and > 0");
  if (!std::isfinite(max_normal_speed) || max_normal_speed <= 0.0) {
    bad("max_normal_speed", "must be finite and > 0");
  }
}

ContactEstimator::ContactEstimator(sim::ObjectShape shape, double finger_radius,
                                   ContactEstimatorSettings settings)
    : shape_(std::move(shape)), radius_(finger_radius), s_(settings) {
  s_.Validate();
  if (!std::isfinite(radius_) || radius_ <= 0.0) {
    throw std::invalid_argument("contact estimate: finger radius must be finite and > 0");
  }
}

bool ContactEstimator::OnObject(const msg::ObjectState& o, std::int64_t now_ns) {
  if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.theta)) {
    ++refused_;
    return false;
  }
  object_ = o;
  object_at_ns_ = now_ns;
  return true;
}

void ContactEstimator::Estimate(msg::JointState* js, std::int64_t now_ns) {
  js->contact_force = {0.0, 0.0};
  const bool fresh = object_.has_value() && now_ns - object_at_ns_ <= s_.max_age_s * 1e9;
  const Eigen::Vector2d p(js->endpoint[0], js->endpoint[1]);
  if (!fresh || !p.allFinite()) {
    touching_ = false;
    last_gap_.reset();
    js->in_contact = false;
    return;
  }
  const double c = std::cos(object_->theta), s = std::sin(object_->theta);
  const Eigen::Vector2d d = p - Eigen::Vector2d(object_->x, object_->y);
  const Eigen::Vector2d body(c * d.x() + s * d.y(), -s * d.x() + c * d.y());  // Rᵀ d
  double gap;
  double theta = theta_;
  double normal_speed =
      0.0;  // [m/s] the sphere's, along the outward normal, relative to the surface
  if (body.norm() > shape_.MaxRadius() + radius_ + s_.leave_gap) {
    gap = body.norm() - shape_.MaxRadius() - radius_;  // a lower bound: far enough
  } else {
    const sim::ObjectShape::ClosestPointResult cp =
        touching_ ? shape_.ClosestPointNear(body, theta_) : shape_.ClosestPoint(body);
    gap = cp.signed_distance - radius_;
    theta = cp.theta;
    const Eigen::Vector2d n(c * cp.normal.x() - s * cp.normal.y(),
                            s * cp.normal.x() + c * cp.normal.y());
    const Eigen::Vector2d r(c * cp.point.x() - s * cp.point.y(),
                            s * cp.point.x() + c * cp.point.y());
    const Eigen::Vector2d surface(object_->vx - object_->omega * r.y(),
                                  object_->vy + object_->omega * r.x());
    const Eigen::Vector2d v(js->endpoint_velocity[0], js->endpoint_velocity[1]);
    if (v.allFinite() && surface.allFinite()) normal_speed = (v - surface).dot(n);
  }
  const bool was = touching_;
  if (touching_) {
    touching_ = gap <= s_.leave_gap;
  } else if (gap <= s_.enter_gap) {
    touching_ = std::abs(normal_speed) <= s_.max_normal_speed;
    if (!touching_) ++too_fast_;
  }
  if (touching_ && !was) ++onsets_;
  if (touching_) theta_ = theta;
  last_gap_ = gap;
  js->in_contact = touching_;
  js->contact_angle = touching_ ? theta_ : 0.0;
}

}  // namespace palm::hand
