#pragma once

// Contact-force distribution (paper eq. 13): for the fingers in contact, forces f_i minimising
//   (w_ref - sum_i G_i f_i)' W (w_ref - sum_i G_i f_i) + lambda sum_i ||f_i||^2,
//   G_i = [1 0; 0 1; -d_y d_x]   (f_i -> (fx, fy, -fx d_y + fy d_x)),
// subject to, per finger,  f_i . n_i <= -f_min  (push only),  |f_t| <= mu |f_n| (two linear
// constraints, when mu is finite) and ||f_i|| <= f_max,i (when finite). Each finger's feasible set
// C_i is a 2-D convex set (half-plane, cone and disk), never empty (f_min is capped at f_max/2).
//
// Two solvers (ContactForceQpSettings::solver):
//
// kActiveSet (default), palm's own. The fingers are coupled only through the 3-D wrench, so the
// problem has a 3-D dual. With z = W r / lambda (r = w_ref - sum G_i f_i, the weighted residual),
// optimality is exactly
//   f_i = Proj_Ci(G_i' z) for every finger,  and  F(z) = w_ref - sum_i G_i f_i - lambda W^-1 z = 0,
// and F is (half) the gradient of a strongly concave dual function theta(z). The solver is a
// semismooth Newton method on F, i.e. a primal-dual active-set method: each step fixes, for every
// finger at once, which boundary piece of C_i its projection
// lies on (none, a line, a vertex, the disk arc) and solves the resulting equality-constrained
// problem exactly through its 3x3 dual system  (lambda W^-1 + sum_i G_i P_i G_i') dz = F, where P_i
// is the Jacobian of the projection (I, a rank-1 projector, or 0; on the arc R/|p| times the
// tangent projector, so the disk is treated exactly, not by a polygon). One iteration costs O(n):
// n closed-form 2-D projections and a 3x3 solve. Once the active pieces are right and no disk is
// active, the next step is exact; with an active disk convergence is quadratic. Every iterate is
// primal feasible (the forces are projections), so a stopped solve still returns feasible forces.
// Globalisation: the full step is taken unless it overshoots the maximum of theta along it (its
// derivative 2 F.dz turns clearly negative, e.g. a finger jumping to the opposite vertex); then
// regula falsi on that derivative finds a point near the maximum along the step. The derivative
// is used rather than theta because theta is a sum of large terms (|z| ~ |W r| / lambda).
// Accuracy: forces to roundoff of G_i' z (about 1e-16 |W r| / lambda; 1e-10 N for r ~ 10 N and
// lambda = 1e-5); constraints hold to roundoff of f.
// Warm start: the previous z (it determines every finger's force, and stays meaningful when
// fingers come and go), kept if its dual value beats the unconstrained start.
// lambda = 0 (or below kDualFloor * (W_x + W_y) / 2) makes the dual degenerate: the solver then
// runs proximal-point iterations  f^{k+1} = argmin J(f) + lambda_p ||f - f^k||^2  from f^0 = 0 with
// lambda + lambda_p = the floor, each solved as above. They converge to a minimiser of the
// unregularised problem (the first iterate is the floor-regularised, nearly minimum-norm one).
// Allocation-free after construction (fixed arrays of kMaxFingers).
// Why not a primal active-set method on the 2n forces: it changes one constraint per iteration
// (many iterations when all fingers switch, e.g. on a new finger set), needs an outer
// linearisation loop for the disk, and a null-space treatment of the singular Hessian; the dual
// has three variables whatever n is.
//
// kSlsqp: NLopt's SLSQP with analytic gradients, warm-started per finger id from the previous
// call (allocates its workspace inside every solve).
//
// All vectors world-aligned, SI units; f_i is the force the finger applies ON the object.

#include <nlopt.h>

#include <Eigen/Core>
#include <array>
#include <limits>
#include <span>
#include <vector>

namespace palm::coordinator {

/// Largest supported number of simultaneous contacts.
inline constexpr int kMaxFingers = 16;

/// Active-set solver: regularisation floor relative to (W_x + W_y) / 2, below which lambda is
/// handled by proximal-point iterations (see the file comment).
inline constexpr double kDualFloor = 1e-5;

/// Which algorithm ContactForceQp runs (see the file comment).
enum class QpSolver {
  kActiveSet,  // palm's own semismooth-Newton / primal-dual active-set solver on the 3-D dual
  kSlsqp,      // NLopt SLSQP
};

/// Settings of ContactForceQp; every field has a default.
struct ContactForceQpSettings {
  QpSolver solver = QpSolver::kActiveSet;
  int max_fingers = kMaxFingers;  // contacts the solver is sized for, 1..kMaxFingers
  double regularization = 1e-5;   // lambda [-] (small: it biases the wrench residual), >= 0
  Eigen::Vector3d wrench_weights{1.0, 1.0, 100.0};  // W diagonal on (Fx, Fy, Mz) [1, 1, 1/m^2]
  double min_normal_force = 0.0;  // f_min [N]: minimum squeeze into the surface, >= 0
  double friction_coefficient = std::numeric_limits<double>::infinity();  // mu; inf = sticky
  double residual_tolerance = 1e-3;    // ||w_ref - w|| [N, N m] above which kWrenchNotAchievable
  double constraint_tolerance = 1e-9;  // SLSQP: NLopt constraint tolerance [N]
  double relative_tolerance = 1e-9;    // SLSQP: NLopt ftol_rel / xtol_rel
  int max_evaluations = 400;           // SLSQP: NLopt evaluation limit per solve, >= 1
  int max_iterations = 50;             // active set: Newton steps per solve (per proximal
                                       // iteration when lambda is below the floor), >= 1
  bool warm_start = true;              // start from the previous forces of the same finger ids

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// One finger in contact.
struct ContactInput {
  int id = 0;                                                  // finger id (warm-start key)
  Eigen::Vector2d offset = Eigen::Vector2d::Zero();            // d_i: contact point minus CoM [m]
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();           // outward unit surface normal n_i
  double max_force = std::numeric_limits<double>::infinity();  // ||f_i|| bound [N], > 0
};

enum class QpStatus {
  kOk,                   // optimum found, residual within residual_tolerance
  kWrenchNotAchievable,  // optimum found, but the wrench is outside the reachable set
  kNoContacts,           // zero contacts: all-zero forces, residual = ||w_ref||
  kSolverFailed,         // solver failed or hit its limit; forces are feasible (a projection)
  kInvalidInput,         // NaN/Inf input, too many contacts, or output span too small
};

/// Diagnostics of one solve.
struct QpResult {
  QpStatus status = QpStatus::kOk;
  int iterations = 0;            // SLSQP: objective evaluations; active set: Newton steps
  double residual = 0.0;         // ||w_ref - sum G_i f_i|| (unweighted) [N and N m mixed]
  double force_residual = 0.0;   // ||(Fx, Fy) error|| [N]
  double moment_residual = 0.0;  // |Mz error| [N m]
  Eigen::Vector3d wrench = Eigen::Vector3d::Zero();  // achieved sum G_i f_i
  double solve_time_s = 0.0;
  int nlopt_code = 0;  // SLSQP: raw nlopt_result; active set: 0
};

/// The QP solver. Construction allocates (for kSlsqp: one NLopt problem per contact count).
/// With kActiveSet, Solve() allocates nothing; with kSlsqp, NLopt allocates its workspace per call.
class ContactForceQp {
 public:
  /// Throws std::invalid_argument if `settings` is invalid, std::runtime_error if NLopt fails.
  explicit ContactForceQp(const ContactForceQpSettings& settings = {});
  ~ContactForceQp();
  ContactForceQp(const ContactForceQp&) = delete;
  ContactForceQp& operator=(const ContactForceQp&) = delete;

  /// Distributes `wrench` over `contacts` (0..max_fingers); writes forces[i] for contacts[i].
  /// Never throws. `forces.size()` must be >= contacts.size().
  QpResult Solve(const Eigen::Vector3d& wrench, std::span<const ContactInput> contacts,
                 std::span<Eigen::Vector2d> forces);

  /// Forgets warm-start forces (and the active-set solver's dual point).
  void Reset() {
    warm_count_ = 0;
    has_warm_z_ = false;
  }
  const ContactForceQpSettings& settings() const { return settings_; }

 private:
  static double Objective(unsigned n, const double* x, double* grad, void* data);
  static void Constraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                          void* data);
  void Project(int i, Eigen::Vector2d* f) const;
  double MaxViolation(int n, const double* x) const;
  // Writes forces[0..n) for contacts_; returns false if not converged. Sets iterations.
  bool SolveSlsqp(int n, std::span<Eigen::Vector2d> forces, QpResult* result);
  bool SolveActiveSet(int n, std::span<Eigen::Vector2d> forces, QpResult* result);

  // Active-set solver: one finger's data in its local frame (u = -f.n >= 0 push, v = f.t).
  struct DualFinger {
    Eigen::Vector2d n = Eigen::Vector2d::UnitX();  // unit normal
    Eigen::Vector2d t = Eigen::Vector2d::UnitY();  // unit tangent
    Eigen::Vector3d gn = Eigen::Vector3d::Zero();  // G n
    Eigen::Vector3d gt = Eigen::Vector3d::Zero();  // G t
    double gsize = 1.0;                            // a bound of |G| (1 + |d_x| + |d_y|)
    double m = 0.0;                                // minimum push u >= m
    bool cone = false;                             // |v| <= mu u applies
    bool disk = false;                             // u^2 + v^2 <= r^2 applies
    bool cone_edges = false;                       // the cone sides reach inside the disk
    double mu = 0.0, r = 0.0, r2 = 0.0;
    double vm = 0.0;                      // half-length of the u = m side
    double eu = 0.0, ev = 0.0;            // unit direction of the upper cone side
    double edge_len = 0.0;                // length of a cone side inside the disk
    double cos_arc = 0.0, sin_arc = 0.0;  // end angle of the feasible arc
    double cu = 0.0, cv = 0.0;            // proximal shift of the projected point (local)
    // Projection of the current point: force (u, v), Jacobian s * e e' (kind 1), I (0) or 0 (2).
    double u = 0.0, v = 0.0;
    int kind = 0;
    double ju = 0.0, jv = 0.0, js = 0.0;
  };
  // Projects the local point (a, b) onto finger d's set: writes d->u, v, kind, ju, jv, js.
  static void ProjectDual(double a, double b, DualFinger* d);
  // The dual at one point z.
  struct DualPoint {
    double theta = 0.0;        // theta(z), up to a positive factor (maximised)
    double theta_scale = 0.0;  // sum of the magnitudes of its terms (for its roundoff)
    Eigen::Vector3d F = Eigen::Vector3d::Zero();      // w - sum G_i f_i - lambda W^-1 z (= 0 at z*)
    Eigen::Matrix3d H = Eigen::Matrix3d::Identity();  // -dF/dz (generalised), positive definite
    double scale = 1.0;  // sum of the magnitudes of the terms of F (for its roundoff)
  };
  // Evaluates the dual at z; updates the projections in dual_[0..n).
  void EvaluateDual(int n, double lambda_eff, const Eigen::Vector3d& z, DualPoint* out);

  ContactForceQpSettings settings_;
  bool friction_;
  int constraints_per_finger_;
  std::vector<nlopt_opt> problems_;  // index n-1 for n contacts
  // Per-solve data read by the callbacks.
  int n_ = 0;
  Eigen::Vector3d wrench_ = Eigen::Vector3d::Zero();
  std::array<ContactInput, kMaxFingers> contacts_{};
  std::array<double, kMaxFingers> min_normal_{};
  int evaluations_ = 0;
  std::vector<double> x_;
  std::vector<double> tolerances_;
  // Warm start: previous ids and forces.
  std::array<int, kMaxFingers> warm_ids_{};
  std::array<Eigen::Vector2d, kMaxFingers> warm_forces_{};
  int warm_count_ = 0;
  // Active-set solver scratch and warm start.
  std::array<DualFinger, kMaxFingers> dual_{};
  std::array<Eigen::Vector2d, kMaxFingers> prox_{};
  Eigen::Vector3d warm_z_ = Eigen::Vector3d::Zero();
  bool has_warm_z_ = false;
};

}  // namespace palm::coordinator
