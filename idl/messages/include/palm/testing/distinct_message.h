#pragma once
// For tests: a message with every field set to a value of its own (zeros and defaults would hide
// a mistake of field order or alignment in an encoder); `seed` shifts every value, and string
// lengths vary with it, so that the padding after a string varies too.

#include <string>
#include <type_traits>

#include "palm/messages.h"

namespace palm::msg::testing {

template <class M>
M Distinct(int seed) {
  M m;
  int i = seed;
  ForEachField(m, [&](const char*, auto& v) {
    using V = std::decay_t<decltype(v)>;
    ++i;
    if constexpr (std::is_enum_v<V>) {
      v = static_cast<V>(1);
    } else if constexpr (std::is_same_v<V, bool>) {
      v = (i % 2) == 1;
    } else if constexpr (std::is_floating_point_v<V>) {
      v = 0.25 * i - 3.0;
    } else if constexpr (std::is_arithmetic_v<V>) {
      v = static_cast<V>(i * 37 + 5);
    } else if constexpr (std::is_same_v<V, std::string>) {
      v = std::string(static_cast<std::size_t>(i % 7), 'h') + "ost";
    } else {
      for (auto& x : v) x = 0.5 * (++i);
    }
  });
  return m;
}

}  // namespace palm::msg::testing
