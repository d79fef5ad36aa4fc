#pragma once

// palm_finger as a library: one finger, one DDS participant. It announces itself on the
// descriptor topic, reports its state from each joint state of its plant, and turns the
// coordinator's endpoint force into joint torques (bounded Newton, then PD).
//
// Its plant sits behind palm_plant's seam (nodes/plant): the simulated world over DDS here; a
// ModBot board or DYNAMIXEL servos take the same place. Supervision (core::FingerSupervisor): when
// its commands are lost (their deadline missed `safe_after` times in a row; in realtime also none
// for that many periods) the finger holds what it holds for `hold_time_s` (last contact force,
// position hold), then releases over `release_time_s`; a fault of its own plant sends it safe
// (zero force, backing away). Commands coming back, with the plant healthy, end either. On stop it
// releases, says it is leaving, disposes its instances and returns.
//
// Contact: the simulated world says in each joint state whether the finger touches the object. A
// hardware plant cannot (Plant::senses_contact() false); the finger then reads the object's pose on
// palm/object/state (the world's, or a rig's object tracker) and estimates its contact from its
// endpoint and the scenario's object shape (hand::ContactEstimator), so that the coordinator gives
// it a share of the wrench like any other finger in contact.

#include <functional>
#include <memory>

#include "palm/common/time.h"
#include "palm/hand/contact_estimator.h"
#include "palm/hand/scenario.h"
#include "palm/plant/plant.h"
#include "palm/runtime/node.h"

namespace palm::transport {
class InMemoryBus;
}

namespace palm::nodes {

struct FingerOptions {
  node::NodeOptions node;
  std::uint32_t id = 0;
  std::uint32_t safe_after = 3;  // missed command deadlines in a row: the commands are lost
  double hold_time_s = 2.0;      // then hold (last contact force, position) this long
  double release_time_s = 1.0;   // then ramp the held force down over this long
  // A plant that cannot sense contact (a ModBot board, DYNAMIXEL servos): the finger estimates it
  // from the tracked object pose on palm/object/state (hand::ContactEstimator).
  hand::ContactEstimatorSettings contact;
  // The process its descriptor names (FingerDescriptor::process): "" its own node name; a finger
  // host's name in a host.
  std::string process;
  // The clock of the supervision (command timeout, hold and release times, re-announcement);
  // null: the steady clock. Unit tests pass a core::FakeClock (it must outlive the node).
  const core::MonotonicClock* clock = nullptr;
};

class FingerNode {
 public:
  /// `plant` null: the simulated world's finger over DDS.
  FingerNode(const FingerOptions& options, const hand::Scenario& scenario,
             std::unique_ptr<plant::Plant> plant = nullptr,
             std::function<bool()> stop = node::StopRequested,
             std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~FingerNode();
  /// Runs until stopped, then leaves; 0, or 1 when the plant could not be configured.
  int Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::nodes
