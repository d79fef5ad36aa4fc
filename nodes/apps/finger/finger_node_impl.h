#pragma once

// FingerNode's parts, shared by its files: finger_node.cc (construction and the loop),
// finger_cycle.cc (one cycle's answer), finger_membership.cc (joining and leaving the hand).

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "palm/common/latest.h"
#include "palm/common/time.h"
#include "palm/hand/stages.h"
#include "palm/nodes/finger_node.h"
#include "palm/policy/finger_policy.h"
#include "palm/runtime/id_claim.h"
#include "palm/runtime/runtime.h"

namespace palm::nodes {

// Threads: the node's loop runs every cycle; listeners (and a hardware plant's reader thread) only
// store an input under rt_.mutex() and wake the loop. That one mutex guards supervisor_ and
// contact_; everything else is the loop's own.
struct FingerNode::Impl {
  Impl(const FingerOptions& o, const hand::Scenario& s, std::unique_ptr<plant::Plant> p,
       std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus);

  int Run();  // finger_node.cc
  // Configures the plant, claims the id and announces the finger; false when it must not run
  // (finger_membership.cc).
  bool Announce(msg::FingerDescriptor* descriptor);
  /// One cycle's answer: the state of a new joint state, the torques of a command (or of the
  /// hold); `object_step` the newest object step (a finger that estimates its contact)
  /// (finger_cycle.cc).
  void Cycle(const core::FingerSupervisor::Decision& d, std::uint64_t object_step);
  /// Leaves the hand in core::FingerSupervisor::LeaveSequence()'s order (finger_membership.cc).
  void Leave();

  FingerOptions o_;
  const core::SteadyClock steady_clock_;
  const core::MonotonicClock& clock_;  // the supervision's (FingerOptions::clock)
  hand::FingerStage stage_;
  node::Runtime rt_;
  core::FingerSupervisor supervisor_;  // under rt_.mutex()
  std::uint64_t reannouncements_ = 0;
  std::string plant_why_;  // the plant's fault as of the last phase change
  core::StepCache<msg::FingerState> state_;
  core::StepCache<msg::FingerActuation> actuation_;
  bool actuation_commanded_ = false;  // actuation_ answers a command (not a hold, nor safe)
  const std::uint64_t incarnation_;
  node::IdClaim claim_;
  std::unique_ptr<plant::Plant> plant_;
  std::unique_ptr<transport::Writer<msg::FingerDescriptor>> descriptor_writer_;
  std::unique_ptr<transport::Writer<msg::FingerState>> state_writer_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  // A plant without contact sensing: the estimate and the object's pose (under rt_.mutex()).
  std::optional<hand::ContactEstimator> contact_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  // The newest object step seen (under rt_.mutex()): a hardware finger's state carries it (its
  // plant counts samples of its own, which are no step of the hand's), so that the coordinator,
  // which waits for the fingers' states of its wrench's step, takes this state as of the object
  // pose it sensed after.
  std::uint64_t object_step_ = 0;
};

}  // namespace palm::nodes
