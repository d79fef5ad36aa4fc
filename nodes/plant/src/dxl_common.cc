#include "dxl_common.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <stdexcept>
#include <string>

#include "palm/sim/linkage_of_descriptor.h"

namespace palm::plant::detail {
namespace {

// The descriptor's linkage; a workspace setting it leaves at 0 keeps the linkage's default.
sim::LinkageParams LinkageOf(const msg::FingerDescriptor& d) {
  sim::LinkageParams p = sim::LinkageParamsOf(d);
  const sim::LinkageParams defaults;
  if (!(d.singularity_tolerance > 0)) p.singularity_tolerance = defaults.singularity_tolerance;
  if (d.workspace_grid == 0) p.workspace_grid = defaults.workspace_grid;
  if (d.workspace_rays == 0) p.workspace_rays = defaults.workspace_rays;
  return p;
}

}  // namespace

Health HealthOf(const bridge::dxl::FingerHealth& h) {
  if (h.ok) return {};
  if (h.why.rfind("serial link", 0) == 0) return {false, Status::kDisconnected, h.why};
  // A timeout only when every reason is a servo not answering; any other reason is a fault.
  bool all_silent = true;
  for (std::size_t pos = 0; pos <= h.why.size();) {
    const std::size_t end = std::min(h.why.find("; ", pos), h.why.size());
    if (h.why.substr(pos, end - pos).find("no answer") == std::string::npos) all_silent = false;
    pos = end + 2;
  }
  return {false, all_silent ? Status::kTimeout : Status::kFault, h.why};
}

FingerGeometry::FingerGeometry(const msg::FingerDescriptor& d)
    : base_(d.base_x, d.base_y), base_angle_(d.base_angle) {
  try {
    linkage_ = std::make_shared<const sim::Linkage>(LinkageOf(d));
  } catch (const std::invalid_argument&) {
    linkage_.reset();  // no geometry given: joint states only
  }
}

void FingerGeometry::Place(const std::array<double, 2>& q, const std::array<double, 2>& dq,
                           msg::JointState* js) const {
  if (!linkage_) return;
  const Eigen::Vector2d qv(q[0], q[1]), qd(dq[0], dq[1]);
  sim::LinkagePose pose;
  // The linkage's base frame, placed in the hand frame by the descriptor's base pose.
  const Eigen::Rotation2Dd rot(base_angle_);
  if (linkage_->ForwardKinematics(qv, &pose)) {
    const Eigen::Vector2d p = base_ + rot * pose.endpoint;
    js->endpoint = {p.x(), p.y()};
  }
  Eigen::Matrix2d jac;
  if (linkage_->Jacobian(qv, &jac)) {
    const Eigen::Vector2d v = rot * (jac * qd);
    js->endpoint_velocity = {v.x(), v.y()};
  }
}

}  // namespace palm::plant::detail
