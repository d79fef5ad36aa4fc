#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "palm/hand/descriptor.h"
#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"

namespace palm::hand {

namespace {
std::int64_t StampNs(std::uint64_t step, double dt) {
  return static_cast<std::int64_t>(std::llround(static_cast<double>(step) * dt * 1e9));
}
}  // namespace

struct WorldStage::Impl {
  explicit Impl(const Scenario& s) : world(s.world), support(s.support), dt(s.time_step) {
    supported = support.until_contacts > 0;
    world.SetObjectPinned(supported);
    applied.fill(false);
  }
  sim::World world;
  SupportSettings support;
  double dt;
  bool supported = false;
  std::array<bool, sim::kMaxFingers> applied{};  // by index into world.fingers()
  WorldReport report;
  std::uint64_t rejected = 0;
  // Contact breaks and regrasps after the grasp.
  struct Track {
    std::uint32_t id;
    bool was_in_contact;
    bool has_broken;
  };
  std::vector<Track> tracks;
  bool grasped = false;
  std::uint64_t breaks = 0, regrasps = 0;
};

WorldStage::WorldStage(const Scenario& scenario) : impl_(std::make_unique<Impl>(scenario)) {}
WorldStage::~WorldStage() = default;

bool WorldStage::AddFinger(const msg::FingerDescriptor& descriptor) {
  try {
    ValidateDescriptor(descriptor);
    const sim::FingerConfig config = ToFingerConfig(descriptor);
    impl_->world.AddFinger(static_cast<int>(descriptor.finger_id), config);
  } catch (const std::invalid_argument&) {
    ++impl_->rejected;
    return false;
  }
  impl_->applied.fill(false);
  return true;
}

void WorldStage::RemoveFinger(std::uint32_t id) {
  if (impl_->world.HasFinger(static_cast<int>(id))) {
    impl_->world.RemoveFinger(static_cast<int>(id));
  }
  impl_->applied.fill(false);
}

bool WorldStage::Apply(const msg::FingerActuation& actuation) {
  const int id = static_cast<int>(actuation.finger_id);
  const Eigen::Vector2d tau(actuation.torque[0], actuation.torque[1]);
  if (!impl_->world.SetJointTorques(id, tau)) {
    ++impl_->rejected;
    return false;
  }
  const auto states = impl_->world.fingers();
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (states[i].id == id) impl_->applied[i] = true;
  }
  return true;
}

void WorldStage::Step() {
  Impl& m = *impl_;
  const auto before = m.world.fingers();
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (!m.applied[i]) (void)m.world.SetJointTorques(before[i].id, Eigen::Vector2d::Zero());
  }
  m.report.step = static_cast<std::uint64_t>(m.world.step_count());
  m.report.object_supported = m.supported;
  m.world.Step();
  m.applied.fill(false);
  const auto states = m.world.fingers();
  m.report.fingers.resize(states.size());
  int contacts = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    WorldFingerReport& r = m.report.fingers[i];
    r.id = static_cast<std::uint32_t>(states[i].id);
    r.actuator_force = {states[i].applied_force.x(), states[i].applied_force.y()};
    r.contact_force = {states[i].contact_force.x(), states[i].contact_force.y()};
    r.in_contact = states[i].in_contact;
    r.at_limit = states[i].at_limit;
    contacts += states[i].in_contact ? 1 : 0;
  }
  if (!m.grasped && !m.supported && contacts >= 2) m.grasped = true;
  for (const WorldFingerReport& r : m.report.fingers) {
    auto it = std::find_if(m.tracks.begin(), m.tracks.end(),
                           [&](const Impl::Track& t) { return t.id == r.id; });
    if (it == m.tracks.end()) it = m.tracks.insert(m.tracks.end(), {r.id, false, false});
    if (m.grasped) {
      if (it->was_in_contact && !r.in_contact) {
        ++m.breaks;
        it->has_broken = true;
      } else if (!it->was_in_contact && r.in_contact && it->has_broken) {
        ++m.regrasps;
      }
    }
    it->was_in_contact = r.in_contact;
  }
  m.report.counters = limits();
  if (m.supported &&
      (contacts >= m.support.until_contacts || m.world.time() >= m.support.max_time)) {
    m.supported = false;
    m.world.SetObjectPinned(false);
  }
}

std::uint64_t WorldStage::step() const {
  return static_cast<std::uint64_t>(impl_->world.step_count());
}

msg::ObjectState WorldStage::Object() const {
  const sim::ObjectState& o = impl_->world.object();
  msg::ObjectState s;
  s.step = step();
  s.stamp_ns = StampNs(s.step, impl_->dt);
  s.x = o.pose.x();
  s.y = o.pose.y();
  s.theta = o.pose.z();
  s.vx = o.velocity.x();
  s.vy = o.velocity.y();
  s.omega = o.velocity.z();
  // Every counter has its field (a counter without one does not compile); saturated, not wrapped.
  const Limits c = limits();
#define PALM_COPY_COUNTER(name) \
  s.name = static_cast<std::uint32_t>(std::min<std::uint64_t>(c.name, UINT32_MAX));
  PALM_RUN_COUNTERS(PALM_COPY_COUNTER)
#undef PALM_COPY_COUNTER
  return s;
}

msg::JointState WorldStage::Joints(std::uint32_t id) const {
  msg::JointState j;
  j.finger_id = id;
  j.step = step();
  j.stamp_ns = StampNs(j.step, impl_->dt);
  const sim::World& w = impl_->world;
  if (!w.HasFinger(static_cast<int>(id))) return j;
  const sim::FingerState& f = w.finger(static_cast<int>(id));
  j.position = {f.joint_angles.x(), f.joint_angles.y()};
  // Joint rates from the endpoint velocity through the linkage Jacobian (base frame).
  Eigen::Matrix2d jac;
  if (w.linkage(static_cast<int>(id)).Jacobian(f.joint_angles, &jac) &&
      std::abs(jac.determinant()) > 1e-12) {
    const Eigen::Rotation2Dd rot(w.finger_config(static_cast<int>(id)).base_angle);
    const Eigen::Vector2d qdot = jac.inverse() * (rot.inverse() * f.velocity);
    j.velocity = {qdot.x(), qdot.y()};
  }
  j.torque = {f.applied_torques.x(), f.applied_torques.y()};
  j.endpoint = {f.position.x(), f.position.y()};
  j.endpoint_velocity = {f.velocity.x(), f.velocity.y()};
  j.in_contact = f.in_contact;
  j.contact_angle = f.contact_angle;
  j.contact_force = {f.contact_force.x(), f.contact_force.y()};
  return j;
}

const WorldReport& WorldStage::Report() const {
  return impl_->report;
}
bool WorldStage::object_supported() const {
  return impl_->supported;
}
std::uint64_t WorldStage::rejected() const {
  return impl_->rejected;
}

WorldStage::Limits WorldStage::limits() const {
  const sim::World::Limits& l = impl_->world.limits();
  Limits c;
  c.contact_breaks = impl_->breaks;
  c.regrasps = impl_->regrasps;
#define PALM_COPY_LIMIT(name) c.name = l.name;
  PALM_WORLD_LIMITS(PALM_COPY_LIMIT)
#undef PALM_COPY_LIMIT
  return c;
}

}  // namespace palm::hand
