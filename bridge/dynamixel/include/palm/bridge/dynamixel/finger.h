#pragma once

/// @file
/// A planar finger whose two actuated joints (q1 and q4 of the ModBot-style linkage, sim/linkage.h,
/// angles in the finger's base frame) are driven by two DYNAMIXEL X-series servos in current mode:
/// set-up, one cycle (one sync write of both Goal Currents, one sync read of both servos' Present
/// Current, Velocity and Position), shutdown, and the finger's health. Joint index 0 is q1, index 1
/// is q4. Mapping between servo and joint:
///
///   joint angle   q   = zero_offset + direction * theta_servo / gear_ratio          [rad]
///   joint speed   dq  = direction * omega_servo / gear_ratio                        [rad/s]
///   joint torque  tau = direction * gear_ratio * torque_per_amp * current           [N m]
///
/// where theta_servo = Present Position * 2 pi / 4096, omega_servo = Present Velocity * 0.229
/// rev/min, current = counts * the model's current unit; `gear_ratio` is the external reduction
/// between servo horn and joint (servo turns per joint turn; 1 for a direct drive). Goal currents
/// are clipped at the current limit (the config's, at most the servo's Current Limit).

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "palm/bridge/dynamixel/bus.h"
#include "palm/bridge/dynamixel/control_table.h"
#include "palm/bridge/dynamixel/models.h"

namespace palm::bridge::dxl {

struct FingerConfig {
  std::string port;                         ///< serial device, e.g. /dev/ttyUSB0 (required)
  int baud = 1000000;                       ///< bus rate [bit/s]; the servos must be set to it
  std::array<std::uint8_t, 2> ids{1, 2};    ///< servo ids of joints 1 and 2, 0..252, distinct
  std::string model = "XM430-W350";         ///< both servos; see models.h
  double gear_ratio = 1.0;                  ///< servo turns per joint turn, 0.01..1000
  std::array<double, 2> zero_offset{0, 0};  ///< joint angle at servo position 0 [rad], |.| <= 2 pi
  std::array<int, 2> direction{1, 1};       ///< +1 or -1 per joint
  double current_limit_a = 0;               ///< goal current clip [A]; 0: the model's limit
  double torque_per_amp = 0;                ///< servo torque per current [N m/A]; 0: the model's
  int return_delay_us = 0;                  ///< Return Delay Time to set, 0..508, even [us]
  int timeout_margin_us = 1000;             ///< answer wait beyond the wire time, 0..1e6 [us]
  int watchdog_ms = 100;                    ///< Bus Watchdog, 20..2540, a multiple of 20 [ms]
  int miss_limit = 3;                       ///< missed answers in a row that make health not ok
  int watchdog_check_cycles = 100;  ///< cycles between reads of Bus Watchdog (98), 1..100000

  /// @throws std::invalid_argument "field: reason" for each value out of range.
  void Validate() const;
  const ModelInfo& model_info() const { return ModelNamed(model); }
};

/// Reads a finger config from a YAML file (keys as the struct's fields; `ids`, `zero_offset`,
/// `direction` are 2-element lists). Unknown keys are refused.
/// @throws std::invalid_argument "FILE: key: reason".
FingerConfig LoadFingerConfig(const std::string& path);

struct FingerHealth {
  bool ok = true;
  std::string why;  ///< empty when ok, e.g. "servo 2: overheating"
};

/// The joint state of one cycle.
struct FingerFeedback {
  std::array<double, 2> q{};    ///< joint angles [rad]
  std::array<double, 2> dq{};   ///< joint speeds [rad/s]
  std::array<double, 2> tau{};  ///< joint torques from Present Current [N m]
  std::array<bool, 2> fresh{};  ///< this servo answered this cycle
};

struct FingerStats {
  std::uint64_t cycles = 0;
  std::array<std::uint64_t, 2> misses{};  ///< cycles each servo did not answer
  std::uint64_t refused_inputs = 0;       ///< non-finite torques (sent as 0)
  std::uint64_t clipped = 0;              ///< goal currents clipped at the limit
};

class DxlFinger {
 public:
  /// Opens `config.port` at `config.baud`. @throws std::invalid_argument (config, or a baud the
  /// serial link does not support).
  explicit DxlFinger(FingerConfig config);
  /// Uses `link` (already made, e.g. a pty at any rate) while timing the bus at `config.baud`.
  DxlFinger(FingerConfig config, SerialLink link);
  ~DxlFinger();
  DxlFinger(const DxlFinger&) = delete;
  DxlFinger& operator=(const DxlFinger&) = delete;

  /// Finds both servos (ping, model number as configured), then: torque off, Bus Watchdog 0
  /// (clears a watchdog error), Return Delay Time, Operating Mode current, Goal Current 0, torque
  /// on, Bus Watchdog armed; reads back mode, torque and watchdog. Not in the cycle (bounded by a
  /// few timeouts per servo). On failure the health says why and the servos are left torque off.
  FingerHealth Setup();
  /// One cycle: sends `tau` [N m] of joints 1 and 2 as goal currents and reads the joint state.
  /// Returns the health after this cycle; `feedback` is filled for the servos that answered.
  FingerHealth Cycle(const std::array<double, 2>& tau, FingerFeedback* feedback);
  /// Goal Current 0 and torque off on both servos (best effort; says what did not answer).
  FingerHealth Shutdown();
  /// Reboots servo `joint` (0 or 1): clears a hardware error; Setup() must follow.
  TxStatus Reboot(int joint);

  FingerHealth health() const { return health_; }
  /// True when the servos need Setup() again to be driven: a Bus Watchdog expiry (they stopped on
  /// their own and refuse goals until it is cleared), or a servo answering again after a silence of
  /// `miss_limit` cycles (a servo that lost power comes back torque off, in its default mode); a
  /// hardware error is not among them: it needs a reboot (Reboot()), which is for the operator.
  bool NeedsSetup() const {
    return set_up_ && (watchdog_expired_[0] || watchdog_expired_[1] || back_[0] || back_[1]);
  }
  const FingerStats& stats() const { return stats_; }
  DxlBus& bus() { return *bus_; }
  const FingerConfig& config() const { return config_; }
  /// The modelled wire time of one cycle (sync write + sync read + both answers + return delays).
  std::chrono::nanoseconds CycleWireTime() const;
  /// Joint torque [N m] -> Goal Current counts (clipped at the limit; counts clipping in stats).
  std::int16_t GoalCounts(int joint, double tau);
  /// Effective current limit [counts].
  int limit_counts() const { return limit_counts_; }

 private:
  void UpdateHealth();
  std::string Name(int joint) const;

  FingerConfig config_;
  const ModelInfo& model_;
  double torque_per_amp_;
  std::unique_ptr<SerialLink> link_;
  std::unique_ptr<DxlBus> bus_;
  int limit_counts_ = 0;
  bool set_up_ = false;
  std::array<int, 2> missed_in_row_{};
  std::array<std::uint8_t, 2> hw_error_{};  // last Hardware Error Status read on an alert
  std::array<std::string, 2> result_error_{};
  std::array<bool, 2> watchdog_expired_{};
  std::array<bool, 2> silent_{};  // went `miss_limit` cycles without an answer since Setup()
  std::array<bool, 2> back_{};    // ... and answers again
  int cycles_since_check_ = 0;    // this cycle's result error, if any
  FingerHealth health_;
  FingerStats stats_;
};

}  // namespace palm::bridge::dxl
