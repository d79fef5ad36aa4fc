// palm_planner: the high level, the wrench the object needs to follow its reference.
#include <string>

#include "palm/nodes/planner_node.h"

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_planner", [&] {
    palm::node::NodeOptions o;
    o.name = "palm_planner";
    palm::node::Flags flags("palm_planner",
                            "The high level: the wrench the object needs to follow its reference.");
    flags.AddNodeOptions(&o);
    flags.AddReplicaOption(&o);
    if (!flags.Parse(argc, argv)) return 0;
    if (o.replica >= 0) {
      o.name += "_r" + std::to_string(o.replica);  // log prefix, participant, diagnostics key
      palm::node::SetLogName(o.name);
    }
    palm::node::InstallStopHandlers();
    palm::nodes::PlannerNode planner(o, palm::hand::LoadScenario(o.config));
    return planner.Run();
  });
}
