#include "palm/plant/modbot_plant.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace palm::plant {

namespace mb = bridge::modbot;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace {

Status FromLink(mb::LinkStatus s) {
  switch (s) {
    case mb::LinkStatus::kOk:
      return Status::kOk;
    case mb::LinkStatus::kTimeout:
      return Status::kTimeout;
    case mb::LinkStatus::kRefused:
      return Status::kRefused;
    case mb::LinkStatus::kDisconnected:
    case mb::LinkStatus::kError:
      return Status::kDisconnected;
  }
  return Status::kDisconnected;
}

sim::LinkageParams ParamsOf(const mb::IdentifyAnswer& a) {
  sim::LinkageParams p;
  p.l1 = a.link_lengths[0];
  p.l2 = a.link_lengths[1];
  p.l3 = a.link_lengths[2];
  p.l4 = a.link_lengths[3];
  p.ground_length = a.ground_length;
  p.extension = a.effector_offset;
  p.assembly_branch = a.assembly_branch;
  p.q1_min = a.joint_min[0];
  p.q1_max = a.joint_max[0];
  p.q4_min = a.joint_min[1];
  p.q4_max = a.joint_max[1];
  p.tau1_max = a.torque_max[0];
  p.tau4_max = a.torque_max[1];
  return p;
}

}  // namespace

void ModBotPlantConfig::Validate() const {
  if (port.empty()) throw std::invalid_argument("ModBot plant: port: empty");
  if (!bridge::IsSupportedBaud(baud)) {
    throw std::invalid_argument("ModBot plant: baud: unsupported rate " + std::to_string(baud));
  }
  if (identify_timeout.count() <= 0) {
    throw std::invalid_argument("ModBot plant: identify_timeout: must be > 0");
  }
  if (watchdog < std::chrono::milliseconds(1) || watchdog > std::chrono::seconds(10)) {
    throw std::invalid_argument("ModBot plant: watchdog: must be in 1 ms .. 10 s");
  }
  if (silent_after.count() <= 0) {
    throw std::invalid_argument("ModBot plant: silent_after: must be > 0");
  }
  if (stream_rate_hz < 0 || stream_rate_hz > 10000) {
    throw std::invalid_argument(
        "ModBot plant: stream_rate_hz: must be in 0 (answer mode) .. 10000");
  }
  if (reopen_interval.count() < 0) {
    throw std::invalid_argument("ModBot plant: reopen_interval: must be >= 0");
  }
}

ModBotPlant::ModBotPlant(std::uint32_t finger_id, ModBotPlantConfig config)
    : id_(finger_id), config_((config.Validate(), std::move(config))) {}

ModBotPlant::~ModBotPlant() {
  if (active_.load()) Deactivate();
}

void ModBotPlant::SetHealth(const Health& h) {
  std::function<void(const Health&)> cb;
  {
    std::lock_guard lock(mutex_);
    if (h == health_) return;
    health_ = h;
    cb = callbacks_.on_health;
  }
  if (cb) cb(h);
}

Status ModBotPlant::Configure(msg::FingerDescriptor* descriptor) {
  if (active_.load()) return Status::kRefused;
  if (descriptor != nullptr) {
    base_x_ = descriptor->base_x;
    base_y_ = descriptor->base_y;
    base_angle_ = descriptor->base_angle;
  }
  if (!link_) {
    mb::ModBotLinkOptions o;
    o.serial.path = config_.port;
    o.serial.baud = config_.baud;
    o.serial.reopen_interval = config_.reopen_interval;
    o.silent_after = config_.silent_after;
    o.on_state = [this](const mb::JointState& s) { OnState(s); };
    link_ = std::make_unique<mb::ModBotLink>(std::move(o));
  }
  mb::IdentifyAnswer id;
  const mb::LinkStatus ls = link_->Identify(config_.identify_timeout, &id);
  if (ls != mb::LinkStatus::kOk) {
    const Status s = FromLink(ls);
    SetHealth(
        {false, s, std::string("identify: ") + mb::ToString(ls) + ": " + link_->last_error()});
    return s;
  }
  std::unique_ptr<sim::Linkage> linkage;
  try {
    linkage = std::make_unique<sim::Linkage>(ParamsOf(id));
  } catch (const std::exception& e) {
    SetHealth({false, Status::kRefused, std::string("board's linkage refused: ") + e.what()});
    return Status::kRefused;
  }
  mb::Configure c;
  c.mode = mb::ControlMode::kTorque;
  c.stream_rate_hz = static_cast<std::uint16_t>(config_.stream_rate_hz);
  c.watchdog_timeout_us = static_cast<std::uint32_t>(config_.watchdog.count());
  c.torque_limit = id.torque_max;
  const mb::LinkStatus cs = link_->Configure(c, config_.identify_timeout);
  if (cs != mb::LinkStatus::kOk) {
    const Status s = FromLink(cs);
    SetHealth(
        {false, s, std::string("configure: ") + mb::ToString(cs) + ": " + link_->last_error()});
    return s;
  }
  // Torque stays zero until Activate(): the board's watchdog trips without commands.
  board_config_ = c;
  linkage_ = std::move(linkage);
  if (descriptor != nullptr) {
    descriptor->finger_id = id_;
    descriptor->kind = msg::FingerKind::kModBot;
    descriptor->link_lengths = {id.link_lengths[0], id.link_lengths[1], id.link_lengths[2],
                                id.link_lengths[3], id.ground_length};
    descriptor->effector_offset = {id.effector_offset, 0.0};
    descriptor->assembly_branch = id.assembly_branch;
    descriptor->joint_min = {id.joint_min[0], id.joint_min[1]};
    descriptor->joint_max = {id.joint_max[0], id.joint_max[1]};
    descriptor->torque_max = {id.torque_max[0], id.torque_max[1]};
  }
  std::lock_guard lock(mutex_);
  identity_ = id;
  configured_ = true;
  health_ = {false, Status::kNotActive, "configured, not active"};
  return Status::kOk;
}

Status ModBotPlant::Activate(Callbacks callbacks) {
  {
    std::lock_guard lock(mutex_);
    if (!configured_ || active_.load()) return Status::kNotActive;
  }
  // Torque mode again (Deactivate() left the board idle).
  const mb::LinkStatus cs = link_->Configure(board_config_, config_.identify_timeout);
  if (cs != mb::LinkStatus::kOk) {
    const Status s = FromLink(cs);
    SetHealth(
        {false, s, std::string("configure: ") + mb::ToString(cs) + ": " + link_->last_error()});
    return s;
  }
  {
    std::lock_guard lock(mutex_);
    callbacks_ = std::move(callbacks);
    health_ = {false, Status::kNotActive, "activating"};
    last_write_ = Clock::now();
  }
  states_ = 0;
  stop_ = false;
  active_ = true;
  thread_ = std::thread([this] { Loop(); });
  return Status::kOk;
}

void ModBotPlant::OnState(const mb::JointState& s) {
  if (!active_.load(std::memory_order_relaxed) || !linkage_) return;
  msg::JointState js;
  js.finger_id = id_;
  js.stamp_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch()).count();
  js.position = {s.angle[0], s.angle[1]};
  js.velocity = {s.velocity[0], s.velocity[1]};
  js.torque = {s.torque[0], s.torque[1]};
  const Eigen::Vector2d q(s.angle[0], s.angle[1]);
  const Eigen::Vector2d qd(s.velocity[0], s.velocity[1]);
  // The linkage's base frame placed in the hand frame by the descriptor's base pose.
  const Eigen::Rotation2Dd rot(base_angle_);
  sim::LinkagePose pose;
  if (linkage_->ForwardKinematics(q, &pose)) {
    const Eigen::Vector2d p = Eigen::Vector2d(base_x_, base_y_) + rot * pose.endpoint;
    js.endpoint = {p.x(), p.y()};
  }
  Eigen::Matrix2d jac;
  if (linkage_->Jacobian(q, &jac)) {
    const Eigen::Vector2d v = rot * (jac * qd);
    js.endpoint_velocity = {v.x(), v.y()};
  }
  std::function<void(const msg::JointState&)> cb;
  {
    std::lock_guard lock(mutex_);
    if (config_.stream_rate_hz > 0) {
      js.step = states_.load(std::memory_order_relaxed) + 1;  // each streamed sample a step
    } else {
      // The step whose low 32 bits the board echoed, nearest below the newest step written.
      std::uint64_t step = (last_step_ & ~0xFFFFFFFFull) | s.command_seq;
      if (step > last_step_ && step >= (1ull << 32)) step -= 1ull << 32;
      js.step = step;
    }
    cb = callbacks_.on_joints;
  }
  states_.fetch_add(1, std::memory_order_relaxed);
  if (cb) cb(js);
}

void ModBotPlant::UpdateHealth() {
  const mb::LinkHealth h = link_->health();
  if (!h.connected) {
    SetHealth({false, Status::kDisconnected, "device gone (" + config_.port + ")"});
  } else if (h.faults != 0) {
    SetHealth({false, Status::kFault, "board fault: " + mb::DescribeFaults(h.faults)});
  } else if (h.silent) {
    SetHealth(
        {false, Status::kTimeout,
         "board silent for more than " + std::to_string(config_.silent_after.count()) + " ms"});
  } else {
    SetHealth({});
  }
}

void ModBotPlant::Loop() {
  const auto heartbeat_after = config_.silent_after / 2;
  // A frame ends the wait at once; the bound only paces the silence check and the heartbeats (a
  // 1 ms bound woke the thread 1000 times a second for nothing).
  const auto idle =
      std::clamp(std::chrono::duration_cast<std::chrono::microseconds>(config_.silent_after / 4),
                 std::chrono::microseconds(500), std::chrono::microseconds(5000));
  auto last_heartbeat = Clock::now();
  while (!stop_.load()) {
    link_->Poll(idle);
    const auto now = Clock::now();
    // No commands flowing (the finger is idle or safe): keep the board talking.
    if (link_->health().since_last_frame > heartbeat_after &&
        now - last_heartbeat > heartbeat_after) {
      link_->SendHeartbeat(static_cast<std::uint64_t>(
          std::chrono::duration_cast<std::chrono::microseconds>(now.time_since_epoch()).count()));
      last_heartbeat = now;
    }
    UpdateHealth();
  }
}

Status ModBotPlant::Write(const msg::FingerActuation& a) {
  if (!active_.load()) return Status::kNotActive;
  if (!std::isfinite(a.torque[0]) || !std::isfinite(a.torque[1])) return Status::kRefused;
  {
    std::lock_guard lock(mutex_);
    last_step_ = a.step;
    last_write_ = Clock::now();
  }
  const mb::LinkStatus s =
      link_->SendTorques(static_cast<std::uint32_t>(a.step), static_cast<float>(a.torque[0]),
                         static_cast<float>(a.torque[1]));
  if (s != mb::LinkStatus::kOk) return FromLink(s);
  const Health h = health();
  return h.ok ? Status::kOk : h.status;
}

Status ModBotPlant::Deactivate() {
  if (!active_.load()) return Status::kNotActive;
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  active_ = false;
  link_->SendTorques(0, 0.0f, 0.0f);
  mb::Configure idle = board_config_;
  idle.mode = mb::ControlMode::kIdle;
  const mb::LinkStatus s = link_->Configure(idle, config_.identify_timeout);
  {
    std::lock_guard lock(mutex_);
    callbacks_ = {};
    health_ = {false, Status::kNotActive, "not active"};
  }
  return s == mb::LinkStatus::kOk ? Status::kOk : FromLink(s);
}

Health ModBotPlant::health() const {
  std::lock_guard lock(mutex_);
  return health_;
}

std::optional<mb::IdentifyAnswer> ModBotPlant::identity() const {
  std::lock_guard lock(mutex_);
  return identity_;
}

}  // namespace palm::plant
