// palm_world: the simulated world (object and simulated fingers; the clock in lockstep).
#include "palm/nodes/world_node.h"

namespace palm {
namespace {

int Main(int argc, char** argv) {
  nodes::WorldOptions o;
  o.node.name = "palm_world";
  node::Flags flags("palm_world",
                    "The simulated world: object and simulated fingers, the clock in lockstep.");
  flags.AddNodeOptions(&o.node);
  flags.Add("--steps", "N", "steps to run (default: the scenario's duration)",
            [&](const std::string& v) { o.steps = node::ParseCount("--steps", v, 1, 1L << 40); });
  flags.Add(
      "--wait-fingers", "N",
      "fingers to wait for before the first step (default: those the scenario starts with)",
      [&](const std::string& v) { o.wait_fingers = node::ParseCount("--wait-fingers", v, 0, 64); });
  flags.Add("--start-timeout", "SECONDS", "bound of the wait for the node set (default 60)",
            [&](const std::string& v) {
              o.start_timeout_s = node::ParseDoubleIn("--start-timeout", v, 0.1, 3600);
            });
  flags.Add("--record", "FILE", "write the recording (CSV)",
            [&](const std::string& v) { o.record = v; });
  if (!flags.Parse(argc, argv)) return 0;
  node::InstallStopHandlers();
  nodes::WorldNode world(o, hand::LoadScenario(o.node.config));
  return world.Run();
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_world", [&] { return palm::Main(argc, argv); });
}
