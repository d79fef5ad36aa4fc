#pragma once

// A node's hot-standby role (--replica N): the StandbyGate of palm_policy with the node's
// clock, bounds and log lines. Without --replica the node is the only writer of its streams and
// writes every cycle, as before.

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>

#include "palm/policy/standby_policy.h"
#include "palm/runtime/runtime.h"

namespace palm::node {

class Standby {
 public:
  /// Warm-up cycles of a replica that starts or was stalled (lasting at least as many periods).
  static constexpr std::uint32_t kWarmCycles = 5;

  /// The stall bound is the per-cycle DEADLINE (after it the readers pass ownership on). Each
  /// warm-up after a stall is counted in the node's events ("standby_warm_ups").
  explicit Standby(Runtime& rt)
      : counters_(rt.counters()),
        replica_(rt.options().replica),
        gate_({.warm_cycles = kWarmCycles,
               .min_warm_s = kWarmCycles * rt.period(),
               .stall_s = rt.deadline(),
               .listen_s = 2 * rt.period()}) {}

  /// Listens to the node's own exclusive output stream `t` (whose reader gets the owner's samples)
  /// for another replica's samples: a cold replica that hears none writes without waiting for its
  /// warm-up. Call once, after construction (no-op without --replica).
  template <class M>
  void Watch(Runtime& rt, const Topic<M>& t) {
    if (!enabled()) return;
    watch_ = std::shared_ptr<void>(rt.Reader(
        t,
        {.filter = [this](const M& m) { return m.replica != static_cast<std::uint32_t>(replica_); },
         .on_valid =
             [this](const M&) {
               other_ns_ = std::chrono::steady_clock::now().time_since_epoch().count();
             }},
        {.deadline = false, .profile = topics::kMonitorProfile}));  // every finger's partition
  }

  bool enabled() const { return replica_ >= 0; }
  /// The replica's ownership strength (-1 without --replica).
  int replica() const { return replica_; }
  /// The longest idle wait of the node's loop: `wait_s`, shortened for a replica so that a wake-up
  /// gap longer than the stall bound means the loop itself was stalled.
  double IdleWait(double wait_s) const {
    return enabled() ? std::min(wait_s, gate_.max_idle_wait_s()) : wait_s;
  }
  /// The loop woke up (call once per iteration, before it waits for its inputs).
  void OnWake() {
    if (!enabled()) return;
    wake_ = std::chrono::steady_clock::now();
    if (const double gap = gate_.OnWake(wake_); gap > 0.0) {
      counters_.CountEvent("standby_warm_ups");
      Log("replica %d: loop stalled %.3f s: warming up (%u cycles) before writing again", replica_,
          gap, kWarmCycles);
    }
  }
  /// Whether the outputs of this iteration's cycle may be written now. The cycle's inputs count
  /// from the iteration's wake-up: a stall anywhere from there on (inputs that sat in a frozen
  /// process, samples queued in its sockets while it was frozen) makes the cycle stale.
  bool MayWrite() {
    if (!enabled()) return true;
    if (const auto ns = other_ns_.load(); ns != 0) {
      gate_.OnOtherReplica(core::TimePoint(core::Duration(ns)));
    }
    const auto d = gate_.OnCycle(wake_, std::chrono::steady_clock::now());
    if (d.alone && !alone_) {
      Log("replica %d: no other replica writes: writing while warming up", replica_);
    }
    alone_ = d.alone;
    if (d.stalled) {
      counters_.CountEvent("standby_warm_ups");
      Log("replica %d: a cycle stalled: not written, warming up (%u cycles)", replica_,
          kWarmCycles);
    }
    if (d.became_warm) Log("replica %d: warm, writing (strength %d)", replica_, replica_);
    return d.write;
  }
  std::uint64_t stalls() const { return gate_.stalls(); }

 private:
  Counters& counters_;
  int replica_;
  core::StandbyGate gate_;
  core::TimePoint wake_{};
  bool alone_ = false;
  std::atomic<std::int64_t> other_ns_{0};  // steady clock; written by the watch's listener
  std::shared_ptr<void> watch_;            // last: destroyed first
};

}  // namespace palm::node
