// palm_modbot_world_emulator --id N: finger N's ModBot board (palm's protocol,
// bridge/PROTOCOL.md) on a pty, its motors being palm_world's simulated finger N. It sits between
// the world and `palm_finger --id N --plant modbot --port PTY`: its identify answer carries the
// scenario's linkage of finger N (lengths, extension, branch, joint ranges, torque limits); the
// joint states it sends are the world's JointState of finger N (quantised to the encoder); the
// torques the board applies (the commanded ones clipped to the configured limits, zero when the
// watchdog trips, a fault is raised or the board is not enabled) become finger N's
// FingerActuation to the world, with the step of the newest joint state. It announces no finger:
// palm_finger does. The board's semantics are BoardEmulator's (bridge/modbot/emulator), including
// the wire time at --baud and its fault injection.
//
// The world's clock: palm_finger configures the board to stream its state (ModBotPlant counts the
// streamed states as its steps). Here the board's stream is the world's: it sends one joint state
// for each of the world's JointStates of finger N, at the world's rate, so that the finger's cycle
// follows the world's steps as with the simulated plant (a real board streams on its own clock).
// The actuation it writes carries the newest world step (the world applies it as of that step).
//
// Prints "pty: PATH" on its first line of standard output once the pty is open (and again after a
// replug), "unplugged" when --unplug-after closes it.

#include <array>
#include <chrono>
#include <cstdio>
#include <numbers>
#include <string>

#include "board_emulator.h"
#include "palm/hand/scenario.h"
#include "palm/runtime/runtime.h"

namespace {

namespace modbot = palm::bridge::modbot;

// The board's identify answer for a finger of the scenario.
modbot::IdentifyAnswer IdentityOf(const palm::sim::LinkageParams& p, std::uint32_t id) {
  modbot::IdentifyAnswer a = modbot::EmulatorOptions::DefaultIdentity();
  a.board_id = id;
  a.link_lengths = {static_cast<float>(p.l1), static_cast<float>(p.l2), static_cast<float>(p.l3),
                    static_cast<float>(p.l4)};
  a.ground_length = static_cast<float>(p.ground_length);
  a.effector_offset = static_cast<float>(p.extension);
  a.assembly_branch = static_cast<std::int8_t>(p.assembly_branch);
  a.joint_min = {static_cast<float>(p.q1_min), static_cast<float>(p.q4_min)};
  a.joint_max = {static_cast<float>(p.q1_max), static_cast<float>(p.q4_max)};
  a.torque_max = {static_cast<float>(p.tau1_max), static_cast<float>(p.tau4_max)};
  return a;
}

int Run(int argc, char** argv) {
  palm::node::NodeOptions o;
  std::uint32_t id = 0;
  modbot::EmulatorOptions eo;
  double replug_after = -1;
  palm::node::Flags flags("palm_modbot_world_emulator",
                          "Finger N's ModBot board on a pty, its motors being palm_world's "
                          "simulated finger N.");
  flags.Add("--id", "N", "finger id, 0..65535 (the scenario's finger N)",
            [&](const std::string& v) {
              id = static_cast<std::uint32_t>(palm::node::ParseCount("--id", v, 0, 65535));
            });
  flags.Require("--id");
  flags.AddNodeOptions(&o);
  flags.Add("--baud", "B", "modelled line rate [bit/s], 57600..3000000 (default 1000000)",
            [&](const std::string& v) {
              eo.baud = static_cast<int>(palm::node::ParseCount("--baud", v, 57600, 3000000));
            });
  flags.Add("--link", "PATH", "symlink to the pty (kept at that path across a replug)",
            [&](const std::string& v) { eo.link = v; });
  flags.Add("--corrupt", "P", "corrupt each byte sent with probability P (one flipped bit)",
            [&](const std::string& v) {
              eo.corrupt_fraction = palm::node::ParseDoubleIn("--corrupt", v, 0, 1);
            });
  flags.Add("--drop", "P", "drop each frame sent with probability P", [&](const std::string& v) {
    eo.drop_fraction = palm::node::ParseDoubleIn("--drop", v, 0, 1);
  });
  flags.Add("--latency-ms", "MS", "added to every answer", [&](const std::string& v) {
    eo.latency_s = palm::node::ParseDoubleIn("--latency-ms", v, 0, 10000) / 1000.0;
  });
  flags.Add("--stall-after", "S", "stop reading and answering at S s from start",
            [&](const std::string& v) {
              eo.stall_after_s = palm::node::ParseDoubleIn("--stall-after", v, 0, 1e6);
            });
  flags.Add("--stall-for", "S", "... for S s", [&](const std::string& v) {
    eo.stall_for_s = palm::node::ParseDoubleIn("--stall-for", v, 0, 1e6);
  });
  flags.Add("--unplug-after", "S", "close the pty at S s from start", [&](const std::string& v) {
    eo.unplug_after_s = palm::node::ParseDoubleIn("--unplug-after", v, 0, 1e6);
  });
  flags.Add("--replug-after", "S", "open it again at S s from start (default: never)",
            [&](const std::string& v) {
              replug_after = palm::node::ParseDoubleIn("--replug-after", v, 0, 1e6);
            });
  flags.Add("--fault-after", "S", "raise the over-temperature fault at S s from start",
            [&](const std::string& v) {
              eo.fault_after_s = palm::node::ParseDoubleIn("--fault-after", v, 0, 1e6);
            });
  flags.Add("--fault-for", "S", "... for S s (default: stays raised)", [&](const std::string& v) {
    eo.fault_for_s = palm::node::ParseDoubleIn("--fault-for", v, 0, 1e6);
  });
  flags.Add("--seed", "N", "fault injection seed", [&](const std::string& v) {
    eo.seed = static_cast<std::uint64_t>(palm::node::ParseCount("--seed", v, 0, 1L << 62));
  });
  if (!flags.Parse(argc, argv)) return 0;
  if (replug_after >= 0) {
    if (eo.unplug_after_s < 0 || replug_after <= eo.unplug_after_s) {
      throw std::invalid_argument("--replug-after needs an earlier --unplug-after");
    }
    eo.unplug_for_s = replug_after - eo.unplug_after_s;
  }
  o.name = "palm_modbot_world_emulator_" + std::to_string(id);
  palm::node::SetLogName(o.name);
  palm::node::InstallStopHandlers();

  const palm::hand::Scenario scenario = palm::hand::LoadScenario(o.config);
  const palm::hand::FingerSpec* spec = scenario.Finger(id);
  if (spec == nullptr) {
    throw std::invalid_argument("--id " + std::to_string(id) + ": the scenario has no such finger");
  }
  eo.identity = IdentityOf(spec->linkage, id);
  eo.external_motor = true;
  eo.external_step_tag = true;
  modbot::BoardEmulator board(eo);  // opens the pty

  palm::node::Runtime rt(o, scenario.time_step);
  // Under rt.mutex(): the newest joint state's step.
  bool have_joints = false;
  std::uint64_t step = 0, joint_states = 0;
  auto actuation_writer = rt.Writer(palm::node::topic::kFingerActuation, /*deadline=*/true, id);
  // The world takes only the actuations of the incarnation holding the id: this board answers for
  // the finger process that announced finger `id` last.
  std::uint64_t incarnation = 0;  // under rt.mutex()
  auto claim_reader = rt.Reader(
      palm::node::topic::kFingerDescriptor,
      {.filter = [id](const palm::msg::FingerDescriptor& d) { return d.finger_id == id; },
       .on_sample = [&](const palm::msg::FingerDescriptor& d) { incarnation = d.incarnation; }},
      {.deadline = false, .finger = id});
  auto joint_reader = rt.Reader(
      palm::node::topic::kJointState,
      {.filter = [id](const palm::msg::JointState& js) { return js.finger_id == id; },
       .on_sample =
           [&](const palm::msg::JointState& js) {
             board.SetJointState({js.position[0], js.position[1]}, {js.velocity[0], js.velocity[1]},
                                 static_cast<std::uint32_t>(js.step));
             step = js.step;
             have_joints = true;
             ++joint_states;
           }},
      {.finger = id});  // finger N's partition: its joint states only

  std::printf("pty: %s\n", board.path().c_str());
  std::fflush(stdout);
  palm::node::Log("finger %u: ModBot board at %d baud on %s, domain %d", id, eo.baud,
                  board.path().c_str(), o.domain_id);

  std::uint64_t published = 0, commands_seen = 0;
  std::array<double, modbot::kJoints> published_torque{0, 0};
  bool any_published = false, was_unplugged = false;
  std::uint64_t trips_seen = 0;
  while (!rt.stopping()) {
    board.Poll();
    const auto cycle_start = rt.CycleStart();
    const std::array<double, modbot::kJoints> tau = board.applied_torque();
    const std::uint64_t commands = board.stats().commands;
    bool publish = false;
    palm::msg::FingerActuation a;
    std::uint64_t now_step = 0;
    {
      std::lock_guard lock(rt.mutex());
      now_step = step;
      // A new command, or an applied torque that changed on its own (watchdog, fault, unplug).
      const bool changed = !any_published || tau != published_torque;
      publish = have_joints && (commands != commands_seen || changed);
      a.finger_id = id;
      a.incarnation = incarnation;
      a.step = step;  // the newest world step (the board's command_seq is the finger's count)
    }
    if (board.unplugged() != was_unplugged) {
      was_unplugged = board.unplugged();
      palm::node::Log("finger %u: board %s", id, was_unplugged ? "unplugged" : "plugged in again");
    }
    if (board.stats().watchdog_trips != trips_seen) {
      trips_seen = board.stats().watchdog_trips;
      palm::node::Log("finger %u: watchdog tripped (%llu): torques zeroed", id,
                      static_cast<unsigned long long>(trips_seen));
    }
    if (publish) {
      a.torque = {tau[0], tau[1]};
      a.stamp_ns = palm::node::NowNs();
      (void)actuation_writer->Write(a);  // a failure is counted (write_failures)
      published_torque = tau;
      any_published = true;
      ++published;
      if (commands != commands_seen) rt.CycleDone(cycle_start);
      commands_seen = commands;
    }
    rt.Tick(now_step);
  }
  rt.Report(step);
  const auto& s = board.stats();
  palm::node::Log(
      "done: %llu frames in, %llu out, %llu commands, %llu refused (decoder %llu), %llu watchdog "
      "trips, %llu joint states in, %llu actuations out",
      static_cast<unsigned long long>(s.frames_in), static_cast<unsigned long long>(s.frames_out),
      static_cast<unsigned long long>(s.commands), static_cast<unsigned long long>(s.refused_in),
      static_cast<unsigned long long>(board.decoder_stats().refused()),
      static_cast<unsigned long long>(s.watchdog_trips),
      static_cast<unsigned long long>(joint_states), static_cast<unsigned long long>(published));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_modbot_world_emulator", [&] { return Run(argc, argv); });
}
