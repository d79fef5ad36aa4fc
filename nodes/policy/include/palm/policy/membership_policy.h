#pragma once

// Who holds a finger id: the one membership decision the world and the coordinator both take, from
// the same events (descriptors, finger states, actuations, instance ends), so that they never
// disagree. No DDS, no wall clock: events carry their time, decisions are returned.
//
// Each finger process has an incarnation, its claim on the id, fresh at every start (nonzero; the
// start time in its high bits, so a smaller one started earlier). The rules:
// - admission: an announced id nobody holds is taken by the announcing incarnation;
// - fencing: while the holder is live (heard within `silent_after_s`: a descriptor, a state or an
//   actuation of its incarnation), another incarnation's descriptor, states, actuations and LEAVING
//   are refused and counted; the holder keeps the id;
// - takeover: a holder silent for longer than that gives the id to the next incarnation to
//   announce it (a finger that died without its lease being noticed, or that was restarted);
// - leave: the holder's own LEAVING state, or the end of every writer of its instances (its lease),
//   removes it. A disposal carries no incarnation: it removes the holder only if no sample of the
//   holder is heard for `disposed_silent_s` after it (the live finger keeps its id when a refused
//   duplicate leaves).
// - readmission: an id removed is taken again by whoever announces it next.

#include <cstdint>
#include <map>
#include <vector>

#include "palm/common/time.h"

namespace palm::core {

struct MembershipSettings {
  /// A holder not heard for this long no longer fences its id [s] (fingers re-announce every 0.5 s
  /// when not commanded, and send a state every period when they are).
  double silent_after_s = 1.5;
  /// After a disposal of its instance, a holder not heard for this long is removed [s] (a live
  /// finger sends a state every period; one that left and whose LEAVING was lost is silent).
  double disposed_silent_s = 0.5;
};

/// A fresh incarnation: the start time [ms since the epoch] in the high bits, `random` in the low
/// 20 bits; never 0.
std::uint64_t MakeIncarnation(std::int64_t now_ns, std::uint64_t random);

/// The finger's own side, when it sees a descriptor of its id with another incarnation `other`:
/// before it has announced itself (`since_announced_s` < 0) it refuses to start; while it is
/// joining (within `joining_s` of its first announcement) the later start yields, so of two
/// processes started together exactly one goes; after that it keeps running (neither a phantom
/// copy nor a stale process can make a finger in use stop; the hand fences them).
enum class SelfClaim { kKeep, kRefuseToStart, kYield };
SelfClaim OnOwnIdClaimed(std::uint64_t mine, std::uint64_t other, double since_announced_s,
                         double joining_s);

class FingerClaims {
 public:
  explicit FingerClaims(MembershipSettings s = {}) : s_(s) {}

  enum class Announce {
    kAdmit,          // nobody held the id: the incarnation holds it now
    kRefresh,        // the holder announced itself again
    kTakeOver,       // the holder was silent: the newcomer holds the id now
    kRefuse,         // the id is held by another, live incarnation
    kNoIncarnation,  // incarnation 0: not a claim
  };
  struct AnnounceDecision {
    Announce verdict;
    std::uint64_t holder;  // the incarnation that held the id before (0: none)
    double holder_silent_s;
  };
  /// A descriptor of finger `id` with `incarnation` arrived at `now`.
  AnnounceDecision OnDescriptor(std::uint32_t id, std::uint64_t incarnation, TimePoint now);

  enum class Sample {
    kPass,              // the holder's: use it
    kLeave,             // the holder's LEAVING: remove the finger
    kOtherIncarnation,  // another incarnation's sample (a LEAVING one too): refuse and count
    kNotMember,         // nobody holds the id: the node's own books decide
  };
  /// A finger state (`leaving`: mode LEAVING) or an actuation (`leaving` false).
  Sample OnSample(std::uint32_t id, std::uint64_t incarnation, bool leaving, TimePoint now);

  /// Every writer of the id's instance ended (its lease, or every writer gone): true when it was
  /// held (remove it).
  bool OnNoWriters(std::uint32_t id);
  /// The id's instance was disposed (no incarnation known): true when it was held; it is removed by
  /// Expire() unless the holder is heard again within disposed_silent_s.
  bool OnDisposed(std::uint32_t id, TimePoint now);
  /// Ids disposed and silent since for disposed_silent_s: removed here, returned to be removed.
  std::vector<std::uint32_t> Expire(TimePoint now);
  /// Removed for another reason (e.g. the node refused its descriptor).
  void Forget(std::uint32_t id) { holders_.erase(id); }

  /// The holder's incarnation, 0 when nobody holds the id.
  std::uint64_t Holder(std::uint32_t id) const;
  std::size_t size() const { return holders_.size(); }

 private:
  struct Claim {
    std::uint64_t incarnation = 0;
    TimePoint heard{};
    bool disposed = false;
    TimePoint disposed_at{};
  };
  MembershipSettings s_;
  std::map<std::uint32_t, Claim> holders_;
};

}  // namespace palm::core
