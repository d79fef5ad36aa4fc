#pragma once

// The physical range of every field of palm's per-cycle topics, written once and checked by every
// node's listeners (node::Runtime): a sample with a value out of its range is refused and counted
// like a non-finite one. The bounds are a hand's, with an order of magnitude to spare: a command
// of 1e300 N or an object 1e300 m away is never applied. Finger descriptors have their own, richer
// validation (hand::ValidateDescriptor).

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "palm/messages.h"

namespace palm::core {

/// The bound of |value| for a field of this name (SI units); infinity for an unbounded one.
inline double FieldBound(const char* name) {
  struct Bound {
    const char* name;
    double max;
  };
  static constexpr Bound kBounds[] = {
      // An object the simulated world dropped falls freely (240 m in 7 s): its pose is bounded
      // loosely; what is refused is the absurd (1e300), not a lost object.
      {"x", 1e4},
      {"y", 1e4},
      {"target", 10.0},  // m
      {"position", 1e3},
      {"endpoint", 10.0},  // rad (joints) or m
      {"vx", 100.0},
      {"vy", 100.0},
      {"velocity", 1e3},             // m/s, rad/s
      {"endpoint_velocity", 100.0},  // m/s
      {"theta", 1e6},
      {"contact_angle", 1e6},  // rad (turns add up)
      {"omega", 1e3},
      {"ax", 1e4},
      {"ay", 1e4},     // rad/s, m/s^2
      {"alpha", 1e5},  // rad/s^2
      // A PD planner's wrench grows with the error of a lost object: bounded loosely too.
      {"fx", 1e6},
      {"fy", 1e6},
      {"mz", 1e5},  // N, N m
      {"force", 1e3},
      {"contact_force", 1e4},
      {"torque", 1e3},         // N, N, N m
      {"solve_time_s", 10.0},  // s
      {"limit_distance", 10.0},
      {"time_to_limit", 1e3},  // m, s
      {"speed_scale", 1.0},
      {"regrasp_time_s", 1e3},  // -, s
  };
  for (const Bound& b : kBounds) {
    if (std::strcmp(b.name, name) == 0) return b.max;
  }
  return std::numeric_limits<double>::infinity();
}

/// The first field of `m` outside its range (an enum outside its values too), or null.
template <class M>
const char* FirstOutOfRange(const M& m) {
  const char* bad = nullptr;
  msg::ForEachField(m, [&](const char* name, const auto& v) {
    if (bad != nullptr) return;
    using V = std::decay_t<decltype(v)>;
    if constexpr (std::is_floating_point_v<V>) {
      if (std::abs(v) > FieldBound(name)) bad = name;
    } else if constexpr (std::is_same_v<V, msg::Vec2> || std::is_same_v<V, msg::Array5> ||
                         std::is_same_v<V, msg::Array16>) {
      const double bound = FieldBound(name);
      for (double x : v) {
        if (std::abs(x) > bound) bad = name;
      }
    } else if constexpr (std::is_same_v<V, msg::FingerMode>) {
      if (static_cast<std::uint32_t>(v) > static_cast<std::uint32_t>(msg::FingerMode::kRelease)) {
        bad = name;
      }
    }
  });
  return bad;
}

}  // namespace palm::core
