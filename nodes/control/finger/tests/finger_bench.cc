// Benchmarks of the finger level. Each call is timed on its own (palm/bench/measure.h): p50_us,
// p99_us, max_us and allocs_per_iter are user counters.
#include <benchmark/benchmark.h>

#include "palm/bench/measure.h"
#include "palm/finger/bounded_newton.h"
#include "palm/finger/finger_controller.h"

namespace palm::finger {
namespace {

using palm::bench::CallStats;

// Saturated (the harder case: the unconstrained torque is outside the box) and interior.
void BM_BoundedNewton(benchmark::State& state) {
  BoundedNewton solver;
  Eigen::Matrix2d j;
  j << 0.1, 0.08, -0.02, 0.1;
  const Eigen::Vector2d lo(-1.0, -1.0), hi(1.0, 1.0);
  Eigen::Vector2d f =
      state.range(0) != 0 ? Eigen::Vector2d(30.0, -10.0) : Eigen::Vector2d(2.0, -1.0);
  Eigen::Vector2d warm = Eigen::Vector2d::Zero();
  CallStats stats(state);
  for (auto _ : state) {
    benchmark::DoNotOptimize(f);
    stats.Measure([&] {
      const BoundedNewtonResult r = solver.Solve(j, f, lo, hi, warm);
      benchmark::DoNotOptimize(r);
    });
  }
  stats.Publish();
}
BENCHMARK(BM_BoundedNewton)->ArgName("saturated")->Arg(1)->Arg(0);

void BM_FingerControllerStep(benchmark::State& state) {
  FingerController controller;
  FingerControlInput in;
  in.jacobian << 0.1, 0.02, -0.03, 0.09;
  in.force_desired = {2.0, 3.0};
  CallStats stats(state);
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    stats.Measure([&] {
      const FingerControlOutput out = controller.Step(in);
      benchmark::DoNotOptimize(out);
    });
  }
  stats.Publish();
}
BENCHMARK(BM_FingerControllerStep);

BENCHMARK(palm::bench::BM_ClockOverhead);

}  // namespace
}  // namespace palm::finger

BENCHMARK_MAIN();
