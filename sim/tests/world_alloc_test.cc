// Verifies that World::Step() performs no heap allocation, with a counting global operator new
// (palm/bench/measure.h replaces the allocation functions for this whole test binary).
#include <gtest/gtest.h>

#include "grasp_fixture.h"
#include "palm/bench/measure.h"  // counts every heap allocation of this binary

namespace palm::sim {
namespace {

TEST(WorldAllocationTest, StepWithEightFingersInContactAllocatesNothing) {
  ShapeConfig box;
  box.kind = ShapeConfig::Kind::kRoundedRectangle;
  World world = testing::MakeGraspWorld(8, box, 3.0, 9.81, 1.0);
  // Half the fingers driven through joint torques, one free finger falling (free-flight path).
  FingerConfig free_finger;
  free_finger.initial_position = {0.3, 0.3};
  world.AddFinger(20, free_finger);
  ASSERT_TRUE(world.SetEndpointForce(20, {0.0, -1.0}));
  for (int i = 0; i < 5; ++i) world.Step();
  // With friction 1 the contacts slide, and after about 90 steps reach their linkages' limits
  // (limit contacts, some of which break): that path allocates nothing either.
  const long before = palm::bench::Allocations();
  int in_contact = 0;
  for (int i = 0; i < 200; ++i) {
    testing::ApplyGraspForces(world, 3.0, /*via_torques=*/true);
    world.Step();
    if (i == 80) {
      for (const FingerState& f : world.fingers()) in_contact += f.in_contact ? 1 : 0;
    }
  }
  EXPECT_EQ(palm::bench::Allocations() - before, 0);
  EXPECT_EQ(in_contact, 8);
  EXPECT_GT(world.limits().limit_contacts, 0u);
}

TEST(WorldAllocationTest, CounterWorks) {
  const long before = palm::bench::Allocations();
  static int* volatile sink = nullptr;
  sink = new int(3);
  delete sink;
  EXPECT_EQ(palm::bench::Allocations() - before, 1);
}

}  // namespace
}  // namespace palm::sim
