// palm_finger --id N: one finger, one process, one DDS participant. Its plant is the simulated
// world's finger (default), a ModBot board on a serial port, or two DYNAMIXEL servos.
#include "palm/core/config_file.h"
#include "palm/nodes/finger_node.h"
#include "palm/plant/dynamixel_plant.h"
#include "palm/plant/modbot_plant.h"

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_finger", [&] {
    palm::nodes::FingerOptions o;
    std::string plant = "simulated", plant_config;
    palm::plant::ModBotPlantConfig modbot;
    palm::node::Flags flags("palm_finger",
                            "One finger: endpoint force to joint torques (bounded Newton, PD), one "
                            "DDS participant.");
    flags.Add("--id", "N", "finger id, 0..65535 (the scenario's finger N)",
              [&](const std::string& v) {
                o.id = static_cast<std::uint32_t>(palm::node::ParseCount("--id", v, 0, 65535));
              });
    flags.Require("--id");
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
    flags.Add("--plant", "simulated|modbot|dynamixel",
              "the finger's plant: palm_world's simulated finger (default), a ModBot board "
              "(--port, --baud) or two DYNAMIXEL servos (--plant-config)",
              [&](const std::string& v) {
                if (v != "simulated" && v != "modbot" && v != "dynamixel") {
                  throw std::invalid_argument("--plant: expected simulated, modbot or dynamixel");
                }
                plant = v;
              });
    flags.Add("--port", "PATH", "modbot: the board's serial device (or an emulator's pty)",
              [&](const std::string& v) { modbot.port = v; });
    flags.Add("--baud", "N", "modbot: baud rate (default 1000000)", [&](const std::string& v) {
      modbot.baud = static_cast<int>(palm::node::ParseCount("--baud", v, 9600, 3000000));
    });
    flags.Add("--plant-config", "FILE", "dynamixel: the finger's servo config (YAML)",
              [&](const std::string& v) {
              palm::core::CheckConfigFile(v);
              plant_config = v;
            });
    if (!flags.Parse(argc, argv)) return 0;
    o.node.name = "palm_finger_" + std::to_string(o.id);
    palm::node::SetLogName(o.node.name);
    palm::node::InstallStopHandlers();
    std::unique_ptr<palm::plant::Plant> p;  // null: the simulated finger over DDS
    if (plant == "modbot") {
      if (modbot.port.empty()) throw std::invalid_argument("--plant modbot needs --port PATH");
      p = std::make_unique<palm::plant::ModBotPlant>(o.id, modbot);
    } else if (plant == "dynamixel") {
      if (plant_config.empty()) {
        throw std::invalid_argument("--plant dynamixel needs --plant-config FILE");
      }
      p = palm::plant::MakeDynamixelPlant(o.id, plant_config);
    }
    palm::nodes::FingerNode finger(o, palm::hand::LoadScenario(o.node.config), std::move(p));
    return finger.Run();
  });
}
