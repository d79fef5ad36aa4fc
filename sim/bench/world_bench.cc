// Benchmarks of World::Step() with n fingers holding an object (all in contact).
// Each call of World::Step() is timed on its own (palm/bench/measure.h): p50_us, p99_us, max_us and
// allocs_per_iter are user counters; the grasp controller that feeds the step runs outside the
// measured call (its own cost is BM_GraspControllerOnly).
#include <benchmark/benchmark.h>

#include <cmath>

#include "grasp_fixture.h"
#include "palm/bench/measure.h"
#include "palm/sim/object_shape.h"

namespace palm::sim {
namespace {

using palm::bench::CallStats;

void BM_WorldStepGrasp(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  CallStats stats(state);
  for (auto _ : state) {
    testing::ApplyGraspForces(world, 3.0);
    stats.Measure([&] { world.Step(); });
    benchmark::DoNotOptimize(world.object());
  }
  stats.Publish();
  int in_contact = 0;
  for (const FingerState& f : world.fingers()) in_contact += f.in_contact ? 1 : 0;
  state.counters["in_contact"] = in_contact;
}
BENCHMARK(BM_WorldStepGrasp)->Arg(2)->Arg(3)->Arg(4)->Arg(8)->Arg(12)->Arg(16);

// Same with half the fingers commanded through joint torques (adds the Jacobian map).
void BM_WorldStepGraspTorques(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  CallStats stats(state);
  for (auto _ : state) {
    testing::ApplyGraspForces(world, 3.0, /*via_torques=*/true);
    stats.Measure([&] { world.Step(); });
    benchmark::DoNotOptimize(world.object());
  }
  stats.Publish();
}
BENCHMARK(BM_WorldStepGraspTorques)->Arg(8);

// The test grasp controller alone (not part of World::Step()).
void BM_GraspControllerOnly(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  World world = testing::MakeGraspWorld(n, ShapeConfig{}, 3.0);
  world.Step();
  CallStats stats(state);
  for (auto _ : state) {
    stats.Measure([&] { testing::ApplyGraspForces(world, 3.0); });
    benchmark::DoNotOptimize(world.fingers().data());
  }
  stats.Publish();
}
BENCHMARK(BM_GraspControllerOnly)->Arg(8);

// One closest-point query on the default circle's spline (128 knots: a 256-point coarse search,
// then Newton), from points around the object: what the coordinator asks twice per finger and
// cycle.
void BM_ClosestPoint(benchmark::State& state) {
  const ObjectShape shape = ObjectShape::FromConfig(ShapeConfig{});
  CallStats stats(state);
  int i = 0;
  for (auto _ : state) {
    const double a = 0.37 * (i++ % 17);
    const Eigen::Vector2d p(0.06 * std::cos(a), 0.055 * std::sin(a));
    stats.Measure([&] { benchmark::DoNotOptimize(shape.ClosestPoint(p)); });
  }
  stats.Publish();
}
BENCHMARK(BM_ClosestPoint);

BENCHMARK(palm::bench::BM_ClockOverhead);

}  // namespace
}  // namespace palm::sim

BENCHMARK_MAIN();
