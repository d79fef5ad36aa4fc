#pragma once

// Several fingers on one DYNAMIXEL bus (bridge/dynamixel/hand_bus.h): one owner of the serial
// port, one Plant per finger of the bus config, for a finger host that runs those fingers in one
// process.
//
// - The bus has one thread. Each cycle it sends one sync write of the Goal Current of every servo
//   of every active finger and one sync read of their Present Current, Velocity and Position, and
//   checks each servo's answer: a servo's fault (hardware error status, no answer or a corrupt one
//   for `miss_limit` cycles, a bus watchdog expiry) makes its finger's health not ok, and only its
//   finger's; the other fingers keep cycling.
// - Each finger's Plant is as plant.h describes: Configure() sets the finger's servos up once and
//   leaves them torque off; Activate() sets them up again (torque on, watchdog armed) and adds the
//   finger to the cycle; Write() stores the finger's newest torques for the bus's next cycle;
//   Deactivate() takes the finger out of the cycle (goal current 0, torque off); health() is the
//   finger's own. Set-up and shutdown run on the bus thread between cycles, so a finger joining
//   or leaving does not stop the others; Configure/Activate/Deactivate wait for it (bounded).
// - The bus thread delivers each finger's JointState (its own cycle count as the step) through
//   that finger's callbacks, and its health changes through on_health.
// - A finger whose servos stopped on their own (watchdog) or came back after a silence (power) is
//   set up again, at most twice a second; a hardware error stays until the servo is rebooted.

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "palm/bridge/dynamixel/bus_config.h"
#include "palm/plant/plant.h"

namespace palm::plant {

/// Counts of the bus (all fingers together) since it was opened.
struct DynamixelBusStats {
  std::uint64_t cycles = 0;          ///< cycles with at least one active finger
  std::uint64_t sync_writes = 0;     ///< sync write packets sent by the cycle
  std::uint64_t sync_reads = 0;      ///< sync read packets sent by the cycle
  std::uint64_t servos_last = 0;     ///< servos in the last cycle's sync write and sync read
  std::uint64_t watchdog_reads = 0;  ///< sync reads of Bus Watchdog (one per watchdog_check_cycles)
  std::uint64_t probes = 0;          ///< pings of servos left out of the sync read (silent)
  std::uint64_t setup_steps = 0;     ///< set-up and shutdown transactions between cycles
  std::uint64_t overruns = 0;        ///< cycles that took longer than the period
};

class DynamixelBus {
 public:
  /// Opens the bus config's serial port (at `link_baud` if given, else at the config's baud: a pty
  /// of an emulator that models a rate the link lacks) and starts the bus thread. No servo is
  /// touched before a finger's Configure().
  /// @throws std::invalid_argument from BusConfig::Validate() or a baud the link lacks,
  ///         std::runtime_error for a port that cannot be opened.
  static std::shared_ptr<DynamixelBus> Open(bridge::dxl::BusConfig config,
                                            std::optional<int> link_baud = std::nullopt);
  /// Reads the bus config file (bridge::dxl::LoadBusConfig) and opens it.
  /// @throws std::invalid_argument "FILE: key: reason".
  static std::shared_ptr<DynamixelBus> Open(const std::string& config_file,
                                            std::optional<int> link_baud = std::nullopt);
  virtual ~DynamixelBus() = default;

  /// The finger ids of the bus config, in its order.
  virtual std::vector<std::uint32_t> finger_ids() const = 0;
  /// The plant of finger `finger_id`; nullptr when the bus has no such finger or that finger's
  /// plant exists already (one plant per finger at a time; a destroyed plant's finger can be made
  /// again: a finger that leaves and rejoins a host). The plant keeps the bus open.
  virtual std::unique_ptr<Plant> MakePlant(std::uint32_t finger_id) = 0;
  virtual DynamixelBusStats stats() const = 0;
  virtual const bridge::dxl::BusConfig& config() const = 0;
};

/// Every finger of the bus config file, by finger id: what a finger host runs.
/// @throws std::invalid_argument as DynamixelBus::Open().
std::map<std::uint32_t, std::unique_ptr<Plant>> OpenDynamixelBus(
    const std::string& config_file, std::optional<int> link_baud = std::nullopt);

}  // namespace palm::plant
