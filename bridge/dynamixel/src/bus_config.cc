#include "palm/bridge/dynamixel/bus_config.h"

#include <yaml-cpp/yaml.h>

#include <map>
#include <stdexcept>
#include <string>

#include "config_yaml.h"
#include "palm/common/yaml_map.h"

namespace palm::bridge::dxl {
namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& reason) {
  throw std::invalid_argument(field + ": " + reason);
}

}  // namespace

FingerConfig BusConfig::Finger(std::size_t i) const {
  FingerConfig c = fingers.at(i).servos;
  c.port = port;
  c.baud = baud;
  c.return_delay_us = return_delay_us;
  c.timeout_margin_us = timeout_margin_us;
  c.watchdog_ms = watchdog_ms;
  c.miss_limit = miss_limit;
  c.watchdog_check_cycles = watchdog_check_cycles;
  return c;
}

std::vector<std::uint8_t> BusConfig::ServoIds() const {
  std::vector<std::uint8_t> ids;
  for (const BusFinger& f : fingers)
    ids.insert(ids.end(), f.servos.ids.begin(), f.servos.ids.end());
  return ids;
}

void BusConfig::Validate() const {
  if (port.empty()) Bad("port", "required (a serial device path)");
  if (period_us < 100 || period_us > 100000) Bad("period_us", "must be in 100..100000 [us]");
  if (fingers.empty()) Bad("fingers", "required: at least one finger");
  if (fingers.size() * 2 > kMaxServos) {
    Bad("fingers", std::to_string(fingers.size() * 2) + " servos; one bus takes at most " +
                       std::to_string(kMaxServos));
  }
  std::map<std::uint32_t, std::size_t> finger_at;
  std::map<std::uint8_t, std::size_t> servo_at;
  for (std::size_t i = 0; i < fingers.size(); ++i) {
    const std::string where = "fingers[" + std::to_string(i) + "]";
    const BusFinger& f = fingers[i];
    if (f.finger_id > 65535) Bad(where + ".finger", "must be 0..65535");
    if (const auto [it, fresh] = finger_at.emplace(f.finger_id, i); !fresh) {
      Bad(where + ".finger", "finger " + std::to_string(f.finger_id) + " is also fingers[" +
                                 std::to_string(it->second) + "]");
    }
    try {
      Finger(i).Validate();  // the bus-wide fields first, then the finger's own
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      const std::string field = what.substr(0, what.find(':'));
      const bool own = field == "ids" || field == "model" || field == "gear_ratio" ||
                       field == "zero_offset" || field == "direction" ||
                       field == "current_limit_a" || field == "torque_per_amp";
      throw std::invalid_argument(own ? where + "." + what : what);
    }
    for (std::uint8_t id : f.servos.ids) {
      if (const auto [it, fresh] = servo_at.emplace(id, i); !fresh) {
        Bad(where + ".ids", "servo " + std::to_string(id) + " is also on fingers[" +
                                std::to_string(it->second) + "] (every servo id once per bus)");
      }
    }
  }
}

BusConfig LoadBusConfig(const std::string& path) {
  YAML::Node root = detail::LoadConfigMapping(path);
  std::string top;
  if (root["dynamixel_bus"] && root.size() == 1) {
    root = root["dynamixel_bus"];
    top = "dynamixel_bus";
  }
  BusConfig c;
  core::YamlMap r(root, top, path);
  detail::ReadLink(r, &c);
  r.Get("period_us", &c.period_us, "wrong type");
  YAML::Node list;
  if (r.Find("fingers", &list)) {
    if (!list.IsSequence()) r.Fail("fingers", "must be a list of fingers");
    for (std::size_t i = 0; i < list.size(); ++i) {
      const std::string at = r.Path("fingers") + "[" + std::to_string(i) + "]";
      if (!list[i].IsMap()) throw std::invalid_argument(path + ": " + at + ": must be a mapping");
      core::YamlMap f(list[i], at, path);
      BusFinger bf;
      long long finger = -1;
      if (!f.Get("finger", &finger, "wrong type")) f.Fail("finger", "required (the finger id)");
      if (finger < 0 || finger > 65535) f.Fail("finger", "must be 0..65535");
      bf.finger_id = static_cast<std::uint32_t>(finger);
      if (!f.Has("ids")) f.Fail("ids", "required (servo of joint 1, servo of joint 4)");
      detail::ReadServos(f, &bf.servos);
      f.Finish();
      c.fingers.push_back(bf);
    }
  }
  r.Finish();
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    const std::string prefix = top.empty() ? "" : top + ".";
    throw std::invalid_argument(path + ": " + prefix + e.what());
  }
  return c;
}

}  // namespace palm::bridge::dxl
