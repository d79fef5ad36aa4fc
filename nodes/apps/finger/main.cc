// palm_finger --id N: one finger, one process, one DDS participant. Its plant is the simulated
// world's finger (default), a ModBot board on a serial port, two DYNAMIXEL servos, or a finger of a
// DYNAMIXEL bus of several fingers (--plant dynamixel-bus --bus-config FILE: opened once, each
// finger of the process gets that bus's plant of its id).
// palm_finger --id 0,1,2,3 or --fingers FILE: a finger host, one process running several fingers,
// each its own DDS participant (nodes::FingerHost); with --fingers, SIGHUP re-reads the file.
#include <algorithm>
#include <cmath>

#include "palm/common/config_file.h"
#include "palm/nodes/finger_host.h"
#include "palm/nodes/finger_node.h"
#include "palm/plant/dynamixel_bus.h"
#include "palm/plant/dynamixel_plant.h"
#include "palm/plant/modbot_plant.h"

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_finger", [&] {
    palm::nodes::FingerOptions o;
    std::string plant = "simulated", plant_config, bus_config;
    palm::plant::ModBotPlantConfig modbot;
    std::vector<std::uint32_t> ids;
    std::string fingers_file, host_name;
    palm::node::Flags flags(
        "palm_finger",
        "One finger: endpoint force to joint torques (bounded Newton, PD), one "
        "DDS participant; or a finger host of several, each its own participant.");
    flags.Add("--id", "N[,N...]",
              "finger id, 0..65535 (the scenario's finger N); several: a finger host running "
              "each of them as its own DDS participant",
              [&](const std::string& v) { ids = palm::nodes::ParseFingerIds("--id", v); });
    flags.Add("--fingers", "FILE",
              "a finger host whose fingers are listed in FILE (YAML: fingers: [0, 1, 2]); SIGHUP "
              "re-reads it: fingers added join, fingers removed leave, the others run on",
              [&](const std::string& v) {
                palm::core::CheckConfigFile(v);
                fingers_file = v;
              });
    flags.Add(
        "--host-name", "NAME",
        "a finger host's name: its log lines carry palm_NAME (default: finger_host_<first id>)",
        [&](const std::string& v) {
          if (v.empty() || v.size() > 40) {
            throw std::invalid_argument("--host-name: expected 1..40 characters");
          }
          host_name = v;
        });
    flags.AddNodeOptions(&o.node);
    flags.Add("--safe-after", "N",
              "missed command deadlines in a row before the commands count as lost (then the "
              "finger holds, then releases), 1..100 (default 3)",
              [&](const std::string& v) {
                o.safe_after =
                    static_cast<std::uint32_t>(palm::node::ParseCount("--safe-after", v, 1, 100));
              });
    auto seconds = [](const char* flag, const std::string& v, double max) {
      const double s = palm::core::ParseDouble(flag, v);
      if (!(s >= 0.0 && s <= max)) {
        throw std::invalid_argument(std::string(flag) + ": expected seconds in [0, " +
                                    std::to_string(static_cast<int>(max)) + "], got " + v);
      }
      return s;
    };
    flags.Add("--hold-time", "S",
              "commands lost: hold the last contact force and position this long, 0..60 s "
              "(default 2)",
              [&](const std::string& v) { o.hold_time_s = seconds("--hold-time", v, 60.0); });
    flags.Add("--release-time", "S",
              "then ramp the held force down to zero over this long, 0..60 s (default 1)",
              [&](const std::string& v) { o.release_time_s = seconds("--release-time", v, 60.0); });
    flags.Add("--plant", "simulated|modbot|dynamixel|dynamixel-bus",
              "the finger's plant: palm_world's simulated finger (default), a ModBot board "
              "(--port, --baud), two DYNAMIXEL servos (--plant-config) or, for one finger or a "
              "finger host, the fingers' servos on one DYNAMIXEL bus (--bus-config)",
              [&](const std::string& v) {
                if (v != "simulated" && v != "modbot" && v != "dynamixel" && v != "dynamixel-bus") {
                  throw std::invalid_argument(
                      "--plant: expected simulated, modbot, dynamixel or dynamixel-bus");
                }
                plant = v;
              });
    flags.Add("--port", "PATH", "modbot: the board's serial device (or an emulator's pty)",
              [&](const std::string& v) { modbot.port = v; });
    flags.Add("--baud", "N", "modbot: baud rate (default 1000000)", [&](const std::string& v) {
      modbot.baud = static_cast<int>(palm::node::ParseCount("--baud", v, 9600, 3000000));
    });
    auto millis = [](const char* flag, const std::string& v, long min, long max) {
      return std::chrono::milliseconds(palm::node::ParseCount(flag, v, min, max));
    };
    flags.Add(
        "--board-watchdog", "MS",
        "modbot: the board zeroes its torques when no command came for this long, "
        "1..10000 ms (default 20)",
        [&](const std::string& v) { modbot.watchdog = millis("--board-watchdog", v, 1, 10000); });
    flags.Add("--board-silent-after", "MS",
              "modbot: no frame from the board for this long makes the finger go safe, "
              "1..10000 ms (default 20)",
              [&](const std::string& v) {
                modbot.silent_after = millis("--board-silent-after", v, 1, 10000);
              });
    int board_rate = -1;  // the scenario's control rate unless given
    flags.Add("--board-rate", "HZ",
              "modbot: the board streams its state at this rate, each state one cycle of the "
              "finger, 1..10000 Hz (default: the scenario's control rate, 1/time_step)",
              [&](const std::string& v) {
                board_rate = static_cast<int>(palm::node::ParseCount("--board-rate", v, 1, 10000));
              });
    auto metres = [](const char* flag, const std::string& v) {
      const double m = palm::core::ParseDouble(flag, v);
      if (!(m >= 0.0 && m <= 0.05)) {
        throw std::invalid_argument(std::string(flag) + ": expected metres in [0, 0.05], got " + v);
      }
      return m;
    };
    flags.Add(
        "--contact-enter-gap", "M",
        "hardware plants (contact estimated from palm/object/state): the finger touches "
        "when its sphere is this close to the object, 0..0.05 m (default 0.0005)",
        [&](const std::string& v) { o.contact.enter_gap = metres("--contact-enter-gap", v); });
    flags.Add(
        "--contact-leave-gap", "M",
        "and has let go beyond this gap, >= the enter gap, 0..0.05 m (default 0.0015)",
        [&](const std::string& v) { o.contact.leave_gap = metres("--contact-leave-gap", v); });
    flags.Add("--contact-max-normal-speed", "V",
              "and starts touching only while moving along the object's normal no faster than "
              "this, (0, 10] m/s (default 0.05)",
              [&](const std::string& v) {
                const double speed = palm::core::ParseDouble("--contact-max-normal-speed", v);
                if (!(speed > 0.0 && speed <= 10.0)) {
                  throw std::invalid_argument(
                      "--contact-max-normal-speed: expected m/s in (0, 10], got " + v);
                }
                o.contact.max_normal_speed = speed;
              });
    flags.Add("--plant-config", "FILE", "dynamixel: the finger's servo config (YAML)",
              [&](const std::string& v) {
                palm::core::CheckConfigFile(v);
                plant_config = v;
              });
    flags.Add("--bus-config", "FILE",
              "dynamixel-bus: the bus config (YAML: port, baud, fingers: their servos); every "
              "finger this process runs must be one of its fingers",
              [&](const std::string& v) {
                palm::core::CheckConfigFile(v);
                bus_config = v;
              });
    if (!flags.Parse(argc, argv)) return 0;
    o.contact.Validate();
    if (ids.empty() == fingers_file.empty()) {
      throw std::invalid_argument("expected either --id N[,N...] or --fingers FILE");
    }
    const bool host = ids.size() > 1 || !fingers_file.empty();
    if (host && plant != "simulated" && plant != "dynamixel-bus") {
      throw std::invalid_argument("--plant " + plant +
                                  " drives one finger on a port of its own: a finger host runs "
                                  "--plant simulated or --plant dynamixel-bus fingers");
    }
    if ((plant == "dynamixel-bus") != !bus_config.empty()) {
      throw std::invalid_argument(plant == "dynamixel-bus"
                                      ? "--plant dynamixel-bus needs --bus-config FILE"
                                      : "--bus-config is for --plant dynamixel-bus");
    }
    const std::string name =
        !host ? "palm_finger_" + std::to_string(ids.front())
              : "palm_" + (!host_name.empty()     ? host_name
                           : fingers_file.empty() ? "finger_host_" + std::to_string(ids.front())
                                                  : std::string("finger_host"));
    palm::node::SetLogName(name);
    palm::node::InstallStopHandlers();
    if (host) palm::node::InstallReloadHandler();  // before the fingers: a SIGHUP only re-reads
    const palm::hand::Scenario scenario = palm::hand::LoadScenario(o.node.config);
    // A bus of several fingers is opened once, before any finger starts; it stays open while the
    // process runs (each plant keeps it open too). Its fingers not run here stay torque off.
    std::shared_ptr<palm::plant::DynamixelBus> bus;
    std::vector<std::uint32_t> have;  // the bus's fingers
    auto not_on_bus = [&](const std::vector<std::uint32_t>& want) {
      std::vector<std::uint32_t> missing;
      for (std::uint32_t id : want) {
        if (std::find(have.begin(), have.end(), id) == have.end()) missing.push_back(id);
      }
      if (missing.empty()) return;
      auto join = [](const std::vector<std::uint32_t>& v) {
        std::string s;
        for (std::uint32_t id : v) s += (s.empty() ? "" : ",") + std::to_string(id);
        return s;
      };
      throw std::invalid_argument("finger(s) " + join(missing) + " not on the DYNAMIXEL bus of " +
                                  bus_config + " (its fingers: " + join(have) + ")");
    };
    if (plant == "dynamixel-bus") {
      palm::bridge::dxl::BusConfig config = palm::bridge::dxl::LoadBusConfig(bus_config);
      for (const auto& f : config.fingers) have.push_back(f.finger_id);
      // Refused before the port is opened: a finger of the list that the bus does not have.
      not_on_bus(!fingers_file.empty() ? palm::nodes::LoadFingerList(fingers_file) : ids);
      bus = palm::plant::DynamixelBus::Open(std::move(config));
    }
    // The plant seam: the plants of the fingers that join, by id (none: the simulated finger over
    // DDS). A ModBot board or a DYNAMIXEL servo pair is one finger's, on a port of its own; the
    // fingers of a DYNAMIXEL bus share its port (one plant of the bus per finger).
    const palm::nodes::PlantFactory plants = [&](const std::vector<std::uint32_t>& join) {
      std::map<std::uint32_t, std::unique_ptr<palm::plant::Plant>> out;
      for (std::uint32_t id : join) {
        if (plant == "modbot") {
          if (modbot.port.empty()) throw std::invalid_argument("--plant modbot needs --port PATH");
          palm::plant::ModBotPlantConfig board = modbot;
          board.stream_rate_hz =
              board_rate > 0
                  ? board_rate
                  : std::clamp(static_cast<int>(std::lround(1.0 / scenario.time_step)), 1, 10000);
          out[id] = std::make_unique<palm::plant::ModBotPlant>(id, board);
        } else if (plant == "dynamixel") {
          if (plant_config.empty()) {
            throw std::invalid_argument("--plant dynamixel needs --plant-config FILE");
          }
          out[id] = palm::plant::MakeDynamixelPlant(id, plant_config);
        } else if (plant == "dynamixel-bus") {
          not_on_bus({id});
          out[id] = bus->MakePlant(id);
          if (!out[id]) {
            throw std::invalid_argument("finger " + std::to_string(id) +
                                        " of the DYNAMIXEL bus of " + bus_config +
                                        " still has its plant (it has not left yet)");
          }
        }
      }
      return out;
    };
    if (host) {
      palm::nodes::FingerHostOptions h;
      h.finger = o;
      h.name = name;
      h.keep_running = !fingers_file.empty();
      auto list = [&] {
        return fingers_file.empty() ? ids : palm::nodes::LoadFingerList(fingers_file);
      };
      palm::nodes::FingerHost finger_host(h, scenario, list, plants, palm::node::TakeReloadRequest);
      return finger_host.Run();
    }
    o.id = ids.front();
    o.node.name = name;
    auto made = plants({o.id});
    palm::nodes::FingerNode finger(o, scenario, std::move(made[o.id]));
    return finger.Run();
  });
}
