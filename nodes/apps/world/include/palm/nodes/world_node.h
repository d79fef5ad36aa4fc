#pragma once

// palm_world as a library: the simulated world as a DDS node. It learns its fingers from the
// descriptor topic, publishes the object state and every finger's joint state each step, and
// integrates with the torques the finger nodes send back. Its policies (what a step waits for,
// resends, the realtime clock) are palm_policy's; this class wires them to the topics.
//
// lockstep: step k is integrated once the actuation of step k of every live finger is in; while
//           the planner and the coordinator are there it waits up to node::kLockstepStallLimit for
//           them (resending the step), with either gone up to the deadline; a finger still missing
//           then is stepped with zero torque and the miss counted.
// realtime: steps on the wall clock; each finger's newest actuation is used while it is fresher
//           than the deadline.

#include <functional>
#include <memory>
#include <string>

#include "palm/hand/scenario.h"
#include "palm/runtime/node.h"

namespace palm::transport {
class InMemoryBus;
}

namespace palm::nodes {

struct WorldOptions {
  node::NodeOptions node;
  long steps = 0;               // 0: the scenario's duration
  long wait_fingers = -1;       // fingers to wait for before the first step; -1: the scenario's
  double start_timeout_s = 60;  // bound of that wait
  std::string record;           // recording file (CSV)
};

class WorldNode {
 public:
  /// Throws on a bad scenario or options, or when the participant cannot be created.
  WorldNode(const WorldOptions& options, const hand::Scenario& scenario,
            std::function<bool()> stop = node::StopRequested,
            std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~WorldNode();
  /// Runs the scenario; prints the summary on stdout. 0 when the run ended, 1 when the node set
  /// did not come up.
  int Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::nodes
