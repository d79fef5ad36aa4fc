#pragma once

// Latest-sample holders: what a node keeps of each input stream between its cycles (after Drake's
// LcmSubscriber). They hold no lock of their own: a node keeps them under the one mutex its
// listeners and its loop share, so a predicate over several streams is evaluated atomically.

#include <cstdint>
#include <map>

namespace palm::core {

/// The newest sample of one stream, with whether it is new since the node last took it.
template <class T>
class Latest {
 public:
  /// Stores `v` as the newest sample and marks it fresh.
  void Put(const T& v) {
    value_ = v;
    has_ = fresh_ = true;
    ++received_;
  }
  /// Copies the newest sample into `out` and marks it taken; false (and `out` untouched) when
  /// nothing arrived since the last take.
  bool TakeFresh(T* out) {
    if (!fresh_) return false;
    *out = value_;
    fresh_ = false;
    return true;
  }
  /// Marks the newest sample taken without copying it.
  void MarkTaken() { fresh_ = false; }
  bool has() const { return has_; }
  bool fresh() const { return fresh_; }
  /// The newest sample (a default-constructed T before the first).
  const T& value() const { return value_; }
  std::uint64_t received() const { return received_; }

 private:
  T value_{};
  bool has_ = false, fresh_ = false;
  std::uint64_t received_ = 0;
};

/// A node's last answer to the input of one step: a repeated input (the world resending a step in
/// lockstep) is answered from here, unchanged, instead of being computed again.
template <class T>
class StepCache {
 public:
  /// True when the answer to `step` is held.
  bool Holds(std::uint64_t step) const { return has_ && value_.step == step; }
  void Put(const T& v) {
    value_ = v;
    has_ = true;
  }
  bool has() const { return has_; }
  const T& value() const { return value_; }
  T& mutable_value() { return value_; }

 private:
  T value_{};
  bool has_ = false;
};

}  // namespace palm::core
