// Benchmarks of the coordinator level. Each call is timed on its own (palm/bench/measure.h):
// p50_us, p99_us, max_us and allocs_per_iter are user counters. NLopt's SLSQP allocates its own
// workspace inside every Solve(); allocs_per_iter reports that as it is (the active-set solver,
// the default, allocates nothing).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "palm/bench/measure.h"
#include "palm/coordinator/contact_force_qp.h"
#include "palm/coordinator/coordinator.h"
#include "palm/coordinator/force_field.h"
#include "palm/coordinator/workspace.h"
#include "ring_contacts.h"

namespace palm::coordinator {
namespace {

using palm::bench::CallStats;

void FingerCounts(benchmark::internal::Benchmark* b) {
  for (const int n : {2, 3, 4, 8, 16}) b->Arg(n);
}

// Warm-started QP with a slowly varying wrench, as in operation, for each solver
// (BM_ContactForceQp/active_set/<fingers>, BM_ContactForceQp/slsqp/<fingers>). "evaluations" is
// QpResult::iterations: objective evaluations for SLSQP, Newton steps for the active-set solver.
void BM_ContactForceQp(benchmark::State& state, QpSolver solver) {
  ContactForceQpSettings s;
  s.solver = solver;
  s.friction_coefficient = 0.8;
  ContactForceQp qp(s);
  const auto contacts = RingContacts(static_cast<int>(state.range(0)));
  std::vector<Eigen::Vector2d> f(contacts.size());
  int k = 0;
  double residual = 0.0;
  double iterations = 0.0;
  CallStats stats(state);
  for (auto _ : state) {
    const double t = 0.005 * k++;
    const Eigen::Vector3d w(2.0 * std::sin(t), 9.81 + 3.0 * std::cos(t), 0.02 * std::sin(t));
    QpResult r;
    stats.Measure([&] { r = qp.Solve(w, contacts, f); });
    residual = std::max(residual, r.force_residual);
    iterations += r.iterations;
  }
  stats.Publish();
  state.counters["max_force_residual_N"] = residual;
  state.counters["evaluations"] = iterations / std::max(1, k);
}
BENCHMARK_CAPTURE(BM_ContactForceQp, active_set, QpSolver::kActiveSet)->Apply(FingerCounts);
BENCHMARK_CAPTURE(BM_ContactForceQp, slsqp, QpSolver::kSlsqp)->Apply(FingerCounts);

// Without warm start (as on a new finger set): each solve starts from scratch.
void BM_ContactForceQpCold(benchmark::State& state, QpSolver solver) {
  ContactForceQpSettings s;
  s.solver = solver;
  s.friction_coefficient = 0.8;
  s.min_normal_force = 0.5;
  s.warm_start = false;
  ContactForceQp qp(s);
  auto contacts = RingContacts(static_cast<int>(state.range(0)));
  for (auto& c : contacts) c.max_force = 6.0;
  std::vector<Eigen::Vector2d> f(contacts.size());
  int k = 0;
  double iterations = 0.0;
  CallStats stats(state);
  for (auto _ : state) {
    const double t = 0.37 * k++;
    const Eigen::Vector3d w(4.0 * std::sin(t), 9.81 + 5.0 * std::cos(t), 0.1 * std::sin(2.0 * t));
    QpResult r;
    stats.Measure([&] { r = qp.Solve(w, contacts, f); });
    iterations += r.iterations;
  }
  stats.Publish();
  state.counters["evaluations"] = iterations / std::max(1, k);
}
BENCHMARK_CAPTURE(BM_ContactForceQpCold, active_set, QpSolver::kActiveSet)->Apply(FingerCounts);
BENCHMARK_CAPTURE(BM_ContactForceQpCold, slsqp, QpSolver::kSlsqp)->Apply(FingerCounts);

// One field evaluation per call, the finger moving slightly around `base`.
void TimeField(benchmark::State& state, const Workspace& ws, const Eigen::Vector2d& base) {
  const ForceField field;
  FieldInput in;
  in.normal = {1.0, 0.0};
  int k = 0;
  CallStats stats(state);
  for (auto _ : state) {
    in.position = base + Eigen::Vector2d(1e-4 * std::sin(0.01 * k), 1e-4 * std::cos(0.01 * k));
    ++k;
    benchmark::DoNotOptimize(in);
    stats.Measure([&] {
      const FieldOutput out = field.Evaluate(in, ws);
      benchmark::DoNotOptimize(out);
    });
  }
  stats.Publish();
}

// The force field (eqs. 14-17) for one finger, inside a disc workspace and outside it.
void BM_ForceField(benchmark::State& state) {
  const CircleWorkspace ws({0.03, 0.0}, 0.02);
  TimeField(state, ws,
            state.range(0) != 0 ? Eigen::Vector2d(0.06, 0.0) : Eigen::Vector2d(0.035, 0.005));
}
BENCHMARK(BM_ForceField)->ArgName("outside")->Arg(0)->Arg(1);

// The force field over a 12-vertex polygon workspace (the kind scenario fingers use).
void BM_ForceFieldPolygon(benchmark::State& state) {
  std::vector<Eigen::Vector2d> vertices;
  for (int i = 0; i < 12; ++i) {
    const double th = 2.0 * M_PI * i / 12;
    vertices.emplace_back(0.03 + 0.02 * std::cos(th), 0.02 * std::sin(th));
  }
  TimeField(state, PolygonWorkspace(vertices), Eigen::Vector2d(0.035, 0.005));
}
BENCHMARK(BM_ForceFieldPolygon);

// The whole coordinator step (QP, field, regrasp logic) with n fingers in contact.
void BM_CoordinatorStep(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  std::vector<CircleWorkspace> ws;
  std::vector<FingerInput> fingers(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double th = 2.0 * M_PI * i / n + 0.1;
    const Eigen::Vector2d p(0.03 * std::cos(th), 0.03 * std::sin(th));
    ws.emplace_back(p, 0.05);
  }
  for (int i = 0; i < n; ++i) {
    fingers[i].id = i;
    fingers[i].contact_normal = ws[i].centre().normalized();
    fingers[i].contact_point = ws[i].centre();
    fingers[i].position = ws[i].centre();
    fingers[i].in_contact = true;
    fingers[i].workspace = &ws[i];
  }
  Coordinator coordinator;
  std::vector<FingerCommand> out(fingers.size());
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.fingers = fingers;
  CallStats stats(state);
  for (auto _ : state) {
    stats.Measure([&] { coordinator.Step(in, out); });
    benchmark::DoNotOptimize(out.data());
  }
  stats.Publish();
}
BENCHMARK(BM_CoordinatorStep)->Arg(3)->Arg(8);

BENCHMARK(palm::bench::BM_ClockOverhead);

}  // namespace
}  // namespace palm::coordinator

BENCHMARK_MAIN();
