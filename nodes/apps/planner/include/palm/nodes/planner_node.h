#pragma once

// palm_planner as a library: the high level as a DDS node. Each object state it receives gives
// the wrench of that step (PD or iLQG MPC, as the scenario says) and the reference it tracked.

#include <functional>
#include <memory>

#include "palm/hand/scenario.h"
#include "palm/runtime/node.h"

namespace palm::transport {
class InMemoryBus;
}

namespace palm::nodes {

class PlannerNode {
 public:
  PlannerNode(const node::NodeOptions& options, const hand::Scenario& scenario,
              std::function<bool()> stop = node::StopRequested,
              std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~PlannerNode();
  /// Runs until stopped; 0.
  int Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::nodes
