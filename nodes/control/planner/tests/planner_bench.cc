// Benchmarks of the planner level. Each Plan() call is timed on its own (palm/bench/measure.h):
// p50_us, p99_us, max_us and allocs_per_iter are user counters.
#include <benchmark/benchmark.h>

#include <cmath>

#include "circle_reference.h"
#include "palm/bench/measure.h"
#include "palm/planner/ilqg_planner.h"
#include "palm/planner/pd_planner.h"

namespace palm::planner {
namespace {

Reference MakeReference(double t0, int n, double dt) {
  return testing::CircleReference(t0, n, dt, 0.05, 1.0, 0.3);
}

// One MPC step in closed loop with the model (warm-started, as in operation).
void BM_IlqgPlanStep(benchmark::State& bench) {
  ObjectParams p;
  IlqgPlannerSettings settings;
  IlqgPlanner planner(p, settings);
  ObjectDynamics plant(p);
  ObjectVector s = ObjectVector::Zero();
  Reference ref = MakeReference(0.0, settings.horizon, p.dt);
  Wrench u;
  int k = 0;
  double iterations = 0.0;
  palm::bench::CallStats stats(bench);
  for (auto _ : bench) {
    bench.PauseTiming();
    ref = MakeReference(k * p.dt, settings.horizon, p.dt);
    ObjectState st;
    st.pose = s.head<3>();
    st.velocity = s.tail<3>();
    bench.ResumeTiming();
    stats.Measure([&] { planner.Plan(st, ref, &u); });
    bench.PauseTiming();
    iterations += planner.diagnostics().iterations;
    ObjectVector next;
    plant.Step(s, u, &next);
    s = next;
    ++k;
    bench.ResumeTiming();
  }
  stats.Publish();
  bench.counters["iterations"] = iterations / std::max(1, k);
}
BENCHMARK(BM_IlqgPlanStep);

void BM_PdPlanStep(benchmark::State& bench) {
  PdPlanner planner(ObjectParams{}, PdPlannerSettings{});
  const Reference ref = MakeReference(0.0, 0, 0.005);
  ObjectState st;
  Wrench u;
  palm::bench::CallStats stats(bench);
  for (auto _ : bench) {
    stats.Measure([&] { planner.Plan(st, ref, &u); });
    benchmark::DoNotOptimize(u);
  }
  stats.Publish();
}
BENCHMARK(BM_PdPlanStep);

BENCHMARK(palm::bench::BM_ClockOverhead);

}  // namespace
}  // namespace palm::planner

BENCHMARK_MAIN();
