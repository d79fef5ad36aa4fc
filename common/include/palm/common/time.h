#pragma once

// Time as the node policies see it: every event carries the instant it happened on a monotonic
// clock the node injects (the steady clock in a node, a fake one in a test), so every policy runs
// the same under a unit test's fake clock as in a node.

#include <algorithm>
#include <atomic>
#include <chrono>

namespace palm::core {

using TimePoint = std::chrono::steady_clock::time_point;
using Duration = std::chrono::steady_clock::duration;

/// Seconds as a clock duration (rounded toward zero).
inline Duration Seconds(double s) {
  return std::chrono::duration_cast<Duration>(std::chrono::duration<double>(s));
}
inline double ToSeconds(Duration d) {
  return std::chrono::duration<double>(d).count();
}

/// How long a peer that just missed its per-cycle deadline is still waited for in realtime (4
/// periods, at least 10 ms, at most the deadline): after a stall of the whole node set (the world
/// waited out a deadline, or the host stalled) every peer misses its deadline at once and answers
/// within a cycle; a dead one is skipped after it. The world (its fingers' actuations) and the
/// coordinator (their states) use the same grace.
inline double StaleGraceSeconds(double period_s, double deadline_s) {
  return std::min(deadline_s, std::max(4 * period_s, 0.01));
}

/// The clock a node reads; tests use FakeClock.
class MonotonicClock {
 public:
  virtual ~MonotonicClock() = default;
  virtual TimePoint Now() const = 0;
};

class SteadyClock final : public MonotonicClock {
 public:
  TimePoint Now() const override { return std::chrono::steady_clock::now(); }
};

/// A clock that moves only when told to; safe to read on one thread while another advances it
/// (a node's loop under a unit test).
class FakeClock final : public MonotonicClock {
 public:
  TimePoint Now() const override { return TimePoint(Duration(now_.load())); }
  void Advance(Duration d) { now_ += d.count(); }
  void AdvanceSeconds(double s) { now_ += Seconds(s).count(); }

 private:
  std::atomic<Duration::rep> now_{
      std::chrono::duration_cast<Duration>(std::chrono::seconds(1000)).count()};
};

}  // namespace palm::core
