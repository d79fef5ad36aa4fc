#pragma once

// The finger's policies: when it senses and acts, when it goes safe on its own (commands lost while
// its plant moves on, or a fault of its own plant) and comes back, and the order of its leave. No
// DDS, no wall clock.

#include <cstdint>
#include <span>
#include <string>

#include "palm/common/latest.h"
#include "palm/common/time.h"
#include "palm/messages.h"

namespace palm::core {

struct FingerSupervisorSettings {
  std::uint32_t safe_after = 3;  // missed command deadlines in a row: the commands are lost, >= 1
  bool lockstep = true;          // lockstep: a command acts on the joint state of its own step
  // Realtime: the commands are lost too when none came for this long (the deadline events of a
  // vanished writer are not relied upon); <= 0: only the missed deadlines count.
  double command_timeout_s = 0.0;
  double hold_time_s = 2.0;     // commands lost: hold (last contact force, position hold) this long
  double release_time_s = 1.0;  // then ramp the held force down to zero over this long
  double reannounce_after_s = 0.3;   // no command this long: the hand may have removed the finger
  double reannounce_period_s = 0.5;  // then its descriptor is announced again at this period
};

/// What the finger does with its plant, chosen by FingerSupervisor::Decide().
///   kCommanded: fresh commands of the coordinator (or, before the first one, nothing).
///   kHold:      commands lost (their deadline missed `safe_after` times while the plant moves on,
///               or none for `command_timeout_s`): a finger in contact keeps its last contact force
///               and holds the point where the loss found it; one out of contact stops there.
///   kRelease:   still lost after `hold_time_s`: the held force ramps down to zero over
///               `release_time_s`, and the finger then stays where it is.
///   kSafe:      a fault of the finger's own plant: zero force, backing away, until it clears.
/// Commands coming back end kHold and kRelease at once; kSafe ends when the plant is healthy.
enum class FingerPhase { kCommanded, kHold, kRelease, kSafe };
const char* ToString(FingerPhase p);

class FingerSupervisor {
 public:
  explicit FingerSupervisor(const FingerSupervisorSettings& s) : s_(s) {}

  void OnCommand(const msg::FingerCommand& c, TimePoint now = {}) {
    command_.Put(c);
    misses_in_row_ = 0;
    last_command_at_ = now;
  }
  /// The finger announced its descriptor at `now`.
  void OnAnnounced(TimePoint now) { announced_at_ = now; }
  /// True when the finger should announce its descriptor again at `now`: no command has come for
  /// reannounce_after_s (a finger removed at its lease after a pause or a cut link is never
  /// commanded again, and the hand's readers already hold its first announcement), at most once
  /// per reannounce_period_s. An announcement of a member changes nothing.
  bool ShouldReannounce(TimePoint now) const;
  /// One event per missed period of the finger's own command instance.
  void OnCommandDeadlineMissed() { ++misses_in_row_; }
  void OnJoints(const msg::JointState& js) { joints_.Put(js); }
  /// The plant's own health: a fault sends the finger safe until it clears.
  void OnPlantHealth(bool ok, const std::string& why) {
    plant_ok_ = ok;
    plant_why_ = why;
  }

  /// True when an input arrived that Decide() has not consumed (the node's wake-up predicate).
  bool HasWork() const { return joints_.fresh() || command_.fresh(); }

  struct Decision {
    bool sense = false;        // a new joint state: report the finger's state of its step
    bool act = false;          // send torques for the joint state's step
    bool use_command = false;  // act with `command` (phase kCommanded)
    FingerPhase phase = FingerPhase::kCommanded;
    bool phase_changed = false;  // `phase` differs from the previous decision's
    double hold_scale = 1.0;     // kHold 1, kRelease ramping from 1 to 0: share of the held force
    bool safe = false;           // phase == kSafe
    msg::JointState joints;
    msg::FingerCommand command;
    std::uint32_t misses_in_row = 0;
  };
  /// Consumes the fresh inputs and decides the phase at `now`. In lockstep the commands are lost
  /// only when their deadline passes again and again while the plant moves on (its joint states
  /// keep coming, two steps past the last command): a stall of the whole set is not a loss. In
  /// realtime a loss is a loss whatever the plant does (the world gone, the finger's link down).
  Decision Decide(TimePoint now = {});

  bool safe() const { return phase_ == FingerPhase::kSafe; }
  FingerPhase phase() const { return phase_; }
  std::uint32_t misses_in_row() const { return misses_in_row_; }
  const std::string& plant_why() const { return plant_why_; }
  bool plant_ok() const { return plant_ok_; }
  const msg::JointState& last_joints() const { return joints_.value(); }

  /// What a leaving finger does, in this order: it releases before it says it leaves, so nobody
  /// counts on its force after the announcement, and it disposes last.
  enum class LeaveAction {
    kZeroTorque,         // the plant's last torques are zero
    kAnnounceLeaving,    // a state of mode LEAVING (crosses vendors, unlike disposal)
    kFinalDiagnostics,   // the last health report
    kDeactivatePlant,    // stop the plant (its joint states)
    kDisposeState,       // dispose the state instance
    kDisposeDescriptor,  // and the descriptor: gone from the hand
  };
  static std::span<const LeaveAction> LeaveSequence();

 private:
  FingerSupervisorSettings s_;
  Latest<msg::JointState> joints_;
  Latest<msg::FingerCommand> command_;
  std::uint32_t misses_in_row_ = 0;
  TimePoint last_command_at_{};
  TimePoint announced_at_{};
  TimePoint lost_at_{};
  bool lost_ = false;
  FingerPhase phase_ = FingerPhase::kCommanded;
  bool plant_ok_ = true;
  std::string plant_why_;
};

}  // namespace palm::core
