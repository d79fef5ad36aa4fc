#include "palm/coordinator/contact_force_qp.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

namespace palm::coordinator {
namespace {

void Fail(const std::string& what) {
  throw std::invalid_argument("ContactForceQpSettings: " + what);
}

// Tangent of an outward normal (normal turned counter-clockwise).
Eigen::Vector2d TangentOf(const Eigen::Vector2d& n) {
  return {-n.y(), n.x()};
}

constexpr double kNormEpsilon = 1e-6;  // [N], smooths the norm at f = 0

}  // namespace

void ContactForceQpSettings::Validate() const {
  if (max_fingers < 1 || max_fingers > kMaxFingers) {
    Fail("max_fingers must be in [1, " + std::to_string(kMaxFingers) + "]");
  }
  if (!(regularization >= 0.0 && std::isfinite(regularization))) {
    Fail("regularization must be finite and >= 0");
  }
  if (!wrench_weights.allFinite() || !(wrench_weights.array() > 0.0).all()) {
    Fail("wrench_weights must be finite and > 0");
  }
  if (!(min_normal_force >= 0.0 && std::isfinite(min_normal_force))) {
    Fail("min_normal_force must be finite and >= 0");
  }
  if (!(friction_coefficient > 0.0)) Fail("friction_coefficient must be > 0 (inf: no limit)");
  if (!(residual_tolerance > 0.0)) Fail("residual_tolerance must be > 0");
  if (!(constraint_tolerance > 0.0)) Fail("constraint_tolerance must be > 0");
  if (!(relative_tolerance > 0.0)) Fail("relative_tolerance must be > 0");
  if (max_evaluations < 1) Fail("max_evaluations must be >= 1");
  if (max_iterations < 1) Fail("max_iterations must be >= 1");
  if (solver != QpSolver::kActiveSet && solver != QpSolver::kSlsqp) Fail("solver is unknown");
}

ContactForceQp::ContactForceQp(const ContactForceQpSettings& settings) : settings_(settings) {
  settings_.Validate();
  friction_ = std::isfinite(settings_.friction_coefficient);
  // Push-only, the force bound, and two friction-cone sides when mu is finite.
  constraints_per_finger_ = friction_ ? 4 : 2;
  if (settings_.solver != QpSolver::kSlsqp) return;  // the active-set solver needs no NLopt
  const int max_n = settings_.max_fingers;
  x_.assign(static_cast<std::size_t>(2 * max_n), 0.0);
  tolerances_.assign(static_cast<std::size_t>(constraints_per_finger_ * max_n),
                     settings_.constraint_tolerance);
  for (int n = 1; n <= max_n; ++n) {
    nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(2 * n));
    if (opt == nullptr) throw std::runtime_error("ContactForceQp: nlopt_create failed");
    problems_.push_back(opt);
    const bool ok =
        nlopt_set_min_objective(opt, &ContactForceQp::Objective, this) == NLOPT_SUCCESS &&
        nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(constraints_per_finger_ * n),
                                         &ContactForceQp::Constraints, this,
                                         tolerances_.data()) == NLOPT_SUCCESS &&
        nlopt_set_ftol_rel(opt, settings_.relative_tolerance) == NLOPT_SUCCESS &&
        nlopt_set_xtol_rel(opt, settings_.relative_tolerance) == NLOPT_SUCCESS &&
        nlopt_set_maxeval(opt, settings_.max_evaluations) == NLOPT_SUCCESS;
    if (!ok) throw std::runtime_error("ContactForceQp: configuring NLopt SLSQP failed");
  }
}

ContactForceQp::~ContactForceQp() {
  for (nlopt_opt opt : problems_) nlopt_destroy(opt);
}

double ContactForceQp::Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* self = static_cast<ContactForceQp*>(data);
  ++self->evaluations_;
  const int fingers = static_cast<int>(n / 2);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  double reg = 0.0;
  for (int i = 0; i < fingers; ++i) {
    const double fx = x[2 * i];
    const double fy = x[2 * i + 1];
    const Eigen::Vector2d& d = self->contacts_[i].offset;
    w += Eigen::Vector3d(fx, fy, -fx * d.y() + fy * d.x());
    reg += fx * fx + fy * fy;
  }
  const Eigen::Vector3d r = self->wrench_ - w;
  const Eigen::Vector3d wr = self->settings_.wrench_weights.cwiseProduct(r);
  const double lambda = self->settings_.regularization;
  if (grad != nullptr) {
    for (int i = 0; i < fingers; ++i) {
      const Eigen::Vector2d& d = self->contacts_[i].offset;
      grad[2 * i] = -2.0 * (wr.x() - wr.z() * d.y()) + 2.0 * lambda * x[2 * i];
      grad[2 * i + 1] = -2.0 * (wr.y() + wr.z() * d.x()) + 2.0 * lambda * x[2 * i + 1];
    }
  }
  return r.dot(wr) + lambda * reg;
}

void ContactForceQp::Constraints(unsigned m, double* result, unsigned n, const double* x,
                                 double* grad, void* data) {
  auto* self = static_cast<ContactForceQp*>(data);
  const int fingers = static_cast<int>(n / 2);
  const int per = self->constraints_per_finger_;
  if (grad != nullptr) std::fill(grad, grad + static_cast<std::size_t>(m) * n, 0.0);
  const double mu = self->settings_.friction_coefficient;
  for (int i = 0; i < fingers; ++i) {
    const Eigen::Vector2d f(x[2 * i], x[2 * i + 1]);
    const ContactInput& c = self->contacts_[i];
    const Eigen::Vector2d t = TangentOf(c.normal);
    const double fn = f.dot(c.normal);
    const double ft = f.dot(t);
    const int row = per * i;
    // (1) push only: n.f + f_min <= 0.
    result[row] = fn + self->min_normal_[i];
    // (2) force bound: sqrt(||f||^2 + eps^2) - fmax <= 0. (The squared form has a vanishing
    // gradient near f = 0, which leaves the SLSQP linearisation blind to the bound.)
    const double fmax = c.max_force;
    const double norm = std::sqrt(f.squaredNorm() + kNormEpsilon * kNormEpsilon);
    result[row + 1] = std::isfinite(fmax) ? norm - fmax : -1.0;
    if (grad != nullptr) {
      double* g0 = grad + static_cast<std::size_t>(row) * n;
      g0[2 * i] = c.normal.x();
      g0[2 * i + 1] = c.normal.y();
      if (std::isfinite(fmax)) {
        double* g1 = g0 + n;
        g1[2 * i] = f.x() / norm;
        g1[2 * i + 1] = f.y() / norm;
      }
    }
    if (per == 4) {
      // (3, 4) friction cone: +-t.f + mu n.f <= 0.
      result[row + 2] = ft + mu * fn;
      result[row + 3] = -ft + mu * fn;
      if (grad != nullptr) {
        double* g2 = grad + static_cast<std::size_t>(row + 2) * n;
        double* g3 = g2 + n;
        g2[2 * i] = t.x() + mu * c.normal.x();
        g2[2 * i + 1] = t.y() + mu * c.normal.y();
        g3[2 * i] = -t.x() + mu * c.normal.x();
        g3[2 * i + 1] = -t.y() + mu * c.normal.y();
      }
    }
  }
}

void ContactForceQp::Project(int i, Eigen::Vector2d* f) const {
  const ContactInput& c = contacts_[i];
  const Eigen::Vector2d t = TangentOf(c.normal);
  double fn = std::min(f->dot(c.normal), -min_normal_[i]);
  double ft = f->dot(t);
  if (friction_) {
    const double limit = settings_.friction_coefficient * (-fn);
    ft = std::clamp(ft, -limit, limit);
  }
  Eigen::Vector2d p = fn * c.normal + ft * t;
  if (std::isfinite(c.max_force) && p.norm() > c.max_force) p *= c.max_force / p.norm();
  *f = p;
}

double ContactForceQp::MaxViolation(int n, const double* x) const {
  double v = 0.0;
  const double mu = settings_.friction_coefficient;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d f(x[2 * i], x[2 * i + 1]);
    const ContactInput& c = contacts_[i];
    const double fn = f.dot(c.normal);
    v = std::max(v, fn + min_normal_[i]);
    if (std::isfinite(c.max_force)) v = std::max(v, f.norm() - c.max_force);
    if (friction_) v = std::max(v, std::abs(f.dot(TangentOf(c.normal))) + mu * fn);
  }
  return v;
}

bool ContactForceQp::SolveSlsqp(int n, std::span<Eigen::Vector2d> forces, QpResult* result) {
  for (int i = 0; i < n; ++i) {
    // Initial guess: previous force of the same finger, else the minimum squeeze.
    Eigen::Vector2d f0 = -std::max(min_normal_[i], 1e-3) * contacts_[i].normal;
    if (settings_.warm_start) {
      for (int j = 0; j < warm_count_; ++j) {
        if (warm_ids_[j] == contacts_[i].id) {
          f0 = warm_forces_[j];
          break;
        }
      }
    }
    Project(i, &f0);
    x_[2 * i] = f0.x();
    x_[2 * i + 1] = f0.y();
  }

  evaluations_ = 0;
  double value = 0.0;
  const nlopt_result code = nlopt_optimize(problems_[n - 1], x_.data(), &value);
  result->nlopt_code = static_cast<int>(code);
  result->iterations = evaluations_;
  bool finite = true;
  for (int k = 0; k < 2 * n; ++k) finite = finite && std::isfinite(x_[k]);
  const bool feasible = finite && MaxViolation(n, x_.data()) <= 1e-6;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector2d f =
        finite ? Eigen::Vector2d(x_[2 * i], x_[2 * i + 1]) : Eigen::Vector2d::Zero();
    Project(i, &f);  // removes constraint-tolerance-sized violations (or worse, on failure)
    forces[i] = f;
  }
  return feasible && (code > 0 || code == NLOPT_ROUNDOFF_LIMITED);
}

QpResult ContactForceQp::Solve(const Eigen::Vector3d& wrench,
                               std::span<const ContactInput> contacts,
                               std::span<Eigen::Vector2d> forces) {
  const auto start = std::chrono::steady_clock::now();
  QpResult result;
  auto finish = [&]() {
    result.solve_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  };
  const int n = static_cast<int>(contacts.size());
  bool valid = wrench.allFinite() && n <= settings_.max_fingers && forces.size() >= contacts.size();
  for (int i = 0; valid && i < n; ++i) {
    const ContactInput& c = contacts[i];
    valid = c.offset.allFinite() && c.normal.allFinite() && c.normal.norm() > 1e-9 &&
            !std::isnan(c.max_force) && c.max_force > 0.0;
  }
  if (!valid) {
    for (std::size_t i = 0; i < std::min(forces.size(), contacts.size()); ++i) forces[i].setZero();
    result.status = QpStatus::kInvalidInput;
    return finish();
  }
  if (n == 0) {
    result.status = QpStatus::kNoContacts;
    result.residual = wrench.norm();
    result.force_residual = wrench.head<2>().norm();
    result.moment_residual = std::abs(wrench.z());
    Reset();
    return finish();
  }

  n_ = n;
  wrench_ = wrench;
  for (int i = 0; i < n; ++i) {
    contacts_[i] = contacts[i];
    contacts_[i].normal.normalize();
    min_normal_[i] = std::min(settings_.min_normal_force, 0.5 * contacts_[i].max_force);
  }
  const bool solved = settings_.solver == QpSolver::kSlsqp ? SolveSlsqp(n, forces, &result)
                                                           : SolveActiveSet(n, forces, &result);
  Eigen::Vector3d w = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& d = contacts_[i].offset;
    const Eigen::Vector2d& f = forces[i];
    w += Eigen::Vector3d(f.x(), f.y(), -f.x() * d.y() + f.y() * d.x());
  }
  const Eigen::Vector3d r = wrench - w;
  result.wrench = w;
  result.residual = r.norm();
  result.force_residual = r.head<2>().norm();
  result.moment_residual = std::abs(r.z());
  if (!solved) {
    result.status = QpStatus::kSolverFailed;
  } else {
    result.status = result.residual <= settings_.residual_tolerance
                        ? QpStatus::kOk
                        : QpStatus::kWrenchNotAchievable;
  }
  warm_count_ = n;
  for (int i = 0; i < n; ++i) {
    warm_ids_[i] = contacts_[i].id;
    warm_forces_[i] = forces[i];
  }
  return finish();
}

}  // namespace palm::coordinator
