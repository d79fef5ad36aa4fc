// palm_dxl_world_emulator --id N: the two DYNAMIXEL X-series servos of finger N on a pty, driven by
// palm_world's simulated finger N. It sits between the world and `palm_finger --id N --plant
// dynamixel`: the world's JointState of finger N becomes the servos' Present Position, Velocity
// and Current (through the plant config's mapping, servo_joint_map.h); the Goal Currents the finger
// writes become finger N's FingerActuation to the world (joint torques, with the step of the newest
// joint state). It announces no finger: palm_finger does. The servos' bus watchdog is kept: when
// the finger process dies, the goal currents go to 0 and so do the torques sent to the world.
//
// Prints "PTY <path>" on its first line of standard output once the pty is open.

#include <time.h>

#include <array>
#include <chrono>
#include <cstdio>
#include <sstream>
#include <vector>

#include "palm/bridge/dynamixel/emulator.h"
#include "palm/bridge/serial_link.h"
#include "palm/common/config_file.h"
#include "palm/hand/scenario.h"
#include "palm/nodes/servo_joint_map.h"
#include "palm/runtime/runtime.h"

namespace {

namespace dxl = palm::bridge::dxl;
using SteadyClock = std::chrono::steady_clock;

std::vector<std::uint8_t> ParseIds(const std::string& s) {
  std::vector<std::uint8_t> ids;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    ids.push_back(static_cast<std::uint8_t>(palm::node::ParseCount("--ids", item, 0, 252)));
  }
  if (ids.size() != 2) throw std::invalid_argument("--ids: two servo ids (joint 1, joint 4)");
  return ids;
}

void SleepUntil(SteadyClock::time_point due) {
  const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(due.time_since_epoch());
  timespec ts{static_cast<time_t>(ns.count() / 1000000000),
              static_cast<long>(ns.count() % 1000000000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR &&
         !palm::node::StopRequested()) {
  }
}

int Run(int argc, char** argv) {
  palm::node::NodeOptions o;
  std::uint32_t id = 0;
  std::vector<std::uint8_t> ids;
  int baud = 0;
  std::string plant_config, link;
  palm::node::Flags flags("palm_dxl_world_emulator",
                          "The two DYNAMIXEL servos of finger N on a pty, their motors being "
                          "palm_world's simulated finger N.");
  flags.Add("--id", "N", "finger id, 0..65535 (the scenario's finger N)",
            [&](const std::string& v) {
              id = static_cast<std::uint32_t>(palm::node::ParseCount("--id", v, 0, 65535));
            });
  flags.Require("--id");
  flags.AddNodeOptions(&o);
  flags.Add("--plant-config", "FILE",
            "the finger's servo config (YAML, as palm_finger --plant-config): mapping and model",
            [&](const std::string& v) {
              palm::core::CheckConfigFile(v);
              plant_config = v;
            });
  flags.Require("--plant-config");
  flags.Add("--ids", "A,B", "servo ids of joints 1 and 4 (default: the config's)",
            [&](const std::string& v) { ids = ParseIds(v); });
  flags.Add("--baud", "B", "modelled line rate [bit/s] (default: the config's)",
            [&](const std::string& v) {
              baud = static_cast<int>(palm::node::ParseCount("--baud", v, 9600, 10000000));
            });
  flags.Add("--link", "PATH", "also make PATH a symlink to the pty",
            [&](const std::string& v) { link = v; });
  if (!flags.Parse(argc, argv)) return 0;
  o.name = "palm_dxl_world_emulator_" + std::to_string(id);
  palm::node::SetLogName(o.name);
  palm::node::InstallStopHandlers();

  const dxl::FingerConfig config = dxl::LoadFingerConfig(plant_config);
  const palm::nodes::ServoJointMap map(config);
  dxl::EmulatorOptions eo;
  eo.ids = ids.empty() ? std::vector<std::uint8_t>{config.ids[0], config.ids[1]} : ids;
  eo.model = &config.model_info();
  eo.baud = baud > 0 ? baud : config.baud;
  eo.external_motor = true;
  dxl::ServoBusEmulator bus(eo);

  const palm::hand::Scenario scenario = palm::hand::LoadScenario(o.config);
  palm::node::Runtime rt(o, scenario.time_step);
  // Under rt.mutex(): the servos and the newest joint state's step.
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
  auto joint_reader =
      rt.Reader(palm::node::topic::kJointState,
                {.filter = [id](const palm::msg::JointState& js) { return js.finger_id == id; },
                 .on_sample =
                     [&](const palm::msg::JointState& js) {
                       for (int j = 0; j < 2; ++j) {
                         const dxl::MotorState m =
                             map.ToServo(j, js.position[j], js.velocity[j], js.torque[j]);
                         if (!bus.SetMotorState(eo.ids[j], m)) ++rt.counters().rejected;
                       }
                       step = js.step;
                       have_joints = true;
                       ++joint_states;
                     }},
                {.finger = id});  // finger N's partition: its joint states only

  palm::bridge::Pty pty(link);
  std::printf("PTY %s\n", pty.path().c_str());
  std::fflush(stdout);
  palm::node::Log("finger %u: servos %u,%u (%s) at %d baud on %s, domain %d", id, eo.ids[0],
                  eo.ids[1], config.model.c_str(), eo.baud, pty.path().c_str(), o.domain_id);

  const auto t0 = SteadyClock::now();
  auto seconds = [&] { return std::chrono::duration<double>(SteadyClock::now() - t0).count(); };
  std::vector<std::uint8_t> buf(4096);
  std::vector<dxl::EmulatorAnswer> answers;
  std::uint64_t published_writes = 0, published = 0;
  std::array<double, 2> published_torque{0, 0};
  bool any_published = false;
  while (!rt.stopping()) {
    const palm::bridge::ReadResult r =
        pty.Read(buf.data(), buf.size(), std::chrono::microseconds(1000));
    const auto cycle_start = rt.CycleStart();
    const double t = seconds();
    bool publish = false;
    palm::msg::FingerActuation a;
    std::uint64_t now_step = 0;
    {
      std::lock_guard lock(rt.mutex());
      if (r.status == palm::bridge::IoStatus::kOk && r.count > 0) {
        bus.Receive({buf.data(), r.count}, t, &answers);
      } else {
        bus.Advance(t);
      }
      now_step = step;
      // New goal currents, or a drive current that changed on its own (watchdog, shutdown).
      a.finger_id = id;
      a.incarnation = incarnation;
      a.step = step;
      for (int j = 0; j < 2; ++j) a.torque[j] = map.ToJointTorque(j, bus.DriveCurrent(eo.ids[j]));
      const bool changed = !any_published || a.torque[0] != published_torque[0] ||
                           a.torque[1] != published_torque[1];
      publish = have_joints && (bus.goal_writes() != published_writes || changed);
      if (publish) published_writes = bus.goal_writes();
    }
    for (const dxl::EmulatorAnswer& ans : answers) {
      // Hand the answer over when its last byte would be on a real line.
      SleepUntil(t0 + std::chrono::duration_cast<SteadyClock::duration>(
                          std::chrono::duration<double>(ans.ready_s)));
      pty.Write(ans.bytes, std::chrono::microseconds(100000));
    }
    const bool handled = !answers.empty();
    answers.clear();
    if (publish) {
      a.stamp_ns = palm::node::NowNs();
      (void)actuation_writer->Write(a);  // a failure is counted (write_failures)
      published_torque = {a.torque[0], a.torque[1]};
      any_published = true;
      ++published;
    }
    for (const std::string& ev : bus.TakeEvents()) palm::node::Log("%.3f s: %s", t, ev.c_str());
    if (handled) rt.CycleDone(cycle_start);
    rt.Tick(now_step);
  }
  rt.Report(step);
  palm::node::Log(
      "done: %llu instructions, %llu refused packets, %llu joint states in, %llu actuations out",
      static_cast<unsigned long long>(bus.instructions()),
      static_cast<unsigned long long>(bus.decoder_stats().refused()),
      static_cast<unsigned long long>(joint_states), static_cast<unsigned long long>(published));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_dxl_world_emulator", [&] { return Run(argc, argv); });
}
