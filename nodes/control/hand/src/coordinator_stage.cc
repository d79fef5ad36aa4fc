#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>

#include "palm/coordinator/coordinator.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"

namespace palm::hand {

namespace {
msg::FingerMode ToMessage(coordinator::FingerMode mode) {
  switch (mode) {
    case coordinator::FingerMode::kContact:
      return msg::FingerMode::kContact;
    case coordinator::FingerMode::kApproach:
      return msg::FingerMode::kApproach;
    case coordinator::FingerMode::kBreak:
      return msg::FingerMode::kBreak;
    case coordinator::FingerMode::kReturnToWorkspace:
      return msg::FingerMode::kReturn;
    case coordinator::FingerMode::kInvalid:
      break;
  }
  return msg::FingerMode::kIdle;
}
}  // namespace

namespace {
coordinator::CoordinatorSettings WithTimeStep(const Scenario& s) {
  coordinator::CoordinatorSettings c = s.coordinator;
  c.time_step = s.time_step;
  return c;
}
}  // namespace

struct CoordinatorStage::Impl {
  explicit Impl(const Scenario& s)
      : shape(sim::ObjectShape::FromConfig(s.world.object.shape)),
        coordinator(WithTimeStep(s), &shape) {
    feasibility.speed_scale = 1.0;
  }

  struct Known {
    std::uint32_t id = 0;
    msg::FingerDescriptor descriptor;
    std::optional<coordinator::PolygonWorkspace> workspace;
  };
  sim::ObjectShape shape;  // the known object (the experiments' "known shape")
  coordinator::Coordinator coordinator;
  std::vector<Known> fingers;  // ascending id
  std::vector<coordinator::FingerInput> inputs;
  std::vector<coordinator::FingerCommand> outputs;
  msg::GraspFeasibility feasibility;
  std::uint64_t rejected = 0;

  const Known* Find(std::uint32_t id) const {
    for (const Known& k : fingers) {
      if (k.id == id) return &k;
    }
    return nullptr;
  }
};

CoordinatorStage::CoordinatorStage(const Scenario& scenario)
    : impl_(std::make_unique<Impl>(scenario)) {
  impl_->inputs.reserve(sim::kMaxFingers);
  impl_->outputs.resize(sim::kMaxFingers);
}
CoordinatorStage::~CoordinatorStage() = default;

bool CoordinatorStage::UpsertFinger(const msg::FingerDescriptor& descriptor) {
  Impl::Known k;
  k.id = descriptor.finger_id;
  k.descriptor = descriptor;
  try {
    ValidateDescriptor(descriptor);  // the same rules as the world's
    k.workspace.emplace(ToWorkspace(descriptor));
  } catch (const std::invalid_argument&) {
    ++impl_->rejected;
    return false;
  }
  auto& list = impl_->fingers;
  auto it =
      std::find_if(list.begin(), list.end(), [&](const Impl::Known& e) { return e.id >= k.id; });
  if (it != list.end() && it->id == k.id) {
    *it = std::move(k);
  } else {
    if (list.size() >= static_cast<std::size_t>(sim::kMaxFingers)) {
      ++impl_->rejected;
      return false;
    }
    list.insert(it, std::move(k));
  }
  return true;
}

void CoordinatorStage::RemoveFinger(std::uint32_t id) {
  std::erase_if(impl_->fingers, [id](const Impl::Known& k) { return k.id == id; });
}

std::size_t CoordinatorStage::finger_count() const {
  return impl_->fingers.size();
}

void CoordinatorStage::Step(const msg::WrenchCommand& wrench, const msg::ObjectState& object,
                            std::span<const msg::FingerState> fingers,
                            std::vector<msg::FingerCommand>* commands) {
  Impl& m = *impl_;
  commands->clear();
  m.inputs.clear();
  const Eigen::Vector2d x_o(object.x, object.y);
  const Eigen::Rotation2Dd rot(object.theta);
  for (const msg::FingerState& s : fingers) {
    const Impl::Known* k = m.Find(s.finger_id);
    const bool finite = std::isfinite(s.position[0]) && std::isfinite(s.position[1]) &&
                        std::isfinite(s.velocity[0]) && std::isfinite(s.velocity[1]) &&
                        std::isfinite(s.contact_angle);
    if (k == nullptr || !finite || m.inputs.size() >= static_cast<std::size_t>(sim::kMaxFingers)) {
      ++m.rejected;
      continue;
    }
    coordinator::FingerInput in;
    in.id = static_cast<int>(s.finger_id);
    in.position = {s.position[0], s.position[1]};
    in.velocity = {s.velocity[0], s.velocity[1]};
    in.in_contact = s.in_contact;
    // Only the simulated world senses contact; every other finger estimates it.
    in.contact_estimated = k->descriptor.kind != msg::FingerKind::kSimulated;
    // The world applies a finger's force at its end-effector centre; the normal is the object's
    // at the contact angle.
    in.contact_point = in.position;
    in.contact_normal = rot * m.shape.Normal(s.contact_angle);
    in.workspace = &*k->workspace;
    in.max_force = k->descriptor.max_force;
    in.mass = k->descriptor.endpoint_mass;
    m.inputs.push_back(in);
  }
  coordinator::CoordinatorInput input;
  input.wrench = {wrench.fx, wrench.fy, wrench.mz};
  input.object_pose = {object.x, object.y, object.theta};
  input.object_velocity = {object.vx, object.vy, object.omega};
  input.fingers = m.inputs;
  const auto status = m.coordinator.Step(input, m.outputs);
  if (status == coordinator::CoordinatorStatus::kInvalidInput) ++m.rejected;
  for (std::size_t i = 0; i < m.inputs.size(); ++i) {
    const coordinator::FingerCommand& c = m.outputs[i];
    msg::FingerCommand out;
    out.finger_id = static_cast<std::uint32_t>(c.id);
    out.step = object.step;
    out.stamp_ns = object.stamp_ns;
    out.mode = ToMessage(c.mode);
    out.force = {c.force.x(), c.force.y()};
    const coordinator::Workspace& reach = *m.inputs[i].workspace;
    Eigen::Vector2d target = reach.centre();
    if (c.mode == coordinator::FingerMode::kApproach ||
        c.mode == coordinator::FingerMode::kContact) {
      // A contact point beyond the finger's reach (an object moved or fallen away) is headed for
      // as far as the finger can go: no finger is sent a target outside its workspace.
      const Eigen::Vector2d point = x_o + rot * m.shape.Point(c.target_theta);
      if (point.allFinite()) target = reach.Nearest(point);
    }
    out.target = {target.x(), target.y()};
    commands->push_back(out);
  }
  const coordinator::GraspFeasibility& g = m.coordinator.feasibility();
  msg::GraspFeasibility& f = m.feasibility;
  f = {};
  f.step = object.step;
  f.stamp_ns = object.stamp_ns;
  f.contacts = static_cast<std::uint32_t>(std::min<int>(g.contact_count, msg::kMaxContacts));
  for (std::uint32_t k = 0; k < f.contacts; ++k) {
    const coordinator::ContactFeasibility& c = g.contacts[k];
    f.finger_ids[k] = static_cast<std::uint32_t>(c.id);
    f.limit_distance[k] = c.distance;
    f.time_to_limit[k] = std::isfinite(c.time_to_limit) ? c.time_to_limit : -1.0;
    if (c.may_break) f.may_break |= 1u << k;
  }
  f.regrasp_possible = g.regrasp_possible;
  f.pause = g.pause;
  f.speed_scale = g.speed_scale;
  f.regrasp_time_s = g.regrasp_time;
}

const msg::GraspFeasibility& CoordinatorStage::Feasibility() const {
  return impl_->feasibility;
}

std::uint64_t CoordinatorStage::rejected() const {
  return impl_->rejected;
}

}  // namespace palm::hand
