#pragma once

/// @file
/// The config of one DYNAMIXEL bus that carries several fingers: one port and baud, the timing
/// and supervision of the bus, and per finger its two servos and their mapping (the per-finger
/// fields of FingerConfig, finger.h). Every servo id is on the bus once.
///
///   dynamixel_bus:
///     port: /dev/ttyUSB0
///     baud: 3000000
///     fingers:
///       - {finger: 0, ids: [1, 2], model: XM430-W350, direction: [1, -1]}
///       - {finger: 1, ids: [3, 4], model: XM430-W350}

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "palm/bridge/dynamixel/finger.h"

namespace palm::bridge::dxl {

/// One finger of a bus: its id (the scenario's finger id) and its servos' FingerConfig fields
/// (ids, model, gear_ratio, zero_offset, direction, current_limit_a, torque_per_amp).
struct BusFinger {
  std::uint32_t finger_id = 0;
  FingerConfig servos;  ///< port, baud and the bus-wide fields are the bus's (BusConfig::Finger)
};

struct BusConfig {
  std::string port;                 ///< serial device (required)
  int baud = 1000000;               ///< bus rate [bit/s]; every servo must be set to it
  int return_delay_us = 0;          ///< Return Delay Time set on every servo, 0..508, even [us]
  int timeout_margin_us = 1000;     ///< answer wait beyond the wire time, 0..1e6 [us]
  int watchdog_ms = 100;            ///< Bus Watchdog of every servo, 20..2540, multiple of 20 [ms]
  int miss_limit = 3;               ///< missed or corrupt answers in a row before a finger is safe
  int watchdog_check_cycles = 100;  ///< cycles between sync reads of Bus Watchdog, 1..100000
  int period_us = 1000;             ///< the bus cycle's period, 100..100000 [us]
  std::vector<BusFinger> fingers;   ///< at least one

  /// The most servos palm drives on one bus (the sync packets' parameter bound, kMaxParams).
  static constexpr std::size_t kMaxServos = 64;

  /// @throws std::invalid_argument "field: reason" (a finger's as "fingers[i].field: reason"):
  ///         duplicate servo ids across fingers, duplicate finger ids, unknown models, a model
  ///         without current mode, values out of range, no fingers, too many servos.
  void Validate() const;
  /// Finger `i`'s full FingerConfig (its servos with the bus's port, baud and timing).
  FingerConfig Finger(std::size_t i) const;
  /// Every servo id of the bus, finger by finger (joint 1, joint 4).
  std::vector<std::uint8_t> ServoIds() const;
};

/// Reads a bus config (YAML through palm's strict reader; the file may hold it at its top or under
/// `dynamixel_bus:`). Unknown keys are refused.
/// @throws std::invalid_argument "FILE: key: reason".
BusConfig LoadBusConfig(const std::string& path);

}  // namespace palm::bridge::dxl
