#pragma once

// Contact-force distribution (paper eq. 13): for the fingers in contact, forces f_i minimising
//   (w_ref - sum_i G_i f_i)' W (w_ref - sum_i G_i f_i) + lambda sum_i ||f_i||^2,
//   G_i = [1 0; 0 1; -d_y d_x]   (f_i -> (fx, fy, -fx d_y + fy d_x)),
// subject to, per finger,  f_i . n_i <= -f_min  (push only),  |f_t| <= mu |f_n| (two linear
// constraints, when mu is finite) and ||f_i|| <= f_max,i (when finite). Solved by NLopt's SLSQP
// with analytic gradients, warm-started per finger id from the previous call.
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

/// Settings of ContactForceQp; every field has a default.
struct ContactForceQpSettings {
  int max_fingers = kMaxFingers;  // contacts the solver is sized for, 1..kMaxFingers
  double regularization = 1e-5;   // lambda [-] (small: it biases the wrench residual), >= 0
  Eigen::Vector3d wrench_weights{1.0, 1.0, 100.0};  // W diagonal on (Fx, Fy, Mz) [1, 1, 1/m^2]
  double min_normal_force = 0.0;  // f_min [N]: minimum squeeze into the surface, >= 0
  double friction_coefficient = std::numeric_limits<double>::infinity();  // mu; inf = sticky
  double residual_tolerance = 1e-3;    // ||w_ref - w|| [N, N m] above which kWrenchNotAchievable
  double constraint_tolerance = 1e-9;  // NLopt constraint tolerance [N]
  double relative_tolerance = 1e-9;    // NLopt ftol_rel / xtol_rel
  int max_evaluations = 400;           // NLopt evaluation limit per solve, >= 1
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
  kSolverFailed,         // NLopt failed; forces are a feasible fallback (projected LS)
  kInvalidInput,         // NaN/Inf input, too many contacts, or output span too small
};

/// Diagnostics of one solve.
struct QpResult {
  QpStatus status = QpStatus::kOk;
  int iterations = 0;            // objective evaluations
  double residual = 0.0;         // ||w_ref - sum G_i f_i|| (unweighted) [N and N m mixed]
  double force_residual = 0.0;   // ||(Fx, Fy) error|| [N]
  double moment_residual = 0.0;  // |Mz error| [N m]
  Eigen::Vector3d wrench = Eigen::Vector3d::Zero();  // achieved sum G_i f_i
  double solve_time_s = 0.0;
  int nlopt_code = 0;  // raw nlopt_result
};

/// The QP solver. Construction builds one NLopt problem per contact count (allocates); Solve()
/// reuses palm's own buffers (NLopt's SLSQP still allocates its internal workspace per call).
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

  /// Forgets warm-start forces.
  void Reset() { warm_count_ = 0; }
  const ContactForceQpSettings& settings() const { return settings_; }

 private:
  static double Objective(unsigned n, const double* x, double* grad, void* data);
  static void Constraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                          void* data);
  void Project(int i, Eigen::Vector2d* f) const;
  double MaxViolation(int n, const double* x) const;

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
};

}  // namespace palm::coordinator
