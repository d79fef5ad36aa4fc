#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>

#include "palm/bridge/dynamixel/finger.h"
#include "palm/common/config_file.h"
#include "palm/common/yaml_map.h"

namespace palm::bridge::dxl {
namespace {

// The finger's file: a flat mapping (core::YamlMap) of scalars and joint pairs.
class Reader : public core::YamlMap {
 public:
  Reader(const YAML::Node& root, const std::string& file) : core::YamlMap(root, "", file) {}

  template <typename T>
  void Scalar(const char* key, T* out) {
    Get(key, out, "wrong type");
  }
  template <typename T, typename U>
  void Pair(const char* key, std::array<U, 2>* out) {
    YAML::Node n;
    if (!Find(key, &n)) return;
    if (!n.IsSequence() || n.size() != 2)
      Fail(key, "must be a list of 2 values (joint 1, joint 2)");
    for (std::size_t j = 0; j < 2; ++j) (*out)[j] = static_cast<U>(As<T>(key, n[j], "wrong type"));
  }
};

}  // namespace

FingerConfig LoadFingerConfig(const std::string& path) {
  // Size-limited and without blocking: a device or FIFO given as the file is refused unread.
  const std::string text = core::ReadConfigFile(path);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  if (!root.IsMap()) throw std::invalid_argument(path + ": must be a mapping");
  // A file may hold the finger at its top or under `dynamixel:`.
  if (root["dynamixel"] && root.size() == 1) root = root["dynamixel"];
  FingerConfig c;
  Reader r(root, path);
  r.Scalar("port", &c.port);
  r.Scalar("baud", &c.baud);
  std::array<int, 2> ids{c.ids[0], c.ids[1]};
  r.Pair<int>("ids", &ids);
  for (int j = 0; j < 2; ++j) {
    if (ids[j] < 0 || ids[j] > kMaxDeviceId) r.Fail("ids", "each id must be 0..252");
    c.ids[j] = static_cast<std::uint8_t>(ids[j]);
  }
  r.Scalar("model", &c.model);
  r.Scalar("gear_ratio", &c.gear_ratio);
  r.Pair<double>("zero_offset", &c.zero_offset);
  r.Pair<int>("direction", &c.direction);
  r.Scalar("current_limit_a", &c.current_limit_a);
  r.Scalar("torque_per_amp", &c.torque_per_amp);
  r.Scalar("return_delay_us", &c.return_delay_us);
  r.Scalar("timeout_margin_us", &c.timeout_margin_us);
  r.Scalar("watchdog_ms", &c.watchdog_ms);
  r.Scalar("miss_limit", &c.miss_limit);
  r.Scalar("watchdog_check_cycles", &c.watchdog_check_cycles);
  r.Finish();
  try {
    c.Validate();
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  return c;
}

}  // namespace palm::bridge::dxl
