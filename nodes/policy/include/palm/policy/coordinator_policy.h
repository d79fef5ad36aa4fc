#pragma once

// The coordinator's policies: which finger states a cycle uses, when a cycle has everything of its
// step, and what a wrench of a step already answered gets. No DDS, no wall clock.

#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "palm/common/time.h"
#include "palm/messages.h"

namespace palm::core {

/// The newest state of every finger the coordinator knows of.
class FingerStateBook {
 public:
  /// `stale_grace`: a finger just marked stale is still waited for this long (realtime:
  /// StaleGraceSeconds of the period and deadline). Zero: a stale finger is never waited for.
  explicit FingerStateBook(Duration stale_grace = Duration::zero()) : grace_(stale_grace) {}

  /// A descriptor of `id` was announced: its states are kept from now on (the descriptor itself
  /// is validated and applied between cycles: MarkKnown()).
  void Announce(std::uint32_t id) { slots_[id].departed = false; }
  /// The stage holds the finger's descriptor: its states are used from now on.
  void MarkKnown(std::uint32_t id) { slots_[id].known = true; }
  bool IsKnown(std::uint32_t id) const;
  /// Forgets a finger whose descriptor was refused before it was ever known.
  void ForgetUnknown(std::uint32_t id);
  void Remove(std::uint32_t id) { slots_.erase(id); }
  /// The finger left the set (its removal is applied between cycles): no cycle waits for it or
  /// uses its state from now on, until it is announced again.
  void Depart(std::uint32_t id);
  std::size_t size() const { return slots_.size(); }

  enum class Accepted { kNoSuchFinger, kAccepted, kBackIn };
  /// A state arrived. kBackIn: the finger was stale and speaks again.
  Accepted OnState(const msg::FingerState& s);
  /// The finger's state deadline passed at `now`; true when it just became stale (out of the
  /// distribution once the world has moved on without it). Realtime only: in lockstep nothing is
  /// decided on a wall-clock deadline.
  bool OnDeadlineMissed(std::uint32_t id, TimePoint now = {});

  /// True when every known finger that is not departed, and not stale for longer than the grace
  /// at `now`, has its state of `step` or a newer one (a hardware finger's state carries the newest
  /// object step it has seen, and may be ahead). So after a stall of the whole set, when every
  /// finger missed its deadline at once, the first cycle still waits for all of them rather than
  /// sharing the wrench among the first to answer. A finger without a state yet is waited for in
  /// the `first` cycle only (one taken in mid-run gets joint states from the world's next step on).
  bool StatesComplete(std::uint64_t step, bool first, TimePoint now = {}) const;
  /// "id@step" (or "id@none") of the fingers StatesComplete() waits for at `now`.
  std::string Missing(std::uint64_t step, TimePoint now = {}) const;
  /// The states a cycle for the wrench of `wrench_step` uses, with the object at `object_step`:
  /// every known finger with a state, except one that missed its deadline and lags the object
  /// (when the whole set stalls, the world too, nobody is to blame and nobody is left out); in
  /// lockstep only states of the wrench's own step.
  void Usable(std::uint64_t wrench_step, std::uint64_t object_step, bool lockstep,
              std::vector<msg::FingerState>* out) const;

 private:
  struct Slot {
    msg::FingerState state;
    bool has_state = false;
    bool known = false;
    bool stale = false;
    bool departed = false;
    TimePoint stale_at{};
  };
  bool Awaited(const Slot& f, TimePoint now) const {
    return f.known && !f.departed &&
           (!f.stale || (grace_ > Duration::zero() && now - f.stale_at < grace_));
  }
  Duration grace_;
  std::map<std::uint32_t, Slot> slots_;
};

/// What the coordinator does with each wrench, given the steps it has answered.
class WrenchSequencer {
 public:
  enum class Action {
    kSolve,   // a new step: wait for its inputs, solve, send
    kAgain,   // the step just answered, sent again (the world resent its state): answer again
    kIgnore,  // an older step's duplicate
  };
  Action OnWrench(std::uint64_t step) const;
  /// A repeated step whose object state is already newer is not answered (the world moved on).
  static bool Outdated(std::uint64_t wrench_step, std::uint64_t object_step) {
    return object_step > wrench_step;
  }
  /// A repeated step over the same fingers is answered with the cached commands; with another
  /// finger set it is solved anew.
  static bool SameFingers(std::span<const msg::FingerState> states,
                          std::span<const msg::FingerCommand> commands);
  void Done(std::uint64_t step) {
    done_ = step;
    first_ = false;
  }
  std::uint64_t done() const { return done_; }
  /// No cycle answered yet.
  bool first() const { return first_; }

 private:
  std::uint64_t done_ = 0;
  bool first_ = true;
};

}  // namespace palm::core
