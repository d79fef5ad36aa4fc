#include <benchmark/benchmark.h>

#include <cmath>

#include "circle_reference.h"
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
  for (auto _ : bench) {
    bench.PauseTiming();
    ref = MakeReference(k * p.dt, settings.horizon, p.dt);
    ObjectState st;
    st.pose = s.head<3>();
    st.velocity = s.tail<3>();
    bench.ResumeTiming();
    planner.Plan(st, ref, &u);
    bench.PauseTiming();
    iterations += planner.diagnostics().iterations;
    ObjectVector next;
    plant.Step(s, u, &next);
    s = next;
    ++k;
    bench.ResumeTiming();
  }
  bench.counters["iterations"] = iterations / std::max(1, k);
}
BENCHMARK(BM_IlqgPlanStep);

void BM_PdPlanStep(benchmark::State& bench) {
  PdPlanner planner(ObjectParams{}, PdPlannerSettings{});
  const Reference ref = MakeReference(0.0, 0, 0.005);
  ObjectState st;
  Wrench u;
  for (auto _ : bench) {
    planner.Plan(st, ref, &u);
    benchmark::DoNotOptimize(u);
  }
}
BENCHMARK(BM_PdPlanStep);

}  // namespace
}  // namespace palm::planner

BENCHMARK_MAIN();
