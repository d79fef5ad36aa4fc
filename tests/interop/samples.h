#pragma once

// Deterministic test samples for every palm message type, and an exact comparison: every field gets
// a value derived from (index, key, field position), doubles from raw 64-bit patterns (negative
// zero, subnormals, infinities and NaN payloads included), so two samples agree only when every bit
// of every field crossed the wire.

#include <array>
#include <bit>
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "palm/messages.h"

namespace palm::testing {

inline std::uint64_t Mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

class FieldFiller {
 public:
  explicit FieldFiller(std::uint64_t seed) : state_(seed) {}

  void operator()(const char*, double& v) {
    std::uint64_t bits = Next();
    switch (bits % 16) {  // special values now and then
      case 0:
        bits = 0x8000000000000000ull;
        break;  // -0.0
      case 1:
        bits = 0x0000000000000001ull;
        break;  // smallest subnormal
      case 2:
        bits = 0x7ff0000000000000ull;
        break;  // +inf
      case 3:
        bits = 0x7ff8000000000000ull | (bits >> 20);
        break;  // quiet NaN with payload
      default:
        break;
    }
    if ((bits & 0x7ff0000000000000ull) == 0x7ff0000000000000ull &&
        (bits & 0x000fffffffffffffull) != 0) {
      bits |= 0x0008000000000000ull;  // keep NaNs quiet: signalling ones may be altered by the CPU
    }
    v = std::bit_cast<double>(bits);
  }
  void operator()(const char*, bool& v) { v = Next() & 1; }
  void operator()(const char*, std::string& v) {
    const std::size_t n = Next() % (msg::kNameLength + 1);
    v.clear();
    for (std::size_t i = 0; i < n; ++i) v.push_back(static_cast<char>('!' + Next() % 94));
  }
  void operator()(const char*, msg::PlannerKind& v) {
    v = static_cast<msg::PlannerKind>(Next() % 2);
  }
  void operator()(const char*, msg::FingerKind& v) { v = static_cast<msg::FingerKind>(Next() % 2); }
  void operator()(const char*, msg::FingerMode& v) { v = static_cast<msg::FingerMode>(Next() % 7); }
  template <class T, std::size_t N>
  void operator()(const char* name, std::array<T, N>& a) {
    for (T& e : a) (*this)(name, e);
  }
  template <class T>
  requires std::is_integral_v<T>
  void operator()(const char*, T& v) { v = static_cast<T>(Next()); }

 private:
  std::uint64_t Next() { return state_ = Mix(state_); }
  std::uint64_t state_;
};

/// Sample number `index` of instance `key` (the key is ignored for unkeyed types).
template <class M>
M MakeSample(std::uint64_t index, std::uint32_t key) {
  M m;
  FieldFiller fill(Mix(index * 1000003ull + (msg::KeyTraits<M>::kKeyed ? key : 0)));
  msg::ForEachField(m, fill);
  m.step = index;
  if constexpr (msg::KeyTraits<M>::kKeyed) {
    auto& k = msg::KeyTraits<M>::Key(m);
    if constexpr (std::is_same_v<std::decay_t<decltype(k)>, std::string>) {
      k = "node-" + std::to_string(key);
    } else {
      k = key;
    }
  }
  return m;
}

/// The key of a sample as a number (for NodeDiagnostics, the digits after "node-").
template <class M>
std::uint32_t KeyNumber(const M& m) {
  if constexpr (!msg::KeyTraits<M>::kKeyed) {
    return 0;
  } else if constexpr (std::is_same_v<std::decay_t<decltype(msg::KeyTraits<M>::Key(m))>,
                                      std::string>) {
    const std::string& k = msg::KeyTraits<M>::Key(m);
    return k.rfind("node-", 0) == 0 ? static_cast<std::uint32_t>(std::stoul(k.substr(5))) : 0;
  } else {
    return msg::KeyTraits<M>::Key(m);
  }
}

/// The name of the first field whose bits differ, or "" when the samples are identical.
template <class M>
std::string FirstDifference(const M& a, const M& b) {
  std::string bytes_a, bytes_b, differs;
  auto append = [](std::string& out, const auto& v) {
    using V = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<V, std::string>) {
      out += v;
      out.push_back('\0');
    } else {
      char raw[sizeof(V)];
      std::memcpy(raw, &v, sizeof(V));
      out.append(raw, sizeof(V));
    }
  };
  std::vector<std::pair<const char*, std::string>> fa, fb;
  msg::ForEachField(a, [&](const char* name, const auto& v) {
    std::string s;
    append(s, v);
    fa.emplace_back(name, s);
  });
  msg::ForEachField(b, [&](const char* name, const auto& v) {
    std::string s;
    append(s, v);
    fb.emplace_back(name, s);
  });
  for (std::size_t i = 0; i < fa.size(); ++i) {
    if (fa[i].second != fb[i].second) return fa[i].first;
  }
  return "";
}

}  // namespace palm::testing
