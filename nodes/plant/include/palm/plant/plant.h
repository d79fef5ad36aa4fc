#pragma once

// The finger's plant seam: where a finger's joint states come from and its joint torques go to.
// palm_finger drives every plant through this one interface and cannot tell them apart:
// - the simulated world over DDS (nodes/apps/finger),
// - a ModBot board over palm's serial protocol (bridge/modbot, bridge/PROTOCOL.md),
// - two DYNAMIXEL X-series servos in current mode (bridge/dynamixel),
// - MockPlant below, for unit tests of the finger's supervision.
//
// Lifecycle (after ros2_control's hardware components): Configure() once, then Activate() and
// Deactivate() any number of times. Calls return a Status and never throw for a hardware problem;
// inside the cycle nothing allocates or blocks beyond the link's own bound.

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>

#include "palm/messages.h"

namespace palm::plant {

enum class Status : std::uint8_t {
  kOk = 0,
  kNotActive,     // called before Configure()/Activate() or after Deactivate()
  kTimeout,       // the hardware did not answer within its bound
  kFault,         // the hardware reports a fault (Health::why says which)
  kDisconnected,  // the link is gone (device unplugged); the plant tries to reopen it
  kRefused,       // the input was refused (non-finite or out of the hardware's range)
};
const char* ToString(Status s);

/// The plant's health as the finger reports it. `ok` false sends the finger to its safe state
/// (zero force, backing off) until the plant is healthy again.
struct Health {
  bool ok = true;
  Status status = Status::kOk;
  std::string why;  // e.g. "servo 2: overheating", "no joint state for 12 ms", "device gone"
  bool operator==(const Health&) const = default;
};

struct Callbacks {
  /// A new joint state of this finger, on the plant's own thread (or a DDS listener's).
  std::function<void(const msg::JointState&)> on_joints;
  /// The plant's health changed, on any thread.
  std::function<void(const Health&)> on_health;
};

class Plant {
 public:
  virtual ~Plant() = default;
  /// Opens the link and identifies the hardware. A hardware plant fills the descriptor fields
  /// the hardware knows (kind, link lengths, joint and torque limits); the others stay as the
  /// scenario made them. May block for a bounded time (not in the cycle).
  virtual Status Configure(msg::FingerDescriptor* descriptor) = 0;
  /// Starts delivering joint states and accepting Write().
  virtual Status Activate(Callbacks callbacks) = 0;
  /// Sends joint torques [N m] of joints 1 and 4; never blocks beyond the link's bound.
  virtual Status Write(const msg::FingerActuation& actuation) = 0;
  /// Zero torque, then stops delivering. Activate() may follow.
  virtual Status Deactivate() = 0;
  /// Health now; safe from any thread.
  virtual Health health() const = 0;
  virtual msg::FingerKind kind() const = 0;
  /// True when the plant's joint states say whether the finger touches the object (the simulated
  /// world does); false for hardware that cannot (a ModBot board, DYNAMIXEL servos): the finger
  /// then estimates its contact from the tracked object pose (hand::ContactEstimator).
  virtual bool senses_contact() const { return false; }
};

/// A plant for tests: every Write() is mirrored to a joint state at once (the torques applied,
/// positions and velocities as set by the test), on the caller's thread. Faults, disconnection and
/// silence are injected by the test.
class MockPlant final : public Plant {
 public:
  explicit MockPlant(std::uint32_t finger_id) : id_(finger_id) {}
  Status Configure(msg::FingerDescriptor* descriptor) override;
  Status Activate(Callbacks callbacks) override;
  Status Write(const msg::FingerActuation& actuation) override;
  Status Deactivate() override;
  Health health() const override;
  msg::FingerKind kind() const override { return msg::FingerKind::kSimulated; }
  bool senses_contact() const override { return senses_contact_; }
  /// As a hardware plant: its joint states carry no contact (set before the finger runs).
  void SetSensesContact(bool senses) { senses_contact_ = senses; }
  /// The endpoint [m, world frame] of the joint states Deliver() sends from now on.
  void SetEndpoint(double x, double y);

  /// Sends a joint state of step `step` now (as the world would), with the last torques written.
  void Deliver(std::uint64_t step);
  /// Injects a fault (`why` non-empty) or clears it (empty).
  void SetFault(const std::string& why);
  /// Stops mirroring writes (a board that stopped answering).
  void SetSilent(bool silent);
  /// Whether a write is mirrored to a joint state (default true); false: joint states come only
  /// from Deliver(), one per step as the test says (a test of the finger's phases step by step).
  void SetMirrorWrites(bool mirror);
  /// The next `n` writes fail with kTimeout (a link that timed out), taken by nothing.
  void FailWrites(int n);
  /// Writes of FailWrites(n) that have not failed yet.
  int failing_writes() const;
  int writes() const;
  msg::FingerActuation last_written() const;
  bool active() const;

 private:
  void SetHealth(const Health& h);
  const std::uint32_t id_;
  mutable std::mutex mutex_;
  Callbacks callbacks_;
  bool configured_ = false, active_ = false, silent_ = false, senses_contact_ = true,
       mirror_ = true;
  int failing_writes_ = 0;
  msg::Vec2 endpoint_{};
  Health health_;
  int writes_ = 0;
  msg::FingerActuation last_;
};

}  // namespace palm::plant
