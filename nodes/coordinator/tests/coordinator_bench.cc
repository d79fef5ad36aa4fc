#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "palm/coordinator/contact_force_qp.h"
#include "palm/coordinator/coordinator.h"

namespace palm::coordinator {
namespace {

std::vector<ContactInput> Ring(int n) {
  std::vector<ContactInput> c(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double th = 2.0 * M_PI * i / n + 0.1;
    c[i].id = i;
    c[i].normal = {std::cos(th), std::sin(th)};
    c[i].offset = 0.03 * c[i].normal;
  }
  return c;
}

// Warm-started QP with a slowly varying wrench, as in operation.
void BM_ContactForceQp(benchmark::State& state) {
  ContactForceQpSettings s;
  s.friction_coefficient = 0.8;
  ContactForceQp qp(s);
  const auto contacts = Ring(static_cast<int>(state.range(0)));
  std::vector<Eigen::Vector2d> f(contacts.size());
  int k = 0;
  double residual = 0.0;
  for (auto _ : state) {
    const double t = 0.005 * k++;
    const Eigen::Vector3d w(2.0 * std::sin(t), 9.81 + 3.0 * std::cos(t), 0.02 * std::sin(t));
    const QpResult r = qp.Solve(w, contacts, f);
    residual = std::max(residual, r.force_residual);
  }
  state.counters["max_force_residual_N"] = residual;
}
BENCHMARK(BM_ContactForceQp)->Arg(2)->Arg(3)->Arg(8);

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
  for (auto _ : state) {
    coordinator.Step(in, out);
    benchmark::DoNotOptimize(out.data());
  }
}
BENCHMARK(BM_CoordinatorStep)->Arg(3)->Arg(8);

}  // namespace
}  // namespace palm::coordinator

BENCHMARK_MAIN();
