#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

#include "config_yaml.h"
#include "palm/bridge/dynamixel/finger.h"
#include "palm/common/config_file.h"
#include "palm/common/yaml_map.h"

namespace palm::bridge::dxl {

YAML::Node detail::LoadConfigMapping(const std::string& path) {
  // Size-limited and without blocking: a device or FIFO given as the file is refused unread.
  const std::string text = core::ReadConfigFile(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument(path + ": must be a mapping");
  return root;
}

void detail::ReadServos(core::YamlMap& r, FingerConfig* c) {
  std::array<int, 2> ids{c->ids[0], c->ids[1]};
  ReadPair<int>(r, "ids", &ids);
  for (int j = 0; j < 2; ++j) {
    if (ids[j] < 0 || ids[j] > kMaxDeviceId) r.Fail("ids", "each id must be 0..252");
    c->ids[j] = static_cast<std::uint8_t>(ids[j]);
  }
  r.Get("model", &c->model, "wrong type");
  r.Get("gear_ratio", &c->gear_ratio, "wrong type");
  ReadPair<double>(r, "zero_offset", &c->zero_offset);
  ReadPair<int>(r, "direction", &c->direction);
  r.Get("current_limit_a", &c->current_limit_a, "wrong type");
  r.Get("torque_per_amp", &c->torque_per_amp, "wrong type");
}

FingerConfig LoadFingerConfig(const std::string& path) {
  YAML::Node root = detail::LoadConfigMapping(path);
  // A file may hold the finger at its top or under `dynamixel:`.
  if (root["dynamixel"] && root.size() == 1) root = root["dynamixel"];
  FingerConfig c;
  core::YamlMap r(root, "", path);
  detail::ReadLink(r, &c);
  detail::ReadServos(r, &c);
  r.Finish();
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  return c;
}

}  // namespace palm::bridge::dxl
