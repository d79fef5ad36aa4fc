#pragma once

#include "palm/planner/types.h"

namespace palm::planner {

/// Outcome of one Plan() call. Plan() never throws; problems are reported here.
enum class PlannerStatus {
  kOk,            // a wrench was computed normally
  kNotConverged,  // iterative planner hit its iteration limit; best wrench returned
  kSolverFailed,  // the optimiser failed (line search/regularisation); fallback wrench returned
  kInvalidInput,  // NaN/Inf state, empty reference or null output; *out set to gravity comp.
};

/// Diagnostics of the last Plan() call.
struct PlannerDiagnostics {
  int iterations = 0;         // optimiser iterations (0 for non-iterative planners)
  double cost = 0.0;          // final cost (0 for non-iterative planners)
  double solve_time_s = 0.0;  // wall time of Plan() [s]
};

/// High-level controller: object state + reference -> wrench at the centre of mass.
class Planner {
 public:
  virtual ~Planner() = default;
  /// Computes the wrench for the current step. Allocates nothing and never throws.
  /// @param state measured object state (world frame).
  /// @param ref desired motion, ref.points[0] at the current step (see Reference).
  /// @param out the wrench (Fx, Fy, Mz) [N, N, N m]; must not be null.
  virtual PlannerStatus Plan(const ObjectState& state, const Reference& ref, Wrench* out) = 0;
  /// Forgets internal memory (previous error, warm start).
  virtual void Reset() = 0;
  /// Diagnostics of the last Plan() call.
  virtual const PlannerDiagnostics& diagnostics() const = 0;
};

}  // namespace palm::planner
