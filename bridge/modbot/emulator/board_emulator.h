#pragma once

// The device side of palm's ModBot protocol on a pseudo-terminal: what palm_modbot_emulator runs.
// A board with two motors driving the ModBot linkage's joints 1 and 4, modelled as two
// independent rigid joints (rotor and link inertia, viscous damping, end stops). It answers
// identify, configure, torque commands (with a joint state each, or a stream at a rate), state
// requests and heartbeats; a watchdog zeroes torque when no valid command arrives within its
// timeout; torques are clipped to the configured limits; angles are quantised to the encoder
// resolution; every frame takes its wire time at the configured baud in both directions (a pty
// carries bytes at once, so the emulator delays processing and output by it). Fault injection:
// corrupted bytes, dropped frames, added latency, a stall, an unplug (the pty closes and comes
// back at the same symlink path), a raised fault flag.
//
// The seam for a motor outside the board (palm_modbot_world_emulator: palm_world's simulated
// finger): with EmulatorOptions::external_motor the board does not integrate its own model; its
// joint angles and velocities are the newest ones given to SetJointState, and the torques it
// applies are read with applied_torque() after each Poll(). With external_step_tag, each
// SetJointState with a tag also makes the configured board send that joint state at its next
// Poll() (the board streams at the external motor's rate), its command_seq being the tag (the
// world's step: palm's ModBotPlant takes a state's step from command_seq) instead of the echo.

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <deque>
#include <mutex>
#include <random>
#include <string>
#include <vector>

#include "palm/bridge/modbot_frame.h"
#include "palm/bridge/modbot_protocol.h"
#include "palm/bridge/serial_link.h"

namespace palm::bridge::modbot {

struct EmulatorOptions {
  std::string link;    // symlink to the pty's slave ("" = none)
  int baud = 1000000;  // modelled line rate [bit/s], one of SupportedBauds()
  IdentifyAnswer identity = DefaultIdentity();
  double rotor_inertia = 2e-4;        // [kg m^2] per joint (rotor through the gear, and the link)
  double damping = 5e-3;              // [N m s/rad] per joint
  double torque_constant = 0.5;       // [N m/A] at the joint (motor kt times gear ratio)
  std::uint16_t stream_rate_hz = 0;   // default streaming rate before any configure (0: answer)
  std::chrono::microseconds spin{0};  // busy-poll this close to an event instead of sleeping
  bool external_motor = false;        // joints from SetJointState, not from the motor model
  bool external_step_tag = false;     // external motor: a state per tagged sample, seq = tag

  // Fault injection (all off by default). Times [s] are from the emulator's start.
  double corrupt_fraction = 0;  // each byte the board sends is corrupted with this probability
  double drop_fraction = 0;     // each frame the board sends is dropped with this probability
  double latency_s = 0;         // added to every answer
  double stall_after_s = -1, stall_for_s = 0;    // stops reading and answering for a while
  double unplug_after_s = -1, unplug_for_s = 0;  // closes the pty; 0: never comes back
  double fault_after_s = -1, fault_for_s = 0;    // raises fault_flags; 0: stays raised
  std::uint16_t fault_flags = kFaultOverTemperature;
  std::uint64_t seed = 1;

  static IdentifyAnswer DefaultIdentity();
  /// @throws std::invalid_argument naming the option.
  void Validate() const;
};

struct EmulatorStats {
  std::uint64_t frames_in = 0, frames_out = 0, commands = 0, corrupted_frames = 0,
                dropped_frames = 0, refused_in = 0, watchdog_trips = 0;
};

class BoardEmulator {
 public:
  /// Opens the pty. @throws std::invalid_argument (options), std::runtime_error (pty).
  explicit BoardEmulator(EmulatorOptions options);
  ~BoardEmulator();
  BoardEmulator(const BoardEmulator&) = delete;
  BoardEmulator& operator=(const BoardEmulator&) = delete;
  /// What a host opens (the symlink, or the slave path).
  const std::string& path() const { return pty_.path(); }
  /// Runs until `stop` becomes true (Poll() in a loop).
  void Run(const std::atomic<bool>& stop);
  /// One pass of the board: reads what the host sent (waiting up to 1 ms, less when an event is
  /// due), handles it, sends what is due. The first call starts the board's clock.
  void Poll();
  /// External motor: the joints' newest angles [rad] and velocities [rad/s]. Thread-safe.
  void SetJointState(const std::array<double, kJoints>& angle,
                     const std::array<double, kJoints>& velocity, std::uint32_t tag = 0);
  /// The torques [N m] the board applies now (0 when disabled, watchdog-tripped or faulted).
  const std::array<double, kJoints>& applied_torque() const { return applied_; }
  /// The command_seq of the last valid torque command received.
  std::uint32_t last_command_seq() const { return last_command_seq_; }
  /// True while the pty is closed by --unplug-after.
  bool unplugged() const { return unplugged_; }
  const EmulatorStats& stats() const { return stats_; }
  const FrameStats& decoder_stats() const { return decoder_.stats(); }

 private:
  using Clock = std::chrono::steady_clock;
  struct Outgoing {
    Clock::time_point ready;  // when the board has it ready to send
    std::array<std::uint8_t, kMaxWireFrame> bytes;
    std::size_t size = 0;
  };
  struct Incoming {
    Clock::time_point at;  // when its last byte would have arrived on a real line
    MessageType type;
    std::uint16_t sequence;
    std::array<std::uint8_t, kMaxPayload> payload;
    std::size_t size;
  };

  double Seconds(Clock::time_point t) const;
  std::uint64_t BoardTimeUs(Clock::time_point t) const;
  void Handle(const Incoming& in, Clock::time_point now);
  void Integrate(Clock::time_point now);
  void CheckWatchdog(Clock::time_point now);
  void UpdateFaults(Clock::time_point now);
  JointState MakeState(Clock::time_point now) const;
  void Queue(std::size_t size, const std::array<std::uint8_t, kMaxWireFrame>& bytes,
             Clock::time_point ready);
  template <class M>
  void Answer(MessageType type, const M& m, std::uint16_t seq, Clock::time_point now);
  void Transmit(Clock::time_point now);
  Clock::time_point NextWake(Clock::time_point now) const;
  // The longest idle wait: 1 ms, 5 ms for a tagged external motor (its samples wake the wait).
  std::chrono::microseconds IdleCap() const {
    return std::chrono::microseconds(options_.external_step_tag ? 5000 : 1000);
  }

  EmulatorOptions options_;
  Pty pty_;
  FrameDecoder decoder_;
  std::mt19937_64 rng_;
  Clock::time_point start_;
  std::deque<Incoming> incoming_;
  std::deque<Outgoing> outgoing_;
  Clock::time_point line_free_;  // board -> host line busy until then
  Clock::time_point rx_free_;    // host -> board line busy until then

  // Board state.
  Configure config_;
  bool configured_ = false;
  std::uint32_t last_command_seq_ = 0;
  std::array<double, kJoints> commanded_{}, applied_{}, q_{}, qd_{};
  bool torque_limited_ = false, at_limit_ = false;
  Clock::time_point last_command_;
  bool watchdog_tripped_ = true;  // no command yet
  std::uint16_t faults_ = 0;
  Clock::time_point last_integrate_;
  Clock::time_point next_stream_;
  bool unplugged_ = false;
  std::uint16_t own_seq_ = 1;
  EmulatorStats stats_;
  bool started_ = false, unplug_done_ = false;
  std::array<std::uint8_t, 1024> read_buf_{};
  mutable std::mutex external_mutex_;  // guards external_q_, external_qd_
  std::array<double, kJoints> external_q_{}, external_qd_{};
  std::uint32_t external_tag_ = 0;
  bool external_new_ = false;
  int wake_fd_ = -1;  // eventfd: SetJointState wakes Poll()'s wait (external_step_tag)
};

}  // namespace palm::bridge::modbot
