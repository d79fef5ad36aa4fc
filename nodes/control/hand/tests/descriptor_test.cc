// The one validation of finger descriptors: hostile descriptors from the network are refused by
// the world and the coordinator alike, before they can make a node allocate or compute without
// bound.
#include "palm/hand/descriptor.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <functional>
#include <limits>

#include "palm/hand/stages.h"

namespace palm::hand {
namespace {

const Scenario& Hold() {
  static const Scenario s = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/hold_4f.yaml");
  return s;
}

msg::FingerDescriptor Good() {
  return MakeDescriptor(Hold().fingers.front());
}

struct Hostile {
  const char* what;
  std::function<void(msg::FingerDescriptor&)> spoil;
  const char* field;  // named in the error
};

TEST(DescriptorValidation, EveryScenarioFingerPasses) {
  for (const auto& f : Hold().fingers) EXPECT_NO_THROW(ValidateDescriptor(MakeDescriptor(f)));
}

// A hardware finger's linkage comes from the hardware: its workspace follows that linkage (here a
// board with a longer crank), the same as a simulated finger of that linkage would have.
TEST(DescriptorWorkspace, FollowsTheLinkageTheHardwareReported) {
  FingerSpec spec = Hold().fingers.front();
  msg::FingerDescriptor d = MakeDescriptor(spec);
  const msg::FingerDescriptor scenario = d;
  spec.linkage.l1 *= 1.2;
  spec.linkage.l3 *= 1.2;
  const msg::FingerDescriptor expected = MakeDescriptor(spec);
  d.link_lengths[0] = spec.linkage.l1;  // as a board's identify answer would set them
  d.link_lengths[2] = spec.linkage.l3;
  FillWorkspace(&d);
  EXPECT_EQ(d.workspace_points, expected.workspace_points);
  EXPECT_EQ(d.workspace_centre, expected.workspace_centre);
  EXPECT_EQ(d.workspace_x, expected.workspace_x);
  EXPECT_EQ(d.workspace_y, expected.workspace_y);
  EXPECT_NE(d.workspace_x, scenario.workspace_x) << "the scenario's workspace was kept";
  EXPECT_NO_THROW(ValidateDescriptor(d));
  msg::FingerDescriptor bad = d;
  bad.assembly_branch = 0;
  EXPECT_THROW(FillWorkspace(&bad), std::invalid_argument);
}

TEST(DescriptorValidation, HostileDescriptorsAreRefusedByWorldAndCoordinatorAlike) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Hostile cases[] = {
      {"workspace_grid 65535", [](auto& d) { d.workspace_grid = 65535; }, "workspace_grid"},
      {"workspace_rays 65535", [](auto& d) { d.workspace_rays = 65535; }, "workspace_rays"},
      {"link length 1e300", [](auto& d) { d.link_lengths[0] = 1e300; }, "l1"},
      {"link length NaN", [nan](auto& d) { d.link_lengths[1] = nan; }, "l2"},
      {"negative link length", [](auto& d) { d.link_lengths[2] = -0.05; }, "l3"},
      {"phantom id 4294967295", [](auto& d) { d.finger_id = 4294967295u; }, "finger_id"},
      {"endpoint mass 1e300", [](auto& d) { d.endpoint_mass = 1e300; }, "endpoint_mass"},
      {"max force 1e300", [](auto& d) { d.max_force = 1e300; }, "max_force"},
      {"torque limit 1e300", [](auto& d) { d.torque_max[0] = 1e300; }, "tau1_max"},
      {"base 1e300 m away", [](auto& d) { d.base_x = 1e300; }, "base_x"},
      {"33 workspace points", [](auto& d) { d.workspace_points = 33; }, "workspace_points"},
      {"unknown kind", [](auto& d) { d.kind = static_cast<msg::FingerKind>(77); }, "kind"},
  };
  for (const Hostile& h : cases) {
    msg::FingerDescriptor d = Good();
    h.spoil(d);
    try {
      ValidateDescriptor(d);
      ADD_FAILURE() << h.what << ": admitted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(h.field), std::string::npos)
          << h.what << ": " << e.what();
    }
    WorldStage world(Hold());
    CoordinatorStage coordinator(Hold());
    const auto start = std::chrono::steady_clock::now();
    EXPECT_FALSE(world.AddFinger(d)) << h.what;
    EXPECT_FALSE(coordinator.UpsertFinger(d)) << h.what;
    EXPECT_EQ(world.rejected(), 1u) << h.what;
    EXPECT_EQ(coordinator.rejected(), 1u) << h.what;
    EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(500))
        << h.what << ": refusing must not cost a workspace computation";
  }
}

}  // namespace
}  // namespace palm::hand
