#include <benchmark/benchmark.h>

#include "palm/finger/bounded_newton.h"
#include "palm/finger/finger_controller.h"

namespace palm::finger {
namespace {

// Saturated case (the harder one): the unconstrained torque is outside the box.
void BM_BoundedNewtonSaturated(benchmark::State& state) {
  BoundedNewton solver;
  Eigen::Matrix2d j;
  j << 0.1, 0.08, -0.02, 0.1;
  const Eigen::Vector2d lo(-1.0, -1.0), hi(1.0, 1.0);
  Eigen::Vector2d f(30.0, -10.0);
  Eigen::Vector2d warm = Eigen::Vector2d::Zero();
  for (auto _ : state) {
    benchmark::DoNotOptimize(f);
    const BoundedNewtonResult r = solver.Solve(j, f, lo, hi, warm);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_BoundedNewtonSaturated);

void BM_FingerControllerStep(benchmark::State& state) {
  FingerController controller;
  FingerControlInput in;
  in.jacobian << 0.1, 0.02, -0.03, 0.09;
  in.force_desired = {2.0, 3.0};
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const FingerControlOutput out = controller.Step(in);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_FingerControllerStep);

}  // namespace
}  // namespace palm::finger

BENCHMARK_MAIN();
