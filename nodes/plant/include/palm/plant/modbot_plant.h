#pragma once

// A finger's plant that is a ModBot board on a serial line (palm's protocol 1.0,
// bridge/PROTOCOL.md): the Plant seam over palm::bridge::modbot::ModBotLink.
//
// - Configure(): opens the port, identifies the board and fills the descriptor from its answer
//   (kind kModBot, link lengths l1..l4 and the ground link, effector offset, assembly branch, joint
//   ranges, torque limits: the linkage comes from the hardware), checks that the linkage closes
//   (sim::Linkage), and configures the board in torque mode with its watchdog, streaming its state
//   at `stream_rate_hz` (palm_finger: the scenario's control rate) or, with 0, answering each
//   command with a state.
// - Activate(): starts the plant's reader thread, which delivers a JointState for every state the
//   board sends (joint angles, velocities and applied torques; endpoint and endpoint velocity by
//   the linkage's forward kinematics and Jacobian) and reports health changes: a board fault, a
//   board silent beyond `silent_after`, a device gone (unplugged) -> ok = false with the reason;
//   back -> ok = true. While no command flows it sends heartbeats so that silence means silence.
// - Steps: streamed, each state the board sends is a step of its own (the plant's count of states
//   since Activate(), from 1): the finger's cycle is clocked by the board's stream, one cycle per
//   sample, whatever the commands do. In answer mode a state answering a command carries that
//   command's step (the board's command_seq is the low 32 bits of the actuation's step): the caller
//   clocks the cycle. (A finger acting on every state in answer mode would clock itself at the
//   round trip of its own chain, not at its control period.)
// - Write(): sends the torques at once (one frame, bounded by the link's write timeout).
// - Deactivate(): stops the thread, sends zero torque and puts the board in idle mode (waiting
//   at most identify_timeout for its acknowledgement).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>

#include "palm/bridge/modbot_link.h"
#include "palm/plant/plant.h"
#include "palm/sim/linkage.h"

namespace palm::plant {

struct ModBotPlantConfig {
  std::string port;    ///< device path (a USB adapter, or an emulator's pty symlink)
  int baud = 1000000;  ///< [bit/s], one of bridge::SupportedBauds()
  std::chrono::milliseconds identify_timeout{1000};  ///< bound of identify and configure, > 0
  std::chrono::microseconds watchdog{20000};         ///< the board's watchdog, 1 ms .. 10 s
  std::chrono::milliseconds silent_after{20};        ///< no frame this long: unhealthy, > 0
  std::chrono::milliseconds reopen_interval{20};     ///< retry period while unplugged, >= 0
  int stream_rate_hz = 200;  ///< [Hz] the board streams its state, 1..10000; 0: answer mode

  /// @throws std::invalid_argument naming the field.
  void Validate() const;
};

class ModBotPlant final : public Plant {
 public:
  /// @throws std::invalid_argument from ModBotPlantConfig::Validate().
  ModBotPlant(std::uint32_t finger_id, ModBotPlantConfig config);
  ~ModBotPlant() override;

  Status Configure(msg::FingerDescriptor* descriptor) override;
  Status Activate(Callbacks callbacks) override;
  Status Write(const msg::FingerActuation& actuation) override;
  Status Deactivate() override;
  Health health() const override;
  msg::FingerKind kind() const override { return msg::FingerKind::kModBot; }

  /// The board's identify answer (after a successful Configure()).
  std::optional<bridge::modbot::IdentifyAnswer> identity() const;
  /// Joint states delivered since Activate().
  std::uint64_t states() const { return states_.load(); }

 private:
  void Loop();
  void OnState(const bridge::modbot::JointState& s);
  void UpdateHealth();
  void SetHealth(const Health& h);

  const std::uint32_t id_;
  const ModBotPlantConfig config_;
  std::unique_ptr<bridge::modbot::ModBotLink> link_;
  std::unique_ptr<sim::Linkage> linkage_;
  bridge::modbot::Configure board_config_;
  // The finger's base pose in the hand frame (the descriptor's, given to Configure): joint states
  // carry the endpoint in the hand frame, as the simulated finger's do.
  double base_x_ = 0, base_y_ = 0, base_angle_ = 0;

  mutable std::mutex mutex_;  // everything below
  Callbacks callbacks_;
  Health health_{false, Status::kNotActive, "not configured"};
  std::optional<bridge::modbot::IdentifyAnswer> identity_;
  std::uint64_t last_step_ = 0;  // answer mode: the newest step written
  bool configured_ = false;
  std::atomic<bool> active_{false};
  std::atomic<bool> stop_{false};
  std::thread thread_;
  std::atomic<std::uint64_t> states_{0};
  std::chrono::steady_clock::time_point last_write_{};
};

}  // namespace palm::plant
