#pragma once

#include "palm/planner/ilqg.h"
#include "palm/planner/object_model.h"
#include "palm/planner/planner.h"

namespace palm::planner {

/// Settings of IlqgPlanner.
struct IlqgPlannerSettings {
  int horizon = 10;             // MPC horizon in steps of ObjectParams::dt (paper: 10), >= 1
  TrackingCostWeights weights;  // tracking cost
  IlqgSettings solver;          // iLQG iterations, tolerances, regularisation, line search
  bool warm_start = true;       // shift the last solution by one step; false: restart from u_ff

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Model-predictive iLQG on the object model (ObjectDynamics + TrackingCost). Each Plan() copies
/// the reference window, shifts the previous control sequence (warm start), runs iLQG from the
/// measured state and returns u_0. Allocates nothing after construction.
class IlqgPlanner final : public Planner {
 public:
  using Solver = IlqgSolver<kObjectStateSize, kObjectControlSize>;

  /// Throws std::invalid_argument if `params` or `settings` are invalid.
  IlqgPlanner(const ObjectParams& params, const IlqgPlannerSettings& settings);

  PlannerStatus Plan(const ObjectState& state, const Reference& ref, Wrench* out) override;
  void Reset() override { has_solution_ = false; }
  const PlannerDiagnostics& diagnostics() const override { return diagnostics_; }

  /// Full iLQG result of the last Plan() (status, iterations, costs).
  const IlqgResult& last_result() const { return last_result_; }
  /// The solver (planned controls, predicted states, gains).
  const Solver& solver() const { return solver_; }

 private:
  ObjectParams params_;
  IlqgPlannerSettings settings_;
  ObjectDynamics dynamics_;
  TrackingCost cost_;
  Solver solver_;
  bool has_solution_ = false;
  IlqgResult last_result_;
  PlannerDiagnostics diagnostics_;
};

}  // namespace palm::planner
