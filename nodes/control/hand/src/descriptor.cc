#include "palm/hand/descriptor.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "palm/sim/linkage_of_descriptor.h"

namespace palm::hand {
namespace {

// The linkage's usable workspace placed by the base pose, at msg::kMaxWorkspacePoints points.
void SetWorkspace(const sim::Linkage& linkage, const Eigen::Vector2d& base, double base_angle,
                  msg::FingerDescriptor* d) {
  const Eigen::Rotation2Dd rot(base_angle);
  const Eigen::Vector2d centre = base + rot * linkage.WorkspaceCentre();
  d->workspace_centre = {centre.x(), centre.y()};
  const auto n = static_cast<int>(msg::kMaxWorkspacePoints);
  d->workspace_points = static_cast<std::uint16_t>(n);
  // The boundary is star-shaped about the centre; the base rotation keeps the orientation.
  const sim::ObjectShape& boundary = linkage.WorkspaceBoundary();
  for (int k = 0; k < n; ++k) {
    const double angle = 2.0 * std::numbers::pi * k / n;
    const Eigen::Vector2d q = base + rot * (linkage.WorkspaceCentre() + boundary.Point(angle));
    d->workspace_x[static_cast<std::size_t>(k)] = q.x();
    d->workspace_y[static_cast<std::size_t>(k)] = q.y();
  }
}

}  // namespace

msg::FingerDescriptor MakeDescriptor(const FingerSpec& f) {
  const sim::Linkage linkage(f.linkage);
  const sim::LinkageParams& p = f.linkage;
  msg::FingerDescriptor d;
  d.finger_id = f.id;
  d.kind = msg::FingerKind::kSimulated;
  d.host = "in-process";
  d.base_x = f.base_position.x();
  d.base_y = f.base_position.y();
  d.base_angle = f.base_angle;
  d.link_lengths = {p.l1, p.l2, p.l3, p.l4, p.ground_length};
  d.effector_offset = {p.extension, 0.0};
  d.joint_min = {p.q1_min, p.q4_min};
  d.joint_max = {p.q1_max, p.q4_max};
  d.torque_max = {p.tau1_max, p.tau4_max};
  d.endpoint_mass = f.mass;
  d.effector_radius = f.radius;
  d.max_force = f.max_force;
  d.assembly_branch = p.assembly_branch;
  d.friction = f.friction;
  d.singularity_tolerance = p.singularity_tolerance;
  d.workspace_grid = static_cast<std::uint16_t>(p.workspace_grid);
  d.workspace_rays = static_cast<std::uint16_t>(p.workspace_rays);
  d.initial_endpoint = {f.initial_position.x(), f.initial_position.y()};
  SetWorkspace(linkage, f.base_position, f.base_angle, &d);
  return d;
}

void FillWorkspace(msg::FingerDescriptor* d) {
  const sim::FingerConfig c = ToFingerConfig(*d);
  SetWorkspace(sim::Linkage(c.linkage), c.base_position, c.base_angle, d);
}

sim::FingerConfig ToFingerConfig(const msg::FingerDescriptor& d) {
  auto fail = [&](const std::string& field, const std::string& why) {
    throw std::invalid_argument("FingerDescriptor " + std::to_string(d.finger_id) + ": " + field +
                                " " + why);
  };
  auto finite = [](auto&&... v) { return (std::isfinite(v) && ...); };
  if (!finite(d.base_x, d.base_y, d.base_angle)) fail("base", "must be finite");
  if (d.effector_offset[1] != 0.0) fail("effector_offset[1]", "must be 0 for a simulated ModBot");
  if (d.assembly_branch != 1 && d.assembly_branch != -1) fail("assembly_branch", "must be +-1");
  if (!(d.max_force > 0.0)) fail("max_force", "must be > 0");
  sim::FingerConfig c;
  c.base_position = {d.base_x, d.base_y};
  c.base_angle = d.base_angle;
  c.linkage = sim::LinkageParamsOf(d);
  c.mass = d.endpoint_mass;
  c.radius = d.effector_radius;
  c.friction = d.friction;
  c.initial_position = {d.initial_endpoint[0], d.initial_endpoint[1]};
  c.Validate();
  return c;
}

void ValidateDescriptor(const msg::FingerDescriptor& d) {
  auto fail = [&](const std::string& field, const std::string& range) {
    throw std::invalid_argument("FingerDescriptor " + std::to_string(d.finger_id) + ": " + field +
                                " must be " + range);
  };
  // A hand fits in a few metres; the bounds leave an order of magnitude.
  constexpr double kMaxPosition = 10.0;  // [m]
  auto within = [](double v, double lo, double hi) {
    return std::isfinite(v) && v >= lo && v <= hi;
  };
  if (d.finger_id > kMaxFingerId) fail("finger_id", "in 0.." + std::to_string(kMaxFingerId));
  if (static_cast<std::uint32_t>(d.kind) >
      static_cast<std::uint32_t>(msg::FingerKind::kDynamixel)) {
    fail("kind", "simulated, modbot or dynamixel");
  }
  if (!within(d.base_x, -kMaxPosition, kMaxPosition) ||
      !within(d.base_y, -kMaxPosition, kMaxPosition)) {
    fail("base_x/base_y", "within 10 m");
  }
  if (!within(d.base_angle, -32.0, 32.0)) fail("base_angle", "in [-32, 32] rad");
  if (!within(d.endpoint_mass, 1e-4, 100.0)) fail("endpoint_mass", "in [0.0001, 100] kg");
  if (!within(d.effector_radius, 0.0, 0.5)) fail("effector_radius", "in [0, 0.5] m");
  if (!within(d.max_force, 1e-6, 1000.0)) fail("max_force", "in (0, 1000] N");
  if (!within(d.workspace_centre[0], -kMaxPosition, kMaxPosition) ||
      !within(d.workspace_centre[1], -kMaxPosition, kMaxPosition)) {
    fail("workspace_centre", "within 10 m");
  }
  for (std::size_t k = 0; k < std::min<std::size_t>(d.workspace_points, msg::kMaxWorkspacePoints);
       ++k) {
    if (!within(d.workspace_x[k], -kMaxPosition, kMaxPosition) ||
        !within(d.workspace_y[k], -kMaxPosition, kMaxPosition)) {
      fail("workspace_x/workspace_y[" + std::to_string(k) + "]", "within 10 m");
    }
  }
  ToWorkspace(d);     // 3..32 points about the centre
  ToFingerConfig(d);  // the linkage, its limits and sampling, friction, initial endpoint
}

coordinator::PolygonWorkspace ToWorkspace(const msg::FingerDescriptor& d) {
  if (d.workspace_points < 3 || d.workspace_points > msg::kMaxWorkspacePoints) {
    throw std::invalid_argument("FingerDescriptor " + std::to_string(d.finger_id) +
                                ": workspace_points must be in 3.." +
                                std::to_string(msg::kMaxWorkspacePoints));
  }
  std::vector<Eigen::Vector2d> vertices;
  for (std::size_t k = 0; k < d.workspace_points; ++k) {
    vertices.emplace_back(d.workspace_x[k], d.workspace_y[k]);
  }
  return coordinator::PolygonWorkspace(
      std::move(vertices), Eigen::Vector2d(d.workspace_centre[0], d.workspace_centre[1]));
}

}  // namespace palm::hand
