#pragma once

/// @file
/// Every finger of one DYNAMIXEL bus (bus_config.h) driven by one owner of the port, with no
/// thread of its own (nodes/plant's DynamixelBus runs it on one):
///
/// - Cycle(): one sync write of the Goal Current of every servo of every active finger and one
///   sync read of their Present Current, Velocity and Position (10 bytes at 126), sent in one
///   write to the link; each servo's answer is checked on its own, and a finger's health is its
///   two servos': a hardware error (the alert bit, then Hardware Error Status), a result error, a
///   servo without a valid answer (silent, or its packet refused as corrupt) `miss_limit` cycles
///   in a row, a bus watchdog expiry. One finger's fault leaves the others' health alone; they
///   stay in the cycle. A servo silent for `miss_limit` cycles is left out of the sync read (the
///   others' cycle does not wait for it) and pinged every 20 cycles; when it answers, its finger
///   needs a set-up again (NeedsSetup()).
/// - Set-up, identification and shutdown of a finger are jobs of single-servo transactions that
///   Step() runs one at a time between cycles, so that a finger joining or leaving the bus does
///   not stop the others. A transaction that times out is tried again on the next Step() (at least
///   3 attempts and for up to 300 ms) before the job fails.
///
/// The mapping between joints and servos is FingerConfig's (finger.h), per finger.

#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "palm/bridge/dynamixel/bus.h"
#include "palm/bridge/dynamixel/bus_config.h"
#include "palm/bridge/dynamixel/finger.h"

namespace palm::bridge::dxl {

struct HandBusStats {
  std::uint64_t cycles = 0;          ///< Cycle() calls with at least one active finger
  std::uint64_t sync_writes = 0;     ///< sync write packets of the cycle
  std::uint64_t sync_reads = 0;      ///< sync read packets of the cycle (feedback)
  std::uint64_t servos_last = 0;     ///< servos in the last cycle's sync write and sync read
  std::uint64_t watchdog_reads = 0;  ///< sync reads of Bus Watchdog (98)
  std::uint64_t steps = 0;           ///< set-up and shutdown transactions run by Step()
  std::uint64_t probes = 0;          ///< pings of silent servos
};

class HandBus {
 public:
  /// What a finger is doing. kIdle: not in the cycle (torque off, or never touched).
  enum class State : std::uint8_t { kIdle, kIdentifying, kSettingUp, kActive, kStopping };

  /// @throws std::invalid_argument from BusConfig::Validate().
  HandBus(BusConfig config, SerialLink link);
  ~HandBus();
  HandBus(const HandBus&) = delete;
  HandBus& operator=(const HandBus&) = delete;

  /// Each Start*() returns the job's ticket (1, 2, ... over the bus); a finger's jobs run in the
  /// order queued, and a job not started yet is replaced by a newer one of the same finger.
  ///
  /// Queues finger `f`'s identification: ping (model number), torque off, Hardware Error Status 0,
  /// Current Limit read (the finger's limit is the lower of it and the config's). Leaves it idle.
  std::uint64_t StartIdentify(std::size_t f);
  /// Queues finger `f`'s set-up (as DxlFinger::Setup: current mode, return delay, goal 0, torque
  /// on, read back, watchdog armed and read back); the finger joins the cycle when it succeeds.
  std::uint64_t StartSetup(std::size_t f);
  /// Takes finger `f` out of the cycle and queues its shutdown: goal current 0, torque off.
  std::uint64_t StartShutdown(std::size_t f);
  /// Runs the next transaction of the oldest pending job; false when no job is pending.
  bool Step();
  bool JobsPending() const;
  /// The ticket of finger `f`'s last finished job (0 before any), and whether it succeeded (if
  /// not, health() says why).
  std::uint64_t finished_job(std::size_t f) const { return fingers_[f].finished; }
  bool finished_ok(std::size_t f) const { return fingers_[f].finished_ok; }

  /// Joint torques [N m] of finger `f` (joint 1, joint 4) for the next cycles; non-finite: 0.
  void SetTorque(std::size_t f, const std::array<double, 2>& tau);
  /// One cycle of every active finger (nothing when none is active).
  void Cycle();

  State state(std::size_t f) const { return fingers_[f].state; }
  /// Finger `f`'s joint state of the last cycle (fresh per servo that answered).
  const FingerFeedback& feedback(std::size_t f) const { return fingers_[f].feedback; }
  FingerHealth health(std::size_t f) const { return fingers_[f].health; }
  /// True when finger `f`'s servos must be set up again to be driven: a bus watchdog expiry, or a
  /// servo answering again after `miss_limit` silent cycles (a servo that lost power comes back
  /// torque off). A hardware error is not among them: it needs a reboot of the servo.
  bool NeedsSetup(std::size_t f) const;
  /// Finger `f`'s effective current limit [counts] (after identification or set-up).
  int limit_counts(std::size_t f) const { return fingers_[f].limit_counts; }
  /// Joint torque [N m] -> Goal Current counts of finger `f`'s joint `j` (clipped at the limit).
  std::int16_t GoalCounts(std::size_t f, int j, double tau) const;
  /// Output-side torque limit of finger `f` [N m]: limit x torque per amp x gear ratio.
  double TorqueLimit(std::size_t f) const;

  std::size_t finger_count() const { return fingers_.size(); }
  const BusConfig& config() const { return config_; }
  const HandBusStats& stats() const { return stats_; }
  DxlBus& bus() { return *bus_; }
  /// The modelled wire time of one cycle of `servos` servos: sync write (10 + 4 + 3 n bytes), sync
  /// read (10 + 4 + n) and n answers of 21 bytes, plus n Return Delay Times.
  std::chrono::nanoseconds CycleWireTime(std::size_t servos) const;

 private:
  struct Op;
  struct Finger {
    FingerConfig config;
    const ModelInfo* model = nullptr;
    double torque_per_amp = 0;
    int limit_counts = 0;
    State state = State::kIdle;
    std::uint64_t finished = 0;
    bool finished_ok = false;
    std::array<std::int16_t, 2> goal{};
    FingerFeedback feedback;
    FingerHealth health{false, "not set up"};
    std::array<int, 2> missed_in_row{};
    std::array<std::uint8_t, 2> hw_error{};
    std::array<std::string, 2> result_error;
    std::array<bool, 2> watchdog_expired{};
    std::array<bool, 2> silent{};
    std::array<bool, 2> back{};
  };
  std::uint64_t Queue(std::size_t f, State state, State on_ok, std::vector<Op> ops);
  void Finish(bool ok, const std::string& why);
  void UpdateHealth(Finger& f);
  std::string Name(const Finger& f, int j) const;

  BusConfig config_;
  std::unique_ptr<SerialLink> link_;
  std::unique_ptr<DxlBus> bus_;
  std::vector<Finger> fingers_;
  // Pending jobs: finger index and its transactions; the front one runs.
  struct Job;
  std::vector<Job> jobs_;
  // The cycle's buffers, sized once for every servo of the bus (no allocation in Cycle()).
  std::vector<std::uint8_t> ids_, read_ids_, goals_, data_, wd_;
  std::vector<ServoReply> replies_;
  std::vector<std::pair<std::size_t, int>> slot_;  // finger, joint of each id in read_ids_
  int cycles_since_check_ = 0;
  int cycles_since_probe_ = 0;
  std::size_t probe_next_ = 0;
  std::uint64_t next_ticket_ = 1;
  HandBusStats stats_;
};

}  // namespace palm::bridge::dxl
