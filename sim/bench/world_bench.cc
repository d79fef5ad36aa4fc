// Benchmarks of World::Step() with n fingers holding an object (all in contact).
#include <benchmark/benchmark.h>

#include "grasp_fixture.h"

namespace palm::sim {
namespace {

void BM_WorldStepGrasp(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  for (auto _ : state) {
    testing::ApplyGraspForces(world, 3.0);
    world.Step();
    benchmark::DoNotOptimize(world.object());
  }
  int in_contact = 0;
  for (const FingerState& f : world.fingers()) in_contact += f.in_contact ? 1 : 0;
  state.counters["in_contact"] = in_contact;
}
BENCHMARK(BM_WorldStepGrasp)->Arg(2)->Arg(4)->Arg(8)->Arg(16);

// Same with half the fingers commanded through joint torques (adds the Jacobian map).
void BM_WorldStepGraspTorques(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  for (auto _ : state) {
    testing::ApplyGraspForces(world, 3.0, /*via_torques=*/true);
    world.Step();
    benchmark::DoNotOptimize(world.object());
  }
}
BENCHMARK(BM_WorldStepGraspTorques)->Arg(8);

// The test grasp controller alone, to subtract from the figures above.
void BM_GraspControllerOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  for (auto _ : state) {
    testing::ApplyGraspForces(world, 3.0);
    benchmark::DoNotOptimize(world.fingers().data());
  }
}
BENCHMARK(BM_GraspControllerOnly)->Arg(8);

}  // namespace
}  // namespace palm::sim

BENCHMARK_MAIN();
