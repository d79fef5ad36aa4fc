#include "palm/planner/ilqg_planner.h"

#include <chrono>
#include <stdexcept>

namespace palm::planner {

void IlqgPlannerSettings::Validate() const {
  if (horizon < 1) throw std::invalid_argument("IlqgPlannerSettings: horizon must be >= 1");
  weights.Validate();
  solver.Validate();
}

namespace {
const IlqgPlannerSettings& Validated(const IlqgPlannerSettings& s) {
  s.Validate();
  return s;
}
}  // namespace

IlqgPlanner::IlqgPlanner(const ObjectParams& params, const IlqgPlannerSettings& settings)
    : params_(params),
      settings_(Validated(settings)),
      dynamics_(params),
      cost_(params, settings.weights, settings.horizon),
      solver_(dynamics_, cost_, settings.horizon, settings.solver) {}

PlannerStatus IlqgPlanner::Plan(const ObjectState& state, const Reference& ref, Wrench* out) {
  const auto start = std::chrono::steady_clock::now();
  auto finish = [&](PlannerStatus status) {
    diagnostics_.iterations = last_result_.iterations;
    diagnostics_.cost = last_result_.cost;
    diagnostics_.solve_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return status;
  };
  if (out == nullptr) return finish(PlannerStatus::kInvalidInput);
  if (ref.points.empty() || !state.pose.allFinite() || !state.velocity.allFinite()) {
    *out = FeedforwardWrench(params_, Eigen::Vector3d::Zero());
    last_result_ = IlqgResult{};
    has_solution_ = false;
    return finish(PlannerStatus::kInvalidInput);
  }
  cost_.SetReference(ref);
  if (has_solution_ && settings_.warm_start) {
    solver_.ShiftControls();
    // The appended last control is the previous one; replace it by the new feed-forward.
    solver_.SetControl(settings_.horizon - 1, cost_.feedforward(settings_.horizon - 1));
  } else {
    for (int k = 0; k < settings_.horizon; ++k) solver_.SetControl(k, cost_.feedforward(k));
  }
  last_result_ = solver_.Solve(ToVector(state));
  PlannerStatus status = PlannerStatus::kOk;
  switch (last_result_.status) {
    case IlqgStatus::kConverged:
      break;
    case IlqgStatus::kMaxIterations:
      status = PlannerStatus::kNotConverged;
      break;
    case IlqgStatus::kLineSearchFailed:
    case IlqgStatus::kRegularizationFailed:
      status = PlannerStatus::kSolverFailed;
      break;
    case IlqgStatus::kNonFinite:
      status = PlannerStatus::kInvalidInput;
      break;
  }
  if (status == PlannerStatus::kInvalidInput) {
    *out = cost_.feedforward(0);
    has_solution_ = false;
  } else {
    *out = solver_.controls().front();
    has_solution_ = true;
  }
  return finish(status);
}

}  // namespace palm::planner
