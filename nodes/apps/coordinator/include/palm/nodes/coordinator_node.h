#pragma once

// palm_coordinator as a library: the mid level as a DDS node. Its finger set is what the
// descriptor topic announces (TRANSIENT_LOCAL, so a restarted coordinator picks every live finger
// up again) minus the fingers that leave, die (their instances end at the lease) or go stale (a
// missed deadline on their state: out of the force distribution until they speak again). Each
// wrench of the planner triggers one cycle; the policies are palm_policy's.

#include <functional>
#include <memory>

#include "palm/hand/scenario.h"
#include "palm/runtime/node.h"

namespace palm::transport {
class InMemoryBus;
}

namespace palm::nodes {

class CoordinatorNode {
 public:
  CoordinatorNode(const node::NodeOptions& options, const hand::Scenario& scenario,
                  std::function<bool()> stop = node::StopRequested,
                  std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~CoordinatorNode();
  /// Runs until stopped; 0.
  int Run();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::nodes
