// palm_coordinator: the mid level, splitting the planner's wrench among the fingers in contact.
#include <string>

#include "palm/nodes/coordinator_node.h"

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_coordinator", [&] {
    palm::node::NodeOptions o;
    o.name = "palm_coordinator";
    palm::node::Flags flags("palm_coordinator",
                            "The mid level: splits the planner's wrench among the fingers in "
                            "contact and moves the others with the force field.");
    flags.AddNodeOptions(&o);
    flags.AddReplicaOption(&o);
    if (!flags.Parse(argc, argv)) return 0;
    if (o.replica >= 0) {
      o.name += "_r" + std::to_string(o.replica);  // log prefix, participant, diagnostics key
      palm::node::SetLogName(o.name);
    }
    palm::node::InstallStopHandlers();
    palm::nodes::CoordinatorNode coordinator(o, palm::hand::LoadScenario(o.config));
    return coordinator.Run();
  });
}
