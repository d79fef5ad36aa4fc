#include "palm/policy/finger_policy.h"

#include <algorithm>
#include <array>

namespace palm::core {

const char* ToString(FingerPhase p) {
  switch (p) {
    case FingerPhase::kCommanded:
      return "commanded";
    case FingerPhase::kHold:
      return "hold";
    case FingerPhase::kRelease:
      return "release";
    case FingerPhase::kSafe:
      return "safe";
  }
  return "?";
}

FingerSupervisor::Decision FingerSupervisor::Decide(TimePoint now) {
  Decision d;
  // The loss of commands is decided whether or not a joint state came (a finger cut off from its
  // world still knows it is cut off).
  const bool plant_moved_on =
      !joints_.has() || !command_.has() || joints_.value().step >= command_.value().step + 2;
  const bool missed = misses_in_row_ >= s_.safe_after && (plant_moved_on || !s_.lockstep);
  const bool silent = !s_.lockstep && s_.command_timeout_s > 0.0 &&
                      now - last_command_at_ > Seconds(s_.command_timeout_s);
  const bool lost = command_.has() && !command_.fresh() && (missed || silent);
  if (lost && !lost_) lost_at_ = now;
  lost_ = lost;
  if (!plant_ok_) {
    d.phase = FingerPhase::kSafe;
  } else if (lost) {
    const double t = std::chrono::duration<double>(now - lost_at_).count();
    if (t < s_.hold_time_s) {
      d.phase = FingerPhase::kHold;
    } else {
      d.phase = FingerPhase::kRelease;
      d.hold_scale = s_.release_time_s > 0.0
                         ? std::clamp(1.0 - (t - s_.hold_time_s) / s_.release_time_s, 0.0, 1.0)
                         : 0.0;
    }
  }
  d.safe = d.phase == FingerPhase::kSafe;
  d.phase_changed = d.phase != phase_;
  phase_ = d.phase;
  d.misses_in_row = misses_in_row_;
  if (!joints_.has()) {
    command_.MarkTaken();  // nothing to act on yet
    return d;
  }
  d.joints = joints_.value();
  d.command = command_.value();
  d.sense = joints_.fresh();
  d.use_command = d.phase == FingerPhase::kCommanded && command_.fresh() &&
                  (!s_.lockstep || d.command.step == d.joints.step);
  d.act = d.use_command || (d.phase != FingerPhase::kCommanded && d.sense);
  joints_.MarkTaken();
  command_.MarkTaken();
  return d;
}

bool FingerSupervisor::ShouldReannounce(TimePoint now) const {
  const TimePoint heard =
      command_.has() ? std::max(last_command_at_, announced_at_) : announced_at_;
  return now - heard >= Seconds(s_.reannounce_after_s) &&
         now - announced_at_ >= Seconds(s_.reannounce_period_s);
}

std::span<const FingerSupervisor::LeaveAction> FingerSupervisor::LeaveSequence() {
  static constexpr std::array kSequence = {
      LeaveAction::kZeroTorque,      LeaveAction::kAnnounceLeaving, LeaveAction::kFinalDiagnostics,
      LeaveAction::kDeactivatePlant, LeaveAction::kDisposeState,    LeaveAction::kDisposeDescriptor,
  };
  return kSequence;
}

}  // namespace palm::core
