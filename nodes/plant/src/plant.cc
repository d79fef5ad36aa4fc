#include "palm/plant/plant.h"

#include <cmath>

namespace palm::plant {

const char* ToString(Status s) {
  switch (s) {
    case Status::kOk:
      return "ok";
    case Status::kNotActive:
      return "not active";
    case Status::kTimeout:
      return "timeout";
    case Status::kFault:
      return "fault";
    case Status::kDisconnected:
      return "disconnected";
    case Status::kRefused:
      return "refused";
  }
  return "unknown";
}

Status MockPlant::Configure(msg::FingerDescriptor* descriptor) {
  std::lock_guard lock(mutex_);
  if (descriptor != nullptr) descriptor->finger_id = id_;
  configured_ = true;
  return Status::kOk;
}

Status MockPlant::Activate(Callbacks callbacks) {
  std::lock_guard lock(mutex_);
  if (!configured_) return Status::kNotActive;
  callbacks_ = std::move(callbacks);
  active_ = true;
  return Status::kOk;
}

Status MockPlant::Write(const msg::FingerActuation& a) {
  msg::JointState js;
  std::function<void(const msg::JointState&)> on_joints;
  {
    std::lock_guard lock(mutex_);
    if (!active_) return Status::kNotActive;
    if (!health_.ok) return Status::kFault;
    if (!std::isfinite(a.torque[0]) || !std::isfinite(a.torque[1])) return Status::kRefused;
    if (failing_writes_ > 0) {
      --failing_writes_;
      return Status::kTimeout;
    }
    ++writes_;
    last_ = a;
    if (silent_ || !mirror_) return Status::kOk;
    js.finger_id = id_;
    js.step = a.step;
    js.torque = a.torque;
    on_joints = callbacks_.on_joints;
  }
  if (on_joints) on_joints(js);
  return Status::kOk;
}

Status MockPlant::Deactivate() {
  std::lock_guard lock(mutex_);
  if (!active_) return Status::kNotActive;
  last_.torque = {0.0, 0.0};
  active_ = false;
  return Status::kOk;
}

Health MockPlant::health() const {
  std::lock_guard lock(mutex_);
  return health_;
}

void MockPlant::Deliver(std::uint64_t step) {
  msg::JointState js;
  std::function<void(const msg::JointState&)> on_joints;
  {
    std::lock_guard lock(mutex_);
    if (!active_ || silent_) return;
    js.finger_id = id_;
    js.step = step;
    js.torque = last_.torque;
    js.endpoint = endpoint_;
    on_joints = callbacks_.on_joints;
  }
  if (on_joints) on_joints(js);
}

void MockPlant::SetEndpoint(double x, double y) {
  std::lock_guard lock(mutex_);
  endpoint_ = {x, y};
}

void MockPlant::SetFault(const std::string& why) {
  Health h;
  h.ok = why.empty();
  h.status = why.empty() ? Status::kOk : Status::kFault;
  h.why = why;
  SetHealth(h);
}

void MockPlant::SetSilent(bool silent) {
  std::lock_guard lock(mutex_);
  silent_ = silent;
}

void MockPlant::SetMirrorWrites(bool mirror) {
  std::lock_guard lock(mutex_);
  mirror_ = mirror;
}

void MockPlant::FailWrites(int n) {
  std::lock_guard lock(mutex_);
  failing_writes_ = n;
}

int MockPlant::failing_writes() const {
  std::lock_guard lock(mutex_);
  return failing_writes_;
}

void MockPlant::SetHealth(const Health& h) {
  std::function<void(const Health&)> on_health;
  {
    std::lock_guard lock(mutex_);
    if (health_ == h) return;
    health_ = h;
    on_health = callbacks_.on_health;
  }
  if (on_health) on_health(h);
}

int MockPlant::writes() const {
  std::lock_guard lock(mutex_);
  return writes_;
}

msg::FingerActuation MockPlant::last_written() const {
  std::lock_guard lock(mutex_);
  return last_;
}

bool MockPlant::active() const {
  std::lock_guard lock(mutex_);
  return active_;
}

}  // namespace palm::plant
