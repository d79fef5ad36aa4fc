#pragma once

// What the DYNAMIXEL config files (a finger's, a bus's) share: the file read through palm's
// config-file check and parsed as a YAML mapping, a joint pair read through core::YamlMap, and the
// two groups of keys both files have: a finger's servos, and the link's timing.

#include <yaml-cpp/yaml.h>

#include <array>
#include <cstddef>
#include <string>

#include "palm/bridge/dynamixel/finger.h"
#include "palm/common/yaml_map.h"

namespace palm::bridge::dxl::detail {

/// The file's top-level mapping. @throws std::invalid_argument "FILE: reason" (not a regular file,
/// too large, not YAML, not a mapping).
YAML::Node LoadConfigMapping(const std::string& path);

/// `key` as a list of 2 values (joint 1, joint 4) of type T into `out`; left alone when absent.
template <typename T, typename U>
void ReadPair(core::YamlMap& r, const char* key, std::array<U, 2>* out) {
  YAML::Node n;
  if (!r.Find(key, &n)) return;
  if (!n.IsSequence() || n.size() != 2)
    r.Fail(key, "must be a list of 2 values (joint 1, joint 4)");
  for (std::size_t j = 0; j < 2; ++j) (*out)[j] = static_cast<U>(r.As<T>(key, n[j], "wrong type"));
}

/// A finger's servo keys into `c`: ids, model, gear_ratio, zero_offset, direction,
/// current_limit_a, torque_per_amp; each left at its value when absent.
void ReadServos(core::YamlMap& r, FingerConfig* c);

/// The link's keys into `c` (a FingerConfig or a BusConfig): port, baud and the timing of the
/// exchange; each left at its value when absent.
template <typename Config>
void ReadLink(core::YamlMap& r, Config* c) {
  r.Get("port", &c->port, "wrong type");
  r.Get("baud", &c->baud, "wrong type");
  r.Get("return_delay_us", &c->return_delay_us, "wrong type");
  r.Get("timeout_margin_us", &c->timeout_margin_us, "wrong type");
  r.Get("watchdog_ms", &c->watchdog_ms, "wrong type");
  r.Get("miss_limit", &c->miss_limit, "wrong type");
  r.Get("watchdog_check_cycles", &c->watchdog_check_cycles, "wrong type");
}

}  // namespace palm::bridge::dxl::detail
