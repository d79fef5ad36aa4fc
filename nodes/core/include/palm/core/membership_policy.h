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
// Start times decide nothing: a finger in the set keeps its id against any newcomer, and a finger
// removed at its lease that comes back finds its id held by the replacement admitted meanwhile
// (fenced here, told by the commands: OwnClaim) and leaves.

#include <cstdint>
#include <map>
#include <vector>

#include "palm/core/time.h"

namespace palm::core {

struct MembershipSettings {
  /// A holder not heard for this long no longer fences its id [s] (fingers re-announce every 0.5 s
  /// when not commanded, and send a state every period when they are).
  double silent_after_s = 1.5;
  /// After a disposal of its instance, a holder not heard for this long is removed [s] (a live
  /// finger sends a state every period; one that left and whose LEAVING was lost is silent).
  double disposed_silent_s = 0.5;
  /// At most this many ids are held (0: no limit; the nodes' is the simulator's finger limit). A
  /// full set admits a newcomer by removing a member that has never answered (no state nor
  /// actuation since its admission, admitted more than silent_after_s ago: a phantom that only
  /// announced itself); without one the newcomer is refused (kSetFull).
  std::size_t max_members = 0;
};

/// A fresh incarnation: the start time [ms since the epoch] in the high bits, `random` in the low
/// 20 bits; never 0.
std::uint64_t MakeIncarnation(std::int64_t now_ns, std::uint64_t random);

/// The finger's own side, when it sees a descriptor of its id with another incarnation `other`:
/// before it has announced itself (`since_announced_s` < 0) it refuses to start (another process
/// is live with the id); after that it keeps running, whatever the other's start time: who holds
/// the id is the hand's decision (FingerClaims), which the finger learns from the commands
/// (OwnClaim), never a start time (an earlier start claimed by a phantom or a stale copy does not
/// make a finger in use stop).
enum class SelfClaim { kKeep, kRefuseToStart };
SelfClaim OnOwnIdClaimed(std::uint64_t mine, std::uint64_t other, double since_announced_s);

/// The finger's own side of the hand's decision. The coordinator names in every command the
/// incarnation it holds as that finger (FingerCommand::incarnation, 0 when it names none). A
/// process whose commands name another incarnation does not act on them; when they have named
/// another one for `yield_after_s` and none named this process since, the hand holds the id for
/// another process (a replacement admitted while this one was out of the set, frozen past its
/// lease): this one gives the id up and leaves.
class OwnClaim {
 public:
  explicit OwnClaim(std::uint64_t mine, double yield_after_s = 1.0)
      : mine_(mine), yield_after_s_(yield_after_s) {}
  enum class Command {
    kMine,     // for this process: act on it
    kNobodys,  // names no incarnation (a coordinator that names none): act on it
    kOthers,   // for another incarnation of the id: do not act on it
  };
  Command OnCommand(std::uint64_t holder, TimePoint now);
  /// Whether this process must give the id up now (see the class).
  bool MustYield(TimePoint now) const;
  /// The incarnation the newest command named that is not this one's (0: none).
  std::uint64_t other() const { return other_; }

 private:
  std::uint64_t mine_;
  double yield_after_s_;
  std::uint64_t other_ = 0;
  bool others_ = false;   // commands for another incarnation since the last for this one
  TimePoint others_since_{};
};

class FingerClaims {
 public:
  explicit FingerClaims(MembershipSettings s = {}) : s_(s) {}

  enum class Announce {
    kAdmit,    // nobody held the id: the incarnation holds it now
    kRefresh,  // the holder announced itself again
    kTakeOver, // the holder was silent: the newcomer holds the id now
    kRefuse,   // the id is held by another, live incarnation
    kNoIncarnation,  // incarnation 0: not a claim
    kSetFull,  // the set holds max_members ids, each of which has answered
  };
  struct AnnounceDecision {
    Announce verdict;
    std::uint64_t holder;  // the incarnation that held the id before (0: none)
    double holder_silent_s;
    /// kAdmit into a full set: the id removed to make room (a member that never answered), or -1.
    std::int64_t evicted = -1;
  };
  /// A descriptor of finger `id` with `incarnation` arrived at `now`. The holder fences its id while
  /// it is heard (within silent_after_s) and, past its first silent_after_s, has answered: a member
  /// that only announces itself (a phantom) holds an id nobody else claims, and no more.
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
  void Forget(std::uint32_t id) {
    holders_.erase(id);
    contenders_.erase(id);
  }
  /// After the holder of `id` was removed (its LEAVING, its lease, a disposal): the newest
  /// incarnation whose claim was refused while the holder was live and that is still heard (its
  /// refused states or actuations, its announcements within silent_after_s) holds the id now, and
  /// is returned (0: none). A finger the hand refused stays commanded by the node that took it, so
  /// it does not announce itself again; this is how the other node takes it in.
  std::uint64_t TakeContender(std::uint32_t id, TimePoint now);

  /// The holder's incarnation, 0 when nobody holds the id.
  std::uint64_t Holder(std::uint32_t id) const;
  std::size_t size() const { return holders_.size(); }

 private:
  struct Claim {
    std::uint64_t incarnation = 0;
    TimePoint heard{};
    TimePoint admitted{};
    bool answered = false;  // a state or an actuation of it passed since its admission
    bool disposed = false;
    TimePoint disposed_at{};
  };
  struct Contender {
    std::uint64_t incarnation = 0;
    TimePoint heard{};
  };
  MembershipSettings s_;
  std::map<std::uint32_t, Claim> holders_;
  std::map<std::uint32_t, Contender> contenders_;  // ids held by another: the newest refused claim
};

}  // namespace palm::core
