#pragma once

// The hot-standby policy of a replica (palm_planner, palm_coordinator --replica N): every replica
// computes every cycle, DDS exclusive ownership lets only the strongest live writer's samples act,
// and this gate decides when a replica's outputs may be written at all. A replica that starts, or
// that finds its own loop was stalled (a frozen process, a host stall longer than the readers'
// deadline, after which the readers have passed ownership on), writes nothing until it has
// computed from fresh inputs for `warm_cycles` cycles in a row, so a returning replica never
// publishes outputs of stale inputs and takes its rank back (a stronger replica takes it back
// from the standby on its first sample) only once warm. A cold replica that hears no other
// replica serving the stream writes anyway (after listening briefly): when one host stall froze
// every replica, waiting for a warm-up would only lengthen the gap. No DDS, no wall clock.

#include <cstdint>

#include "palm/common/time.h"

namespace palm::core {

struct StandbySettings {
  std::uint32_t warm_cycles = 5;  // cycles from fresh inputs before a replica writes, >= 1
  double min_warm_s = 0.025;      // and at least this long (inputs queued in the sockets of a
                                  // frozen process arrive in a burst when it resumes), >= 0
  double stall_s = 0.05;          // a gap between loop wake-ups, or a cycle, longer than this is
                                  // a stall (the readers' DEADLINE: ownership may have passed)
  double listen_s = 0.01;         // a cold replica that has heard no other replica's sample for
                                  // stall_s writes anyway once it has listened this long (nobody
                                  // else serves the stream: a host stall froze every replica)
};

class StandbyGate {
 public:
  /// Throws std::invalid_argument for warm_cycles 0, a negative min_warm_s or a stall bound that is
  /// not positive.
  explicit StandbyGate(const StandbySettings& s);

  /// The longest a node's loop may wait idle between wake-ups so that a gap longer than stall_s
  /// means a stall and not a quiet input: half the stall bound.
  double max_idle_wait_s() const { return 0.5 * s_.stall_s; }

  /// The loop woke up at `now` (each iteration, with work or without). A gap since the previous
  /// wake-up longer than stall_s makes the replica cold; returns that gap [s] when it did, else 0.
  double OnWake(TimePoint now);

  /// Another replica's sample of the node's own streams was seen at `at` (the reader of those
  /// streams gets the owner's samples).
  void OnOtherReplica(TimePoint at) {
    heard_other_ = true;
    other_at_ = at;
  }

  struct Decision {
    bool write = false;        // the cycle's outputs may be written
    bool became_warm = false;  // this cycle ended the warm-up
    bool stalled = false;      // the cycle itself took longer than stall_s: cold again
    bool alone = false;        // written while cold: no other replica serves the stream
  };
  /// A cycle whose inputs were taken at `inputs_at` produced outputs at `now`.
  Decision OnCycle(TimePoint inputs_at, TimePoint now);

  bool warm() const { return warm_; }
  /// Stalls seen (wake-up gaps and stalled cycles).
  std::uint64_t stalls() const { return stalls_; }

 private:
  StandbySettings s_;
  bool woke_ = false;
  TimePoint last_wake_{};
  void Cold();
  std::uint32_t warm_cycles_done_ = 0;
  bool cold_since_set_ = false;
  TimePoint cold_since_{};  // the first cycle after the start or the last stall
  bool warm_ = false;
  bool heard_other_ = false;
  TimePoint other_at_{};
  std::uint64_t stalls_ = 0;
};

}  // namespace palm::core
