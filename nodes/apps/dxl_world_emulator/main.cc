// palm_dxl_world_emulator: DYNAMIXEL X-series servos on one pty whose motors are palm_world's
// simulated fingers, for `palm_finger --plant dynamixel` (one finger: --id N --plant-config FILE)
// or for a finger host on a bus of several fingers (--bus-config FILE: every finger of the bus,
// their servos daisy-chained on the one pty). It sits between the world and the fingers: the
// world's JointState of finger N becomes its servos' Present Position, Velocity and Current
// (through the config's mapping, servo_joint_map.h); the Goal Currents written to finger N's
// servos become finger N's FingerActuation to the world (joint torques, with the step of the
// newest joint state). It announces no finger: palm_finger does. The servos' bus watchdog is kept:
// when the finger process dies, the goal currents go to 0 and so do the torques sent to the world.
//
// A servo's fault (--fault ID:KIND:AT[:FOR], as palm_dxl_emulator's) starts at AT seconds of the
// hand's clock: the newest joint state's step times the scenario's time step, so a fault falls at
// the same point of a run however long the node set took to start.
//
// Prints "PTY <path>" on its first line of standard output once the pty is open.

#include <time.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <sstream>
#include <vector>

#include "palm/bridge/dynamixel/bus_config.h"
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

// One finger of the bus: its servos, its mapping and what was last sent to the world.
struct Coupled {
  std::uint32_t id = 0;
  std::array<std::uint8_t, 2> servo{};
  dxl::FingerConfig config;
  std::unique_ptr<palm::nodes::ServoJointMap> map;
  // Under rt.mutex(): the newest joint state's step, the incarnation holding the id.
  bool have_joints = false;
  std::uint64_t step = 0, joint_states = 0, incarnation = 0;
  std::uint64_t published_writes = 0, published = 0;
  std::array<double, 2> published_torque{0, 0};
  bool any_published = false;
};

// A coupled finger's DDS endpoints (made after, and gone before, the runtime).
struct Endpoints {
  std::unique_ptr<palm::transport::Writer<palm::msg::FingerActuation>> actuation;
  std::unique_ptr<palm::transport::Reader<palm::msg::FingerDescriptor>> claim;
  std::unique_ptr<palm::transport::Reader<palm::msg::JointState>> joints;
};

int Run(int argc, char** argv) {
  palm::node::NodeOptions o;
  std::optional<std::uint32_t> id;
  std::vector<std::uint8_t> ids;
  int baud = 0;
  std::string plant_config, bus_config, link;
  std::vector<dxl::ServoFault> faults;  // at_s on the hand's clock
  palm::node::Flags flags("palm_dxl_world_emulator",
                          "DYNAMIXEL servos on a pty, their motors being palm_world's simulated "
                          "fingers: finger N's two (--id N --plant-config FILE) or every finger "
                          "of a bus (--bus-config FILE).");
  flags.Add("--id", "N", "finger id, 0..65535 (the scenario's finger N), with --plant-config",
            [&](const std::string& v) {
              id = static_cast<std::uint32_t>(palm::node::ParseCount("--id", v, 0, 65535));
            });
  flags.AddNodeOptions(&o);
  flags.Add("--plant-config", "FILE",
            "the finger's servo config (YAML, as palm_finger --plant-config): mapping and model",
            [&](const std::string& v) {
              palm::core::CheckConfigFile(v);
              plant_config = v;
            });
  flags.Add("--bus-config", "FILE",
            "a bus config (YAML, deploy/dynamixel/bus_4f.yaml): every finger of it, each with its "
            "servos, mapping and model",
            [&](const std::string& v) {
              palm::core::CheckConfigFile(v);
              bus_config = v;
            });
  flags.Add("--ids", "A,B",
            "with --plant-config: servo ids of joints 1 and 4 (default: the config's)",
            [&](const std::string& v) { ids = ParseIds(v); });
  flags.Add("--baud", "B", "modelled line rate [bit/s] (default: the config's)",
            [&](const std::string& v) {
              baud = static_cast<int>(palm::node::ParseCount("--baud", v, 9600, 10000000));
            });
  flags.Add("--fault", "ID:KIND:AT[:FOR]",
            "a fault of servo ID at AT seconds of the hand's clock (the world's step times its "
            "time step): KIND overheat, overload, voltage (a hardware error until a reboot), "
            "power-off or corrupt (for FOR seconds; 0 or none: for good); may repeat",
            [&](const std::string& v) { faults.push_back(dxl::ParseServoFault("--fault", v)); });
  flags.Add("--link", "PATH", "also make PATH a symlink to the pty",
            [&](const std::string& v) { link = v; });
  if (!flags.Parse(argc, argv)) return 0;
  if (plant_config.empty() == bus_config.empty()) {
    throw std::invalid_argument("give --plant-config FILE with --id N, or --bus-config FILE");
  }
  if (!plant_config.empty() && !id) throw std::invalid_argument("--plant-config needs --id N");
  if (!bus_config.empty() && (id || !ids.empty())) {
    throw std::invalid_argument("--bus-config names its fingers and servos: no --id or --ids");
  }

  std::vector<Coupled> fingers;
  dxl::EmulatorOptions eo;
  eo.ids.clear();
  eo.external_motor = true;
  if (!plant_config.empty()) {
    Coupled c;
    c.id = *id;
    c.config = dxl::LoadFingerConfig(plant_config);
    if (!ids.empty()) c.config.ids = {ids[0], ids[1]};
    fingers.push_back(std::move(c));
    eo.baud = fingers[0].config.baud;
    o.name = "palm_dxl_world_emulator_" + std::to_string(*id);
  } else {
    const dxl::BusConfig bc = dxl::LoadBusConfig(bus_config);
    for (std::size_t i = 0; i < bc.fingers.size(); ++i) {
      Coupled c;
      c.id = bc.fingers[i].finger_id;
      c.config = bc.Finger(i);
      fingers.push_back(std::move(c));
    }
    eo.baud = bc.baud;
    o.name = "palm_dxl_world_emulator_bus" + std::to_string(fingers[0].id);
  }
  if (baud > 0) eo.baud = baud;
  eo.model = &fingers[0].config.model_info();
  for (Coupled& c : fingers) {
    c.servo = c.config.ids;
    c.map = std::make_unique<palm::nodes::ServoJointMap>(c.config);
    for (std::uint8_t s : c.servo) {
      eo.ids.push_back(s);
      if (&c.config.model_info() != eo.model) eo.model_of[s] = &c.config.model_info();
    }
  }
  for (const dxl::ServoFault& f : faults) {
    if (std::find(eo.ids.begin(), eo.ids.end(), f.id) == eo.ids.end()) {
      throw std::invalid_argument("--fault: servo " + std::to_string(f.id) + " is not on the bus");
    }
  }
  palm::node::SetLogName(o.name);
  palm::node::InstallStopHandlers();
  dxl::ServoBusEmulator bus(eo);

  const palm::hand::Scenario scenario = palm::hand::LoadScenario(o.config);
  palm::node::Runtime rt(o, scenario.time_step);
  std::vector<Endpoints> ends(fingers.size());
  for (std::size_t k = 0; k < fingers.size(); ++k) {
    Coupled& c = fingers[k];
    Endpoints& e = ends[k];
    const std::uint32_t fid = c.id;
    Coupled* cp = &c;
    e.actuation = rt.Writer(palm::node::topic::kFingerActuation, /*deadline=*/true, fid);
    // The world takes only the actuations of the incarnation holding the id: these servos answer
    // for the finger process that announced finger `id` last.
    e.claim = rt.Reader(
        palm::node::topic::kFingerDescriptor,
        {.filter = [fid](const palm::msg::FingerDescriptor& d) { return d.finger_id == fid; },
         .on_sample =
             [cp](const palm::msg::FingerDescriptor& d) { cp->incarnation = d.incarnation; }},
        {.deadline = false, .finger = fid});
    e.joints =
        rt.Reader(palm::node::topic::kJointState,
                  {.filter = [fid](const palm::msg::JointState& js) { return js.finger_id == fid; },
                   .on_sample =
                       [cp, &bus, &rt](const palm::msg::JointState& js) {
                         for (int j = 0; j < 2; ++j) {
                           const dxl::MotorState m =
                               cp->map->ToServo(j, js.position[j], js.velocity[j], js.torque[j]);
                           if (!bus.SetMotorState(cp->servo[j], m)) ++rt.counters().rejected;
                         }
                         cp->step = js.step;
                         cp->have_joints = true;
                         ++cp->joint_states;
                       }},
                  {.finger = fid});  // finger N's partition: its joint states only
  }

  palm::bridge::Pty pty(link);
  std::printf("PTY %s\n", pty.path().c_str());
  std::fflush(stdout);
  for (const Coupled& c : fingers) {
    palm::node::Log("finger %u: servos %u,%u (%s) at %d baud on %s, domain %d", c.id, c.servo[0],
                    c.servo[1], c.config.model.c_str(), eo.baud, pty.path().c_str(), o.domain_id);
  }

  const auto t0 = SteadyClock::now();
  auto seconds = [&] { return std::chrono::duration<double>(SteadyClock::now() - t0).count(); };
  std::vector<std::uint8_t> buf(4096);
  std::vector<dxl::EmulatorAnswer> answers;
  std::vector<palm::msg::FingerActuation> out(fingers.size());
  std::vector<bool> publish(fingers.size());
  while (!rt.stopping()) {
    const palm::bridge::ReadResult r =
        pty.Read(buf.data(), buf.size(), std::chrono::microseconds(1000));
    const auto cycle_start = rt.CycleStart();
    const double t = seconds();
    std::uint64_t now_step = 0;
    {
      std::lock_guard lock(rt.mutex());
      if (r.status == palm::bridge::IoStatus::kOk && r.count > 0) {
        bus.Receive({buf.data(), r.count}, t, &answers);
      } else {
        bus.Advance(t);
      }
      for (std::size_t k = 0; k < fingers.size(); ++k) {
        Coupled& c = fingers[k];
        now_step = std::max(now_step, c.step);
        // New goal currents, or a drive current that changed on its own (watchdog, shutdown).
        palm::msg::FingerActuation& a = out[k];
        a.finger_id = c.id;
        a.incarnation = c.incarnation;
        a.step = c.step;
        for (int j = 0; j < 2; ++j)
          a.torque[j] = c.map->ToJointTorque(j, bus.DriveCurrent(c.servo[j]));
        const bool changed = !c.any_published || a.torque[0] != c.published_torque[0] ||
                             a.torque[1] != c.published_torque[1];
        publish[k] = c.have_joints && (bus.goal_writes() != c.published_writes || changed);
        if (publish[k]) c.published_writes = bus.goal_writes();
      }
    }
    // A fault whose time on the hand's clock has come starts now on the emulator's.
    const double hand_s = static_cast<double>(now_step) * scenario.time_step;
    for (auto f = faults.begin(); f != faults.end();) {
      if (hand_s < f->at_s) {
        ++f;
        continue;
      }
      dxl::ServoFault now = *f;
      now.at_s = t;
      {
        std::lock_guard lock(rt.mutex());
        bus.AddFault(now);
      }
      palm::node::Log("%.3f s (hand %.3f s): servo %u's fault starts", t, hand_s, now.id);
      f = faults.erase(f);
    }
    for (const dxl::EmulatorAnswer& ans : answers) {
      // Hand the answer over when its last byte would be on a real line.
      SleepUntil(t0 + std::chrono::duration_cast<SteadyClock::duration>(
                          std::chrono::duration<double>(ans.ready_s)));
      pty.Write(ans.bytes, std::chrono::microseconds(100000));
    }
    const bool handled = !answers.empty();
    answers.clear();
    for (std::size_t k = 0; k < fingers.size(); ++k) {
      if (!publish[k]) continue;
      Coupled& c = fingers[k];
      out[k].stamp_ns = palm::node::NowNs();
      (void)ends[k].actuation->Write(out[k]);  // a failure is counted (write_failures)
      c.published_torque = {out[k].torque[0], out[k].torque[1]};
      c.any_published = true;
      ++c.published;
    }
    for (const std::string& ev : bus.TakeEvents()) palm::node::Log("%.3f s: %s", t, ev.c_str());
    if (handled) rt.CycleDone(cycle_start);
    rt.Tick(now_step);
  }
  std::uint64_t newest = 0;
  for (const Coupled& c : fingers) newest = std::max(newest, c.step);
  rt.Report(newest);
  for (const Coupled& c : fingers) {
    palm::node::Log("finger %u done: %llu joint states in, %llu actuations out", c.id,
                    static_cast<unsigned long long>(c.joint_states),
                    static_cast<unsigned long long>(c.published));
  }
  palm::node::Log(
      "done: %llu instructions (%llu sync writes, %llu sync reads), %llu refused packets",
      static_cast<unsigned long long>(bus.instructions()),
      static_cast<unsigned long long>(bus.sync_writes()),
      static_cast<unsigned long long>(bus.sync_reads()),
      static_cast<unsigned long long>(bus.decoder_stats().refused()));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_dxl_world_emulator", [&] { return Run(argc, argv); });
}
