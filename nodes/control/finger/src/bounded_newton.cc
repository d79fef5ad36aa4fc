#include "palm/finger/bounded_newton.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace palm::finger {

void BoundedNewtonSettings::Validate() const {
  if (max_iterations < 1)
    throw std::invalid_argument("BoundedNewtonSettings: max_iterations must be >= 1");
  if (!(gradient_tolerance >= 0.0)) {
    throw std::invalid_argument("BoundedNewtonSettings: gradient_tolerance must be >= 0");
  }
  if (!(min_singular_value > 0.0)) {
    throw std::invalid_argument("BoundedNewtonSettings: min_singular_value must be > 0");
  }
  if (!(max_condition > 1.0))
    throw std::invalid_argument("BoundedNewtonSettings: max_condition must be > 1");
  if (!(damping > 0.0)) throw std::invalid_argument("BoundedNewtonSettings: damping must be > 0");
  if (!(armijo >= 0.0 && armijo < 1.0)) {
    throw std::invalid_argument("BoundedNewtonSettings: armijo must be in [0, 1)");
  }
  if (line_search_steps < 1) {
    throw std::invalid_argument("BoundedNewtonSettings: line_search_steps must be >= 1");
  }
}

BoundedNewton::BoundedNewton(const BoundedNewtonSettings& settings) : settings_(settings) {
  settings_.Validate();
}

BoundedNewtonResult BoundedNewton::Solve(const Eigen::Matrix2d& jacobian,
                                         const Eigen::Vector2d& force_desired,
                                         const Eigen::Vector2d& tau_min,
                                         const Eigen::Vector2d& tau_max,
                                         const Eigen::Vector2d& tau_initial) const {
  BoundedNewtonResult r;
  const bool box_ok =
      tau_min.allFinite() && tau_max.allFinite() && (tau_min.array() <= tau_max.array()).all();
  if (!jacobian.allFinite() || !force_desired.allFinite() || !box_ok) {
    r.status = BoundedNewtonStatus::kInvalidInput;
    r.tau = box_ok ? Eigen::Vector2d(Eigen::Vector2d::Zero().cwiseMax(tau_min).cwiseMin(tau_max))
                   : Eigen::Vector2d::Zero();
    return r;
  }
  auto project = [&](const Eigen::Vector2d& t) -> Eigen::Vector2d {
    return t.cwiseMax(tau_min).cwiseMin(tau_max);
  };

  // A = J^{-T}, or the damped inverse of J' when J is (near) singular.
  const Eigen::JacobiSVD<Eigen::Matrix2d> svd(jacobian);
  const double s_max = svd.singularValues()[0];
  const double s_min = svd.singularValues()[1];
  Eigen::Matrix2d a;
  const bool ill = s_min < settings_.min_singular_value || s_max > settings_.max_condition * s_min;
  if (ill) {
    const double l2 = settings_.damping * settings_.damping;
    a = (jacobian * jacobian.transpose() + l2 * Eigen::Matrix2d::Identity()).inverse() * jacobian;
  } else {
    a = jacobian.transpose().inverse();
  }
  const Eigen::Matrix2d h = a.transpose() * a;  // Hessian of 0.5 ||A tau - f||^2
  const Eigen::Vector2d b = a.transpose() * force_desired;
  auto objective = [&](const Eigen::Vector2d& t) {
    return 0.5 * (a * t - force_desired).squaredNorm();
  };

  Eigen::Vector2d tau = project(tau_initial.allFinite() ? tau_initial : Eigen::Vector2d::Zero());
  double f = objective(tau);
  r.status = BoundedNewtonStatus::kMaxIterations;
  const double eps = 1e-12;
  for (int it = 0; it < settings_.max_iterations; ++it) {
    r.iterations = it + 1;
    const Eigen::Vector2d g = h * tau - b;
    const Eigen::Vector2d projected_step = tau - project(tau - g);
    if (projected_step.norm() <= settings_.gradient_tolerance) {
      r.status = BoundedNewtonStatus::kOk;
      break;
    }
    // Binding set: at a bound with the gradient pushing outward.
    bool free[2];
    for (int i = 0; i < 2; ++i) {
      const bool at_lower = tau[i] <= tau_min[i] + eps && g[i] > 0.0;
      const bool at_upper = tau[i] >= tau_max[i] - eps && g[i] < 0.0;
      free[i] = !(at_lower || at_upper);
    }
    Eigen::Vector2d d = Eigen::Vector2d::Zero();
    if (free[0] && free[1]) {
      d = -h.ldlt().solve(g);
    } else if (free[0] || free[1]) {
      const int i = free[0] ? 0 : 1;
      d[i] = h(i, i) > 0.0 ? -g[i] / h(i, i) : -g[i];
    }
    if (!free[0] && !free[1]) {  // cannot happen unless the projected gradient vanishes
      r.status = BoundedNewtonStatus::kOk;
      break;
    }
    double alpha = 1.0;
    bool moved = false;
    for (int ls = 0; ls < settings_.line_search_steps; ++ls, alpha *= 0.5) {
      const Eigen::Vector2d candidate = project(tau + alpha * d);
      const double fc = objective(candidate);
      if (fc <= f + settings_.armijo * g.dot(candidate - tau)) {
        moved = (candidate - tau).norm() > 0.0;
        tau = candidate;
        f = fc;
        break;
      }
    }
    if (!moved) {  // no progress possible at machine precision
      r.status = BoundedNewtonStatus::kOk;
      break;
    }
  }
  r.tau = tau;
  r.force = a * tau;
  r.residual = (r.force - force_desired).norm();
  r.saturated =
      (tau.array() <= tau_min.array() + eps).any() || (tau.array() >= tau_max.array() - eps).any();
  if (ill && r.status == BoundedNewtonStatus::kOk) r.status = BoundedNewtonStatus::kIllConditioned;
  return r;
}

}  // namespace palm::finger
