#pragma once

// The world's policies: which fingers' actuations a step waits for, when a step integrates, when
// the inputs of a step are sent again (lockstep), and how the realtime clock catches up. No DDS and
// no wall clock: events carry their time, decisions are returned.

#include <algorithm>
#include <cstdint>
#include <map>
#include <vector>

#include "palm/common/time.h"
#include "palm/messages.h"

namespace palm::core {

struct WorldPolicySettings {
  bool lockstep = true;      // lockstep: wait for every live finger's answer of the step
  double period_s = 0.005;   // control period [s]
  double deadline_s = 0.05;  // DEADLINE of the per-cycle streams [s]

  /// A finger just marked stale is still waited for during this time (StaleGraceSeconds): after a
  /// stall of the whole machine every finger misses its deadline at once and answers within a
  /// cycle; a killed finger is skipped after it.
  double StaleGrace() const;
  /// Realtime: an actuation answering one of the last this-many steps is still applied.
  std::uint64_t FreshSteps() const;
};

/// The live fingers' newest actuations, as the world's listeners see them.
class ActuationBook {
 public:
  explicit ActuationBook(const WorldPolicySettings& settings) : s_(settings) {}

  void Join(std::uint32_t id);
  void Leave(std::uint32_t id);
  /// The finger left the set (its removal is applied between steps): no step waits for it from
  /// now on, until Return() (it was announced again before the removal was applied).
  void Depart(std::uint32_t id);
  void Return(std::uint32_t id);
  bool IsLive(std::uint32_t id) const { return fingers_.count(id) != 0; }
  std::size_t size() const { return fingers_.size(); }
  std::vector<std::uint32_t> ids() const;
  /// The same into `out` (cleared first): no allocation once `out` holds the finger set (the
  /// world's cycle).
  void Ids(std::vector<std::uint32_t>* out) const;

  enum class Accepted { kNoSuchFinger, kAccepted, kAnswersAgain };
  /// An actuation arrived at `now`. kAnswersAgain: the finger was stale and is current again.
  Accepted OnActuation(const msg::FingerActuation& a, TimePoint now);
  /// The finger's actuation deadline passed at `now`; true when it just became stale.
  bool OnDeadlineMissed(std::uint32_t id, TimePoint now);
  /// The coordinator commanded finger `id` (the first step waits until every finger was).
  void OnCommanded(std::uint32_t id);

  /// True when step `k` may integrate at `now`: every finger waited for has answered step k. In
  /// lockstep a finger is waited for once it has answered a first time; the first step (`first`)
  /// waits for every finger's answer and command, whatever the clock. In realtime a finger stale
  /// for longer than the grace is not waited for.
  bool Complete(std::uint64_t k, TimePoint now, bool first) const;
  /// True when some finger of the set has answered step `k`. Realtime: once one has, the others
  /// are waited for PartialWait() past the step's publication at most (a finger that died does
  /// not stall the set up to its deadline); when none has, the machine itself is late and the
  /// step waits for every answer up to the deadline as before.
  bool AnyAnswered(std::uint64_t k) const;
  /// How long a realtime step waits for the fingers still missing once another finger answered
  /// it: half the deadline. The other half stays for the deadlines the coordinator and the
  /// fingers hold the world's samples to; a finger that merely lags (a loaded machine) is still
  /// waited for most of the time it takes to answer.
  Duration PartialWait() const { return Seconds(0.5 * s_.deadline_s); }
  /// The fingers step `k` still lacks (lockstep: those counted as missed when it gives up).
  std::vector<std::uint32_t> Missing(std::uint64_t k, bool first) const;

  /// The actuations to apply at step `k`: lockstep, those of step k; realtime, those answering one
  /// of the last FreshSteps() steps. `current` / `late` count answers of step k and older ones.
  std::vector<msg::FingerActuation> ToApply(std::uint64_t k, std::uint64_t* current,
                                            std::uint64_t* late) const;
  /// The same into `out` (cleared first), allocation-free once it has the capacity.
  void ToApply(std::uint64_t k, std::uint64_t* current, std::uint64_t* late,
               std::vector<msg::FingerActuation>* out) const;

 private:
  struct Finger {
    msg::FingerActuation actuation;
    bool has_actuation = false;
    bool commanded = false;
    bool stale = false;
    bool departed = false;
    TimePoint stale_at;
  };
  WorldPolicySettings s_;
  std::map<std::uint32_t, Finger> fingers_;
};

/// Lockstep collection of one step: wait for the answers, send the step's inputs again every
/// `resend` (every node answers a repeated input from its cache, so a sample lost anywhere in the
/// chain is recovered), and step on without the missing fingers at `timeout`.
class LockstepCollector {
 public:
  enum class Action { kIntegrate, kWait, kResend, kGiveUp };
  LockstepCollector(TimePoint start, Duration timeout, Duration resend)
      : end_(start + timeout), resend_(resend), next_resend_(start + resend) {}
  /// Gives up at `end` if that is earlier than the present end.
  void Shorten(TimePoint end) { end_ = std::min(end_, end); }
  /// The instant until which the node may wait for answers before calling Next() again.
  TimePoint WaitUntil() const { return std::min(end_, next_resend_); }
  /// What to do at `now`, given whether the step is complete.
  Action Next(TimePoint now, bool complete);
  std::uint64_t resends() const { return resends_; }

 private:
  TimePoint end_;
  Duration resend_;
  TimePoint next_resend_;
  std::uint64_t resends_ = 0;
};

/// The realtime world's clock: one tick per period; a step whose answers come late waits for them
/// up to the deadline; a world more than a deadline behind its clock restarts it from now rather
/// than integrating a burst of steps with stale answers.
class RealtimeTicker {
 public:
  explicit RealtimeTicker(const WorldPolicySettings& settings) : s_(settings) {}
  /// Starts the clock at `now` (the first step's end).
  void Start(TimePoint now) { tick_ = now; }
  /// Advances to the next tick; returns the latest instant to wait for that step's answers.
  TimePoint NextTick();
  TimePoint tick() const { return tick_; }
  /// After the wait for answers ended at `now` (`all`: every finger answered). Returns the instant
  /// to sleep until before integrating (the tick, or now after a restart).
  TimePoint AfterCollect(TimePoint now, bool all);

  std::uint64_t overrun_steps() const { return overrun_; }  // integrated after their tick
  std::uint64_t late_steps() const { return late_; }        // answers missed the deadline
  std::uint64_t restarts() const { return restarts_; }

 private:
  WorldPolicySettings s_;
  TimePoint tick_{};
  TimePoint latest_{};
  std::uint64_t overrun_ = 0, late_ = 0, restarts_ = 0;
};

}  // namespace palm::core
