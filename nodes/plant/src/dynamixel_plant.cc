#include "palm/plant/dynamixel_plant.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "dxl_common.h"

namespace palm::plant {

namespace dxl = bridge::dxl;
using Clock = std::chrono::steady_clock;

DynamixelPlant::DynamixelPlant(std::uint32_t finger_id, dxl::FingerConfig config,
                               std::chrono::microseconds period, std::optional<int> link_baud)
    : id_(finger_id),
      config_((config.Validate(), std::move(config))),
      period_(period),
      link_baud_(link_baud) {
  if (period_ < std::chrono::microseconds(100) || period_ > std::chrono::microseconds(100000)) {
    throw std::invalid_argument("DYNAMIXEL plant: period must be in 0.1..100 ms");
  }
}

DynamixelPlant::~DynamixelPlant() {
  if (active_.load()) Deactivate();
}

void DynamixelPlant::SetHealth(const dxl::FingerHealth& fh) {
  const Health h = detail::HealthOf(fh);
  std::function<void(const Health&)> cb;
  {
    std::lock_guard lock(mutex_);
    if (h == health_) return;
    health_ = h;
    cb = callbacks_.on_health;
  }
  if (cb) cb(h);
}

Status DynamixelPlant::Configure(msg::FingerDescriptor* descriptor) {
  if (active_.load()) return Status::kRefused;
  try {
    if (!finger_) {
      const int baud = link_baud_.value_or(config_.baud);
      finger_ =
          std::make_unique<dxl::DxlFinger>(config_, bridge::SerialLink::Open(config_.port, baud));
    }
  } catch (const std::exception& e) {
    SetHealth({false, std::string("serial link: ") + e.what()});
    return Status::kDisconnected;
  }
  const dxl::FingerHealth h = finger_->Setup();
  if (!h.ok) {
    finger_->Shutdown();
    SetHealth(h);
    return detail::HealthOf(h).status;
  }
  finger_->Shutdown();  // torque off until Activate()
  std::unique_ptr<detail::FingerGeometry> geometry;
  if (descriptor != nullptr) {
    descriptor->finger_id = id_;
    descriptor->kind = msg::FingerKind::kDynamixel;
    const dxl::ModelInfo& m = config_.model_info();
    const double kt = config_.torque_per_amp > 0 ? config_.torque_per_amp : m.torque_per_amp;
    const double tau_max = finger_->limit_counts() * m.current_unit_a * kt * config_.gear_ratio;
    for (double& t : descriptor->torque_max) t = t > 0 ? std::min(t, tau_max) : tau_max;
    // The linkage is the scenario's (servos know no geometry): endpoint and its velocity from it.
    geometry = std::make_unique<detail::FingerGeometry>(*descriptor);
  }
  std::lock_guard lock(mutex_);
  geometry_ = std::move(geometry);
  configured_ = true;
  health_ = {false, Status::kNotActive, "configured, not active"};
  return Status::kOk;
}

Status DynamixelPlant::Activate(Callbacks callbacks) {
  {
    std::lock_guard lock(mutex_);
    if (!configured_ || active_.load()) return Status::kNotActive;
    callbacks_ = std::move(callbacks);
    newest_ = msg::FingerActuation{};
    newest_.finger_id = id_;
  }
  const dxl::FingerHealth h = finger_->Setup();
  SetHealth(h);
  if (!h.ok) {
    finger_->Shutdown();
    return detail::HealthOf(h).status;
  }
  cycles_ = 0;
  missed_ = 0;
  last_setup_ = Clock::now();
  active_ = true;
  thread_ = std::thread([this] { Loop(); });
  return Status::kOk;
}

Status DynamixelPlant::Write(const msg::FingerActuation& a) {
  if (!active_.load()) return Status::kNotActive;
  if (!std::isfinite(a.torque[0]) || !std::isfinite(a.torque[1])) return Status::kRefused;
  std::lock_guard lock(mutex_);
  newest_ = a;
  return health_.ok ? Status::kOk : health_.status;
}

void DynamixelPlant::Loop() {
  auto next = Clock::now();
  dxl::FingerFeedback fb;
  while (active_.load()) {
    msg::FingerActuation a;
    {
      std::lock_guard lock(mutex_);
      a = newest_;
    }
    dxl::FingerHealth h = finger_->Cycle({a.torque[0], a.torque[1]}, &fb);
    ++cycles_;
    // Servos that stopped on their own (bus watchdog: a host stall longer than it, a cut bus) or
    // came back from a power loss are set up again, at most twice a second, and the finger stays
    // safe until then (its health says why).
    if (finger_->NeedsSetup() && Clock::now() - last_setup_ >= std::chrono::milliseconds(500)) {
      last_setup_ = Clock::now();
      SetHealth(h);  // the reason, first
      h = finger_->Setup();
      ++setups_;
      if (!h.ok) h.why = "set up again failed: " + h.why;
    }
    if (!fb.fresh[0] || !fb.fresh[1]) ++missed_;
    SetHealth(h);
    if (fb.fresh[0] && fb.fresh[1]) {
      msg::JointState js;
      js.finger_id = id_;
      // A hardware finger has no world step: each sample is a step of its own (the finger's
      // caches answer a step once; an echo of the actuation's step would stay at its first).
      js.step = cycles_.load();
      js.stamp_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now().time_since_epoch())
              .count();
      js.position = {fb.q[0], fb.q[1]};
      js.velocity = {fb.dq[0], fb.dq[1]};
      js.torque = {fb.tau[0], fb.tau[1]};
      if (geometry_) geometry_->Place(fb.q, fb.dq, &js);
      std::function<void(const msg::JointState&)> cb;
      {
        std::lock_guard lock(mutex_);
        cb = callbacks_.on_joints;
      }
      if (cb) cb(js);
    }
    next += period_;
    const auto now = Clock::now();
    if (next < now) next = now;  // a stall: no burst of catch-up cycles
    std::this_thread::sleep_until(next);
  }
}

Status DynamixelPlant::Deactivate() {
  if (!active_.exchange(false)) return Status::kNotActive;
  if (thread_.joinable()) thread_.join();
  const dxl::FingerHealth h = finger_->Shutdown();
  std::lock_guard lock(mutex_);
  health_ = {false, Status::kNotActive, h.why};
  return h.why == "shut down" ? Status::kOk : Status::kTimeout;
}

Health DynamixelPlant::health() const {
  std::lock_guard lock(mutex_);
  return health_;
}

std::unique_ptr<Plant> MakeDynamixelPlant(std::uint32_t finger_id, const std::string& config_file) {
  return std::make_unique<DynamixelPlant>(finger_id, dxl::LoadFingerConfig(config_file));
}

}  // namespace palm::plant
