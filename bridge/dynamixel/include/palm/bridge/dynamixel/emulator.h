#pragma once

/// @file
/// The device side of palm's DYNAMIXEL servo emulator: one or more X-series servos on one bus, as
/// a controller sees them through Protocol 2.0. No I/O and no clock of its own: bytes come in with
/// the time they arrived, answers go out with the time their last byte would be on a real line, and
/// Advance() moves the servos' time on. The executable `palm_dxl_emulator` puts it on a pty.
///
/// What is modelled (e-Manual, Protocol 2.0 and the X-series control table):
/// - the control table in memory (addresses 0..147), EEPROM items write-protected while Torque
///   Enable is 1 (Access Error), read-only and undefined addresses refused (Access Error), writes
///   that split an item (Data Length Error), out-of-range values (Data Range Error), Goal Current
///   beyond Current Limit (Data Limit Error); switching Operating Mode resets Goal Current to
///   Current Limit, as the e-Manual's note on Operating Mode says;
/// - ping, read, write, sync read, sync write, reboot (others: Instruction Error); broadcast
///   writes without status; Status Return Level (68);
/// - the bus watchdog: with Torque Enable 1 and Bus Watchdog 1..127, no instruction packet for
///   that many 20 ms stops the servo (Goal Current 0), sets Bus Watchdog to -1 and makes the goal
///   items read-only (Data Range Error) until Bus Watchdog is written 0;
/// - hardware errors: an injected fault sets Hardware Error Status; a bit in Shutdown (63) clears
///   Torque Enable; every status packet carries the alert bit while an error is set; only a reboot
///   clears it (and Torque Enable cannot be set to 1 before: Result Fail);
/// - an unplugged servo (never answers);
/// - faults of single servos in time windows (ServoFault): a hardware error, a power loss (no
///   instruction taken, no answer; back rebooted), corrupt answers (a wrong CRC);
/// - servos of different models on one bus (EmulatorOptions::model_of);
/// - the motor: output-shaft inertia and viscous damping, torque = model slope x current (ideal
///   current loop: Present Current = Goal Current while torque is on), speed clipped at the no-load
///   speed;
/// - the wire: an instruction's last byte arrives its wire time (10 bits per byte at the baud)
///   after the line is free; each answering servo then waits Return Delay Time (9) and sends its
///   status packet, in the order a sync read lists the ids (a silent servo's slot is skipped).
///
/// The motor can also come from outside (EmulatorOptions::external_motor, e.g. a simulated
/// world's joints): SetMotorState() then gives Present Position, Velocity and Current, the motor
/// model is not run, and DriveCurrent() says what current the servo drives (Goal Current while
/// torque is on, 0 otherwise: after a watchdog expiry or a shutdown too).

#include <array>
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "palm/bridge/dynamixel/control_table.h"
#include "palm/bridge/dynamixel/models.h"
#include "palm/bridge/dynamixel/protocol.h"

namespace palm::bridge::dxl {

/// A fault of one servo of the bus, at a time of the emulator's clock.
struct ServoFault {
  enum class Kind : std::uint8_t {
    kHardware,  ///< Hardware Error Status gets `bits` at `at_s` (stays until a reboot)
    kPowerOff,  ///< the servo loses power from `at_s` for `for_s` (0: for good): it takes no
                ///< instruction and answers none, and comes back rebooted (torque off)
    kCorrupt,  ///< from `at_s` for `for_s` (0: for good) its status packets go out with a wrong CRC
  };
  std::uint8_t id = 1;
  Kind kind = Kind::kHardware;
  double at_s = 0;
  double for_s = 0;
  std::uint8_t bits = hw::kOverheating;
};

/// A fault from its text `ID:KIND:AT[:FOR]` (e.g. "3:power-off:1.5:0.5"): servo ID, KIND overheat,
/// overload, voltage (a hardware error), power-off or corrupt, from AT seconds for FOR seconds (0
/// or none: for good). @throws std::invalid_argument naming `flag` for a malformed text.
ServoFault ParseServoFault(const std::string& flag, const std::string& text);

struct EmulatorOptions {
  std::vector<std::uint8_t> ids{1, 2};   ///< servo ids on the bus, each 0..252, distinct
  const ModelInfo* model = nullptr;      ///< nullptr: XM430-W350
  int baud = 1000000;                    ///< modelled line rate [bit/s], > 0
  double inertia = 0.012;                ///< output-shaft inertia (rotor x ratio^2 + gear) [kg m^2]
  double damping = 0.05;                 ///< output-shaft viscous damping [N m s/rad]
  std::vector<std::uint8_t> silent_ids;  ///< servos that do not answer (unplugged)...
  double silent_after_s = 0;             ///< ...from this time on [s] (0: never answer)
  double fault_after_s = -1;  ///< when the injected hardware error appears [s]; < 0 never
  std::uint8_t fault_bits = hw::kOverheating;  ///< Hardware Error Status bits it sets
  std::vector<std::uint8_t> fault_ids;         ///< servos that get it; empty: all
  bool external_motor = false;     ///< motor state from SetMotorState(), not the model above
  double deaf_after_s = -1;        ///< the bus is cut from this time on [s] (< 0 never): every
  double deaf_for_s = 0;           ///< packet is lost for this long, the servos' watchdogs run on
  std::vector<ServoFault> faults;  ///< faults of single servos (ids of `ids`)
  std::map<std::uint8_t, const ModelInfo*> model_of;  ///< servos of another model than `model`

  /// @throws std::invalid_argument for a bad id, duplicate ids, a model without current mode,
  ///         non-positive baud, inertia or negative damping, a fault or model of an unknown id or
  ///         at a negative time.
  void Validate() const;
};

/// A servo's output shaft as given from outside (EmulatorOptions::external_motor).
struct MotorState {
  double angle = 0;    ///< output-shaft angle [rad]
  double speed = 0;    ///< output-shaft speed [rad/s]
  double current = 0;  ///< motor current [A] (reported as Present Current)
};

/// One answer of the emulated bus: `bytes` complete on the line at time `ready_s`.
struct EmulatorAnswer {
  double ready_s = 0;
  std::vector<std::uint8_t> bytes;
};

class ServoBusEmulator {
 public:
  /// @throws std::invalid_argument from EmulatorOptions::Validate().
  explicit ServoBusEmulator(EmulatorOptions options);

  /// Takes bytes that arrived at time `t_s` [s] (any chunking) and appends the answers they call
  /// for to `answers`, in order, with the time each is complete on the line.
  void Receive(std::span<const std::uint8_t> bytes, double t_s,
               std::vector<EmulatorAnswer>* answers);
  /// Moves the servos' time to `t_s` [s] (motor model, watchdog, injected faults). Times that go
  /// backwards are ignored.
  void Advance(double t_s);

  /// With external_motor: the state of servo `id`'s shaft from now on (Present Position, Velocity,
  /// Current; the current is clipped at Current Limit, reported 0 while torque is off). Returns
  /// false if there is no such servo or a value is not finite (nothing changed).
  bool SetMotorState(std::uint8_t id, const MotorState& state);
  /// Adds a fault of a servo of the bus (its at_s on this emulator's clock, as Advance()'s).
  /// @throws std::invalid_argument as EmulatorOptions::Validate() for a bad fault.
  void AddFault(const ServoFault& fault);
  /// The current servo `id` drives [A]: Goal Current while torque is on and the servo has power,
  /// else 0 (0 if no such).
  double DriveCurrent(std::uint8_t id) const;
  /// Writes that set a Goal Current (write or sync write, accepted), since the start.
  std::uint64_t goal_writes() const { return goal_writes_; }

  /// The control-table bytes of servo `id` (for tests and the emulator's log); nullptr if no such.
  const std::array<std::uint8_t, addr::kEnd>* table(std::uint8_t id) const;
  /// Output-shaft angle [rad] and speed [rad/s] of servo `id` (0 if no such).
  double angle(std::uint8_t id) const;
  double speed(std::uint8_t id) const;
  /// Events since the last call, for the emulator's log: "servo 2: bus watchdog expired",
  /// "servo 2: hardware error overheating (torque off)", "servo 2: reboot".
  std::vector<std::string> TakeEvents();
  /// Instruction packets taken, refused bytes counted by the decoder.
  std::uint64_t instructions() const { return instructions_; }
  /// Sync write and sync read packets taken, and the most servos one of them addressed.
  std::uint64_t sync_writes() const { return sync_writes_; }
  std::uint64_t sync_reads() const { return sync_reads_; }
  std::size_t largest_sync_write() const { return largest_sync_write_; }
  std::size_t largest_sync_read() const { return largest_sync_read_; }
  const DecoderStats& decoder_stats() const { return decoder_.stats(); }

 private:
  struct Servo {
    std::array<std::uint8_t, addr::kEnd> mem{};
    double theta = 0, omega = 0;  // output shaft [rad], [rad/s]
    double amps = 0;              // external motor current [A]
    double last_instruction_s = 0;
    bool silent = false, unplugged = false, gets_fault = false, faulted = false;
    bool powered = true, corrupt = false;
    std::uint8_t start_id = 0;  // the id it was started with (faults name it)
    const ModelInfo* model = nullptr;
  };
  void ApplyFaults(Servo& s, double t_s);
  void Boot(Servo& s, std::uint8_t id);
  void Handle(const Packet& p, double t_end, std::vector<EmulatorAnswer>* answers);
  // Validates and applies a write; returns the result code.
  ResultCode Write(Servo& s, std::uint16_t address, std::span<const std::uint8_t> data);
  void Answer(Servo& s, std::uint8_t error, std::span<const std::uint8_t> params,
              std::vector<EmulatorAnswer>* answers);
  std::uint8_t ErrorFor(const Servo& s, ResultCode r) const;
  void UpdatePresent(Servo& s);
  double WireTime(std::size_t bytes) const;
  std::int32_t Value(const Servo& s, std::uint16_t address) const;
  void SetValue(Servo& s, std::uint16_t address, std::int32_t v);

  EmulatorOptions options_;
  const ModelInfo* model_;
  std::map<std::uint8_t, Servo> servos_;  // by the id the servo was started with
  PacketDecoder decoder_{PacketDecoder::Kind::kInstruction};
  Packet packet_;
  double now_s_ = 0;
  double line_free_s_ = 0;  // when the modelled line is next free
  std::uint64_t instructions_ = 0;
  std::uint64_t goal_writes_ = 0;
  std::uint64_t sync_writes_ = 0, sync_reads_ = 0;
  std::vector<bool> fault_fired_;  // per ServoFault of kind kHardware
  std::size_t largest_sync_write_ = 0, largest_sync_read_ = 0;
  std::vector<std::string> events_;
};

}  // namespace palm::bridge::dxl
