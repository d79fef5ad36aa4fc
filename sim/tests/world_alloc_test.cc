// Verifies that World::Step() performs no heap allocation, with a counting global operator new
// (replaces the allocation functions for this whole test binary).
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "grasp_fixture.h"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  std::free(p);
}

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
  const long before = g_allocations.load();
  for (int i = 0; i < 200; ++i) {
    testing::ApplyGraspForces(world, 3.0, /*via_torques=*/true);
    world.Step();
  }
  EXPECT_EQ(g_allocations.load() - before, 0);
  int in_contact = 0;
  for (const FingerState& f : world.fingers()) in_contact += f.in_contact ? 1 : 0;
  EXPECT_EQ(in_contact, 8);
}

TEST(WorldAllocationTest, CounterWorks) {
  const long before = g_allocations.load();
  static int* volatile sink = nullptr;
  sink = new int(3);
  delete sink;
  EXPECT_EQ(g_allocations.load() - before, 1);
}

}  // namespace
}  // namespace palm::sim
