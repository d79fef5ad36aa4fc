#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "palm/finger/finger_controller.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"

namespace palm::hand {

namespace {
const FingerSpec& FindSpec(const Scenario& s, std::uint32_t id) {
  const FingerSpec* f = s.Finger(id);
  if (f == nullptr) {
    throw std::invalid_argument("FingerStage: the scenario has no finger " + std::to_string(id));
  }
  return *f;
}
bool Finite(const msg::Vec2& v) {
  return std::isfinite(v[0]) && std::isfinite(v[1]);
}
}  // namespace

struct FingerStage::Impl {
  Impl(const Scenario& s, std::uint32_t id)
      : spec(FindSpec(s, id)),
        descriptor(MakeDescriptor(spec)),
        linkage(spec.linkage),
        controller(spec.control),
        rotation(spec.base_angle),
        gravity(s.world.gravity_on_fingers ? s.world.gravity : 0.0) {}
  FingerSpec spec;
  msg::FingerDescriptor descriptor;
  sim::Linkage linkage;  // the finger's own kinematic model (a ModBot knows its linkage)
  finger::FingerController controller;
  Eigen::Rotation2Dd rotation;
  double gravity;
  msg::FingerMode mode = msg::FingerMode::kIdle;
  std::uint64_t rejected = 0;
  // The last command acted on, and the hold it leaves when the commands are lost.
  bool commanded = false;
  bool commanded_contact = false;
  Eigen::Vector2d commanded_force = Eigen::Vector2d::Zero();
  bool holding = false;
  bool hold_contact = false;
  Eigen::Vector2d hold_point = Eigen::Vector2d::Zero();

  bool JointsValid(const msg::JointState& j) const {
    return j.finger_id == spec.id && Finite(j.position) && Finite(j.velocity) && Finite(j.torque) &&
           Finite(j.endpoint) && Finite(j.endpoint_velocity);
  }
  Eigen::Vector2d Weight() const { return {0.0, spec.mass * gravity}; }
  // Hold: the contact force of the last command (scaled), a spring to the hold point (bounded by
  // the finger's force limit) and damping; the finger's own weight is always carried.
  Eigen::Vector2d HoldForce(const msg::JointState& j, double scale) const {
    const Eigen::Vector2d x(j.endpoint[0], j.endpoint[1]);
    const Eigen::Vector2d v(j.endpoint_velocity[0], j.endpoint_velocity[1]);
    constexpr double kStiffness = 300.0;  // [N/m]
    constexpr double kDamping = 4.0;      // [N s/m]
    Eigen::Vector2d spring = kStiffness * (hold_point - x) - kDamping * v;
    const double limit = descriptor.max_force > 0.0 ? descriptor.max_force : 5.0;
    if (spring.norm() > limit) spring *= limit / spring.norm();
    Eigen::Vector2d f = spring + Weight();
    if (hold_contact) f += std::clamp(scale, 0.0, 1.0) * (commanded_force - Weight());
    return f;
  }
  // The low level: endpoint force (world frame) to joint torques, into `a`.
  msg::FingerActuation Torques(const Eigen::Vector2d& force, const msg::JointState& joints,
                               msg::FingerActuation a) {
    const Eigen::Vector2d q(joints.position[0], joints.position[1]);
    finger::FingerControlInput in;
    if (!linkage.Jacobian(q, &in.jacobian)) {
      ++rejected;
      return a;
    }
    in.force_desired = rotation.inverse() * force;  // base frame, as the Jacobian
    in.tau_max = {spec.linkage.tau1_max, spec.linkage.tau4_max};
    in.tau_min = -in.tau_max;
    in.tau_measured = {joints.torque[0], joints.torque[1]};
    in.q = q;
    in.qdot = {joints.velocity[0], joints.velocity[1]};
    in.q_desired = q;
    const finger::FingerControlOutput out = controller.Step(in);
    a.torque = {out.tau.x(), out.tau.y()};
    return a;
  }
  // Safe behaviour (a fault of the finger's own): carry its own weight, spring back to the
  // workspace centre with damping, so the finger lets go of the object and backs away.
  Eigen::Vector2d SafeForce(const msg::JointState& j) const {
    const Eigen::Vector2d x(j.endpoint[0], j.endpoint[1]);
    const Eigen::Vector2d v(j.endpoint_velocity[0], j.endpoint_velocity[1]);
    const Eigen::Vector2d centre(descriptor.workspace_centre[0], descriptor.workspace_centre[1]);
    constexpr double kStiffness = 60.0;  // [N/m]
    constexpr double kDamping = 3.0;     // [N s/m]
    return kStiffness * (centre - x) - kDamping * v + Weight();
  }
};

FingerStage::FingerStage(const Scenario& scenario, std::uint32_t id)
    : impl_(std::make_unique<Impl>(scenario, id)) {}
FingerStage::~FingerStage() = default;

msg::FingerDescriptor FingerStage::Descriptor() const {
  return impl_->descriptor;
}

msg::FingerState FingerStage::Sense(const msg::JointState& joints) {
  Impl& m = *impl_;
  msg::FingerState s;
  s.finger_id = m.spec.id;
  s.step = joints.step;
  s.stamp_ns = joints.stamp_ns;
  s.mode = m.mode;
  if (!m.JointsValid(joints)) {
    ++m.rejected;
    s.position = {NAN, NAN};
    return s;
  }
  s.position = joints.endpoint;
  s.velocity = joints.endpoint_velocity;
  const Eigen::Vector2d q(joints.position[0], joints.position[1]);
  const Eigen::Vector2d tau(joints.torque[0], joints.torque[1]);
  const Eigen::Vector2d force = m.rotation * m.linkage.EndpointForce(q, tau);
  s.force = {force.x(), force.y()};
  s.in_contact = joints.in_contact;
  s.contact_angle = joints.contact_angle;
  return s;
}

msg::FingerActuation FingerStage::Act(const msg::FingerCommand* command,
                                      const msg::JointState& joints) {
  Impl& m = *impl_;
  msg::FingerActuation a;
  a.finger_id = m.spec.id;
  a.step = joints.step;
  a.stamp_ns = joints.stamp_ns;
  if (!m.JointsValid(joints)) {
    ++m.rejected;
    m.mode = msg::FingerMode::kSafe;
    return a;  // zero torque
  }
  const bool command_ok =
      command != nullptr && command->finger_id == m.spec.id && Finite(command->force);
  if (command != nullptr && !command_ok) ++m.rejected;
  Eigen::Vector2d force;
  if (command_ok) {
    force = {command->force[0], command->force[1]};
    m.mode = command->mode;
    m.commanded = true;
    m.commanded_contact = command->mode == msg::FingerMode::kContact || joints.in_contact;
    m.commanded_force = force;
    m.holding = false;
  } else {
    force = m.SafeForce(joints);
    m.mode = msg::FingerMode::kSafe;
    m.holding = false;
  }
  return m.Torques(force, joints, a);
}

msg::FingerActuation FingerStage::Hold(const msg::JointState& joints, double force_scale) {
  Impl& m = *impl_;
  msg::FingerActuation a;
  a.finger_id = m.spec.id;
  a.step = joints.step;
  a.stamp_ns = joints.stamp_ns;
  if (!m.JointsValid(joints) || !std::isfinite(force_scale)) {
    ++m.rejected;
    return a;  // zero torque
  }
  if (!m.holding) {
    m.holding = true;
    m.hold_point = {joints.endpoint[0], joints.endpoint[1]};
    m.hold_contact = m.commanded && m.commanded_contact;
  }
  m.mode = force_scale >= 1.0 ? msg::FingerMode::kHold : msg::FingerMode::kRelease;
  return m.Torques(m.HoldForce(joints, force_scale), joints, a);
}

std::uint64_t FingerStage::rejected() const {
  return impl_->rejected;
}

}  // namespace palm::hand
