#pragma once

// A finger's plant made of two DYNAMIXEL X-series servos in current mode (bridge/dynamixel): the
// Plant seam over palm::bridge::dxl::DxlFinger.
//
// - Configure(): opens the bus, sets the servos up once (ping, model number, current mode, return
//   delay, watchdog) and shuts them down again (torque off), and fills the descriptor's kind
//   (DYNAMIXEL) and torque limits (current limit x torque per amp x gear ratio, or the scenario's
//   if lower); the linkage geometry stays the scenario's and gives each joint state its endpoint
//   (hand frame: the descriptor's base pose, as palm_world gives a simulated finger's).
// - Activate(): sets them up again (torque on, watchdog armed) and starts the plant's own thread,
//   which runs one cycle per `period` (one sync write of the newest torques, one sync read) and
//   delivers a JointState per cycle (position, velocity, torque of the two actuated joints; its
//   step is the plant's cycle count, 1, 2, ...: a hardware finger has no world step).
// - Write(): keeps the newest torques for the next cycle; never blocks on the bus.
// - Deactivate(): stops the thread, goal current 0, torque off.
// If this process dies, the servos' bus watchdog stops them (FingerConfig::watchdog_ms).

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "palm/bridge/dynamixel/finger.h"
#include "palm/plant/plant.h"

namespace palm::plant {

namespace detail {
class FingerGeometry;
}

class DynamixelPlant final : public Plant {
 public:
  /// @param link_baud  if set, the serial link is opened at this rate while the bus is timed at
  ///                   config.baud (an emulator's pty at a modelled 4 Mbaud); else at config.baud.
  /// @throws std::invalid_argument from FingerConfig::Validate() or a period outside 0.1..100 ms.
  DynamixelPlant(std::uint32_t finger_id, bridge::dxl::FingerConfig config,
                 std::chrono::microseconds period = std::chrono::microseconds(1000),
                 std::optional<int> link_baud = std::nullopt);
  ~DynamixelPlant() override;

  Status Configure(msg::FingerDescriptor* descriptor) override;
  Status Activate(Callbacks callbacks) override;
  Status Write(const msg::FingerActuation& actuation) override;
  Status Deactivate() override;
  Health health() const override;
  msg::FingerKind kind() const override { return msg::FingerKind::kDynamixel; }

  /// Cycles run and cycles with an answer missing, since Activate().
  std::uint64_t cycles() const { return cycles_.load(); }
  std::uint64_t missed_cycles() const { return missed_.load(); }
  /// Times the servos were set up again after they stopped on their own (watchdog, power loss).
  std::uint64_t setups_again() const { return setups_.load(); }

 private:
  void Loop();
  void SetHealth(const bridge::dxl::FingerHealth& h);

  const std::uint32_t id_;
  const bridge::dxl::FingerConfig config_;
  const std::chrono::microseconds period_;
  const std::optional<int> link_baud_;
  std::unique_ptr<bridge::dxl::DxlFinger> finger_;    // used by the loop thread while active
  std::unique_ptr<detail::FingerGeometry> geometry_;  // from the descriptor

  mutable std::mutex mutex_;  // everything below
  Callbacks callbacks_;
  Health health_{false, Status::kNotActive, "not configured"};
  msg::FingerActuation newest_;
  bool configured_ = false;
  std::atomic<bool> active_{false};
  std::thread thread_;
  std::atomic<std::uint64_t> cycles_{0}, missed_{0}, setups_{0};
  std::chrono::steady_clock::time_point last_setup_{};  // the loop's own
};

/// Reads the finger config file (bridge/dynamixel LoadFingerConfig) and makes the plant.
/// @throws std::invalid_argument "FILE: key: reason".
std::unique_ptr<Plant> MakeDynamixelPlant(std::uint32_t finger_id, const std::string& config_file);

}  // namespace palm::plant
