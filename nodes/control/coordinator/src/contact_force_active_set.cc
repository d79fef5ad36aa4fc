// ContactForceQp's own solver (QpSolver::kActiveSet): semismooth Newton, i.e. a primal-dual
// active-set method, on the 3-D dual of eq. 13. The method is described in contact_force_qp.h.
#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "palm/coordinator/contact_force_qp.h"

namespace palm::coordinator {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Kinds of projection Jacobian.
constexpr int kInterior = 0;  // I (the point is feasible)
constexpr int kLine = 1;      // js * e e' (on a line or on the arc)
constexpr int kVertex = 2;    // 0

constexpr double kCurvature = 0.1;        // line search: |phi'(alpha)| <= kCurvature phi'(0)
constexpr double kThetaRoundoff = 1e-14;  // relative roundoff of theta
constexpr int kMaxLineSearch = 40;
constexpr double kTolerance = 2e-15;       // |F|_inf / scale (scale: sum of |terms|): converged
constexpr double kStallTolerance = 1e-11;  // ... still accepted when no step makes progress
constexpr double kProximalChange = 1e-10;  // max |f^{k+1} - f^k| / (1 + max |f|): optimal
constexpr int kMaxProximal = 30;
constexpr double kProximalGiveUp = 1e-6;  // ... still accepted after kMaxProximal iterations

}  // namespace

void ContactForceQp::ProjectDual(double a, double b, DualFinger* d) {
  const bool inside =
      a >= d->m && (!d->cone || std::abs(b) <= d->mu * a) && (!d->disk || a * a + b * b <= d->r2);
  if (inside) {
    d->u = a;
    d->v = b;
    d->kind = kInterior;
    return;
  }
  // Outside: the nearest point of the boundary pieces (the u = m side, the cone sides, the arc).
  double best = kInf;
  auto consider = [&](double u, double v, int kind, double ju, double jv, double js) {
    const double dist2 = (u - a) * (u - a) + (v - b) * (v - b);
    if (dist2 < best) {
      best = dist2;
      d->u = u;
      d->v = v;
      d->kind = kind;
      d->ju = ju;
      d->jv = jv;
      d->js = js;
    }
  };
  {
    const double v = std::clamp(b, -d->vm, d->vm);
    consider(d->m, v, std::abs(v) < d->vm ? kLine : kVertex, 0.0, 1.0, 1.0);
  }
  if (d->cone_edges) {
    for (const double sign : {1.0, -1.0}) {
      const double su = d->m;
      const double sv = sign * d->mu * d->m;
      const double ev = sign * d->ev;
      const double s = std::clamp((a - su) * d->eu + (b - sv) * ev, 0.0, d->edge_len);
      consider(su + s * d->eu, sv + s * ev, s > 0.0 && s < d->edge_len ? kLine : kVertex, d->eu, ev,
               1.0);
    }
  }
  if (d->disk) {
    const double norm = std::hypot(a, b);
    if (norm > 0.0 && a >= norm * d->cos_arc) {
      // d(R p / |p|) / dp = R / |p| (I - p p' / |p|^2) = R / |p| e e', e the unit tangent.
      consider(d->r * a / norm, d->r * b / norm, kLine, -b / norm, a / norm, d->r / norm);
    } else {
      consider(d->r * d->cos_arc, (b >= 0.0 ? 1.0 : -1.0) * d->r * d->sin_arc, kVertex, 0.0, 0.0,
               0.0);
    }
  }
}

void ContactForceQp::EvaluateDual(int n, double lambda_eff, const Eigen::Vector3d& z,
                                  DualPoint* out) {
  const Eigen::Vector3d winv_z = settings_.wrench_weights.cwiseInverse().cwiseProduct(z);
  Eigen::Vector3d af = Eigen::Vector3d::Zero();
  Eigen::Matrix3d h = lambda_eff * settings_.wrench_weights.cwiseInverse().asDiagonal();
  const double zw = 2.0 * z.dot(wrench_);
  const double zz = lambda_eff * z.dot(winv_z);
  double theta = zw - zz;
  double theta_scale = std::abs(zw) + zz;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    DualFinger& d = dual_[i];
    const double qu = -d.gn.dot(z) + d.cu;
    const double qv = d.gt.dot(z) + d.cv;
    ProjectDual(qu, qv, &d);
    af += -d.u * d.gn + d.v * d.gt;
    // The projection is exact to the roundoff of q, so F is exact to about eps sum |G_i| |q_i|.
    sum += (std::abs(qu) + std::abs(qv) + std::abs(d.u) + std::abs(d.v)) * d.gsize;
    const double ff = d.u * d.u + d.v * d.v;
    const double fq = d.u * qu + d.v * qv;
    theta += ff - 2.0 * fq;  // |f - q|^2 - |q|^2
    theta_scale += ff + 2.0 * std::abs(fq);
    if (d.kind == kInterior) {
      h.noalias() += d.gn * d.gn.transpose() + d.gt * d.gt.transpose();
    } else if (d.kind == kLine) {
      const Eigen::Vector3d ge = -d.ju * d.gn + d.jv * d.gt;
      h.noalias() += d.js * ge * ge.transpose();
    }
  }
  out->theta = theta;
  out->theta_scale = theta_scale;
  out->F = wrench_ - af - lambda_eff * winv_z;
  out->H = h;
  out->scale =
      1.0 + wrench_.cwiseAbs().maxCoeff() + sum + (lambda_eff * winv_z).cwiseAbs().maxCoeff();
}

bool ContactForceQp::SolveActiveSet(int n, std::span<Eigen::Vector2d> forces, QpResult* result) {
  const Eigen::Vector3d& weights = settings_.wrench_weights;
  const double lambda = settings_.regularization;
  const double lambda_floor = kDualFloor * 0.5 * (weights.x() + weights.y());
  const bool proximal = lambda < lambda_floor;
  const double lambda_eff = proximal ? lambda_floor : lambda;
  const double shift =
      proximal ? (lambda_floor - lambda) / lambda_floor : 0.0;  // c_i = shift * f_i^k
  const double mu = settings_.friction_coefficient;

  Eigen::Matrix3d h0 = lambda_eff * weights.cwiseInverse().asDiagonal();
  for (int i = 0; i < n; ++i) {
    DualFinger& d = dual_[i];
    const ContactInput& c = contacts_[i];
    d.n = c.normal;
    d.t = Eigen::Vector2d(-c.normal.y(), c.normal.x());
    const Eigen::Vector2d& o = c.offset;
    d.gn = Eigen::Vector3d(d.n.x(), d.n.y(), -d.n.x() * o.y() + d.n.y() * o.x());
    d.gt = Eigen::Vector3d(d.t.x(), d.t.y(), -d.t.x() * o.y() + d.t.y() * o.x());
    d.gsize = 1.0 + o.cwiseAbs().sum();
    d.m = min_normal_[i];
    d.cone = friction_;
    d.mu = mu;
    d.disk = std::isfinite(c.max_force);
    d.r = c.max_force;
    d.r2 = d.disk ? d.r * d.r : kInf;
    d.vm = d.cone ? mu * d.m : kInf;
    if (d.disk) d.vm = std::min(d.vm, std::sqrt(std::max(0.0, d.r2 - d.m * d.m)));
    d.cone_edges = false;
    if (d.cone) {
      const double s = std::sqrt(1.0 + mu * mu);
      d.eu = 1.0 / s;
      d.ev = mu / s;
      d.cone_edges = true;
      d.edge_len = kInf;
      if (d.disk) {
        const double u_end = d.r / s;
        d.cone_edges = d.m <= u_end;
        d.edge_len = (u_end - d.m) * s;
      }
    }
    if (d.disk) {
      d.cos_arc = std::min(1.0, d.m / d.r);
      if (d.cone) d.cos_arc = std::max(d.cos_arc, d.eu);  // |angle| <= atan(mu)
      d.sin_arc = std::sqrt(std::max(0.0, 1.0 - d.cos_arc * d.cos_arc));
    }
    d.cu = 0.0;
    d.cv = 0.0;
    prox_[i].setZero();
    h0.noalias() += d.gn * d.gn.transpose() + d.gt * d.gt.transpose();
  }

  // Start: the unconstrained optimum (every finger free), or the previous z if its dual is higher.
  Eigen::Vector3d z = h0.ldlt().solve(wrench_);
  DualPoint at;
  EvaluateDual(n, lambda_eff, z, &at);
  if (settings_.warm_start && has_warm_z_) {
    DualPoint warm;
    EvaluateDual(n, lambda_eff, warm_z_, &warm);
    if (warm.theta >= at.theta) {
      z = warm_z_;
      at = warm;
    } else {
      EvaluateDual(n, lambda_eff, z, &at);
    }
  }

  int iterations = 0;
  bool converged = false;
  DualPoint trial;
  for (int outer = 0;; ++outer) {
    bool inner = false;
    double best_f = kInf;
    int no_progress = 0;
    int inner_iterations = 0;
    while (true) {
      const double norm_f = at.F.cwiseAbs().maxCoeff();
      if (!(norm_f > kTolerance * at.scale)) {
        inner = std::isfinite(norm_f);
        break;
      }
      // Below the stall tolerance, steps that no longer shrink F are roundoff: stop.
      if (norm_f < 0.5 * best_f) {
        best_f = norm_f;
        no_progress = 0;
      } else if (++no_progress >= 3 && norm_f <= kStallTolerance * at.scale) {
        inner = true;
        break;
      }
      if (++inner_iterations > settings_.max_iterations) break;
      ++iterations;
      const Eigen::Vector3d step = at.H.ldlt().solve(at.F);
      // Line search on phi(alpha) = theta(z + alpha step), concave, phi'(alpha) = 2 F(alpha).step
      // (exact, unlike theta itself, which is a sum of large terms). The Newton step is taken
      // unless it overshoots the maximum along the step (phi'(1) < -c phi'(0), e.g. a finger
      // jumping from one vertex to the opposite one); then a point with |phi'| <= c phi'(0) is
      // found by regula falsi (Illinois) on [0, 1].
      const double g0 = at.F.dot(step);
      bool accepted = false;
      if (g0 > 0.0) {
        EvaluateDual(n, lambda_eff, z + step, &trial);
        double g = trial.F.dot(step);
        const double noise = kThetaRoundoff * std::max(at.theta_scale, trial.theta_scale);
        accepted = g >= 0.0 || (g >= -kCurvature * g0 && trial.theta >= at.theta - noise);
        double alpha = 1.0;
        double lo = 0.0, g_lo = g0, hi = 1.0, g_hi = g;
        int side = 0;
        for (int k = 0; k < kMaxLineSearch && !accepted; ++k) {
          alpha = (lo * g_hi - hi * g_lo) / (g_hi - g_lo);
          EvaluateDual(n, lambda_eff, z + alpha * step, &trial);
          g = trial.F.dot(step);
          if (std::abs(g) <= kCurvature * g0) {
            accepted = true;
          } else if (g > 0.0) {
            lo = alpha;
            g_lo = g;
            if (side == 1) g_hi *= 0.5;
            side = 1;
          } else {
            hi = alpha;
            g_hi = g;
            if (side == -1) g_lo *= 0.5;
            side = -1;
          }
        }
        if (!accepted && lo > 0.0) {  // still an ascent point
          alpha = lo;
          EvaluateDual(n, lambda_eff, z + alpha * step, &trial);
          accepted = true;
        }
        if (accepted) {
          z += alpha * step;
          at = trial;
        }
      }
      if (!accepted) {
        EvaluateDual(n, lambda_eff, z, &at);  // restore the projections at z
        inner = at.F.cwiseAbs().maxCoeff() <= kStallTolerance * at.scale;
        break;
      }
    }
    if (!proximal || !inner) {
      converged = inner;
      break;
    }
    // Proximal point (lambda = 0): move the centre to the new forces until they stop moving.
    double change = 0.0;
    double largest = 0.0;
    for (int i = 0; i < n; ++i) {
      DualFinger& d = dual_[i];
      const Eigen::Vector2d f(d.u, d.v);  // local
      change = std::max(change, (f - prox_[i]).cwiseAbs().maxCoeff());
      largest = std::max(largest, f.cwiseAbs().maxCoeff());
      prox_[i] = f;
      d.cu = shift * d.u;
      d.cv = shift * d.v;
    }
    // The projections in dual_ stay those of the last solve (their centre was the previous prox_).
    if (change <= kProximalChange * (1.0 + largest)) {
      converged = true;
      break;
    }
    if (outer + 1 >= kMaxProximal) {
      converged = change <= kProximalGiveUp * (1.0 + largest);
      break;
    }
    EvaluateDual(n, lambda_eff, z, &at);
  }

  const bool finite = z.allFinite();
  if (!finite) {
    for (int i = 0; i < n; ++i) ProjectDual(0.0, 0.0, &dual_[i]);
  }
  for (int i = 0; i < n; ++i) {
    const DualFinger& d = dual_[i];
    forces[i] = -d.u * d.n + d.v * d.t;
  }
  if (finite) {
    warm_z_ = z;
    has_warm_z_ = true;
  } else {
    has_warm_z_ = false;
  }
  result->iterations = iterations;
  result->nlopt_code = 0;
  return converged && finite;
}

}  // namespace palm::coordinator
