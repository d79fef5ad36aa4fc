// One cycle of the finger: its phase changes said, the state of a new joint state and the torques
// of a command (or of the hold) sent.

#include "finger_node_impl.h"

namespace palm::nodes {

void FingerNode::Impl::Cycle(const core::FingerSupervisor::Decision& d, std::uint64_t object_step) {
  using core::FingerPhase;
  if (d.phase_changed) {
    switch (d.phase) {
      case FingerPhase::kCommanded:
        node::Log("commands back (plant healthy): acting on them again");
        break;
      case FingerPhase::kHold:
        node::Log("commands lost (%u deadlines missed in a row): holding for %.2f s",
                  d.misses_in_row, o_.hold_time_s);
        break;
      case FingerPhase::kRelease:
        node::Log("commands still lost after %.2f s: releasing over %.2f s", o_.hold_time_s,
                  o_.release_time_s);
        break;
      case FingerPhase::kSafe:
        node::Log("going safe (plant fault: %s)", plant_why_.c_str());
        break;
    }
  }
  if (!d.sense && !d.act) return;
  const auto start = rt_.CycleStart();
  // A repeated input (the world resending a step in lockstep) gets the same answer again.
  if (d.sense) {
    if (!state_.Holds(d.joints.step)) {
      msg::FingerState s = stage_.Sense(d.joints);
      s.incarnation = incarnation_;
      s.deadline_misses_in_row = d.misses_in_row;
      if (d.phase == FingerPhase::kSafe) s.mode = msg::FingerMode::kSafe;
      s.stamp_ns = node::NowNs();
      state_.Put(s);
    }
    msg::FingerState out = state_.value();
    if (contact_) out.step = object_step;
    (void)state_writer_->Write(out);  // a failure is counted (write_failures)
  }
  if (d.act) {
    // The same step answered again only from the same input: a command that comes back within the
    // step of a hold is acted on, not answered with the hold.
    if (!actuation_.Holds(d.joints.step) || actuation_commanded_ != d.use_command) {
      msg::FingerActuation a = d.phase == FingerPhase::kHold || d.phase == FingerPhase::kRelease
                                   ? stage_.Hold(d.joints, d.hold_scale)
                                   : stage_.Act(d.use_command ? &d.command : nullptr, d.joints);
      a.stamp_ns = node::NowNs();
      actuation_.Put(a);
      actuation_commanded_ = d.use_command;
    }
    // A write the plant did not take (its link timed out, it is in fault) is a failed write,
    // counted once here; it is no refused input.
    if (plant_->Write(actuation_.value()) != plant::Status::kOk) ++rt_.counters().write_failures;
  }
  rt_.counters().stage_rejected = stage_.rejected();
  rt_.CycleDone(start);
}

}  // namespace palm::nodes
