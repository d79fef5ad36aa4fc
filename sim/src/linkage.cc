#include "palm/sim/linkage.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>

namespace palm::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

Eigen::Vector2d Unit(double angle) {
  return {std::cos(angle), std::sin(angle)};
}
Eigen::Vector2d Perp(const Eigen::Vector2d& v) {
  return {-v.y(), v.x()};
}
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Intersection of the circles (ca, ra) and (cb, rb) on the side `side` (+1 left of ca→cb).
bool IntersectCircles(const Eigen::Vector2d& ca, double ra, const Eigen::Vector2d& cb, double rb,
                      int side, Eigen::Vector2d* out) {
  const Eigen::Vector2d delta = cb - ca;
  const double d = delta.norm();
  if (d < 1e-12 || d > ra + rb || d < std::abs(ra - rb)) return false;
  const double a = (ra * ra - rb * rb + d * d) / (2.0 * d);
  const double h = std::sqrt(std::max(ra * ra - a * a, 0.0));
  const Eigen::Vector2d e = delta / d;
  *out = ca + a * e + static_cast<double>(side) * h * Perp(e);
  return true;
}

// Angle wrapped into [lo, lo + 2π).
double WrapFrom(double angle, double lo) {
  double t = angle - lo;
  t -= kTwoPi * std::floor(t / kTwoPi);
  return lo + t;
}

double AngleDistance(double a, double b) {
  const double d = WrapFrom(a - b, -std::numbers::pi);
  return std::abs(d);
}

// A physical bound: a positive value no larger than `max` (a ModBot's links are centimetres,
// its torques below a newton-metre; these bounds leave two orders of magnitude).
void RequirePositive(double value, const char* field, double max) {
  if (!(std::isfinite(value) && value > 0.0 && value <= max)) {
    throw std::invalid_argument(std::string("LinkageParams.") + field + " must be in (0, " +
                                std::to_string(max) + "], got " + std::to_string(value));
  }
}

void RequireRange(double lo, double hi, const char* lo_name, const char* hi_name) {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo < hi && hi - lo < kTwoPi)) {
    throw std::invalid_argument(std::string("LinkageParams.") + lo_name + "/" + hi_name +
                                " must be finite with " + lo_name + " < " + hi_name +
                                " and a span below 2*pi, got [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "]");
  }
}

}  // namespace

void LinkageParams::Validate() const {
  RequirePositive(l1, "l1", kMaxLength);
  RequirePositive(l2, "l2", kMaxLength);
  RequirePositive(l3, "l3", kMaxLength);
  RequirePositive(l4, "l4", kMaxLength);
  if (!(std::isfinite(extension) && extension >= 0.0 && extension <= kMaxLength)) {
    throw std::invalid_argument("LinkageParams.extension must be in [0, 1] m, got " +
                                std::to_string(extension));
  }
  if (!(std::isfinite(ground_length) && ground_length >= 0.0 && ground_length <= kMaxLength)) {
    throw std::invalid_argument("LinkageParams.ground_length must be in [0, 1] m, got " +
                                std::to_string(ground_length));
  }
  if (assembly_branch != 1 && assembly_branch != -1) {
    throw std::invalid_argument("LinkageParams.assembly_branch must be +1 or -1, got " +
                                std::to_string(assembly_branch));
  }
  RequireRange(q1_min, q1_max, "q1_min", "q1_max");
  RequireRange(q4_min, q4_max, "q4_min", "q4_max");
  RequirePositive(tau1_max, "tau1_max", kMaxTorque);
  RequirePositive(tau4_max, "tau4_max", kMaxTorque);
  RequirePositive(joint_speed_max, "joint_speed_max", kMaxJointSpeed);
  if (!(singularity_tolerance > 0.0 && singularity_tolerance < 1.0)) {
    throw std::invalid_argument("LinkageParams.singularity_tolerance must be in (0, 1), got " +
                                std::to_string(singularity_tolerance));
  }
  // Bounded above: the workspace costs grid^2 samples and rays x boundary searches, and a
  // descriptor from the network must not make a node compute or allocate without limit.
  if (workspace_grid < 5 || workspace_grid > kMaxWorkspaceGrid) {
    throw std::invalid_argument("LinkageParams.workspace_grid must be in [5, " +
                                std::to_string(kMaxWorkspaceGrid) + "], got " +
                                std::to_string(workspace_grid));
  }
  if (workspace_rays < 8 || workspace_rays > kMaxWorkspaceRays) {
    throw std::invalid_argument("LinkageParams.workspace_rays must be in [8, " +
                                std::to_string(kMaxWorkspaceRays) + "], got " +
                                std::to_string(workspace_rays));
  }
}

namespace {

const LinkageParams& Validated(const LinkageParams& params) {
  params.Validate();
  return params;
}

}  // namespace

Linkage::Linkage(const LinkageParams& params)
    : params_(Validated(params)),
      samples_(),
      centre_(Eigen::Vector2d::Zero()),
      boundary_(CachedWorkspace()) {}

ObjectShape Linkage::CachedWorkspace() {
  struct Entry {
    LinkageParams params;
    std::vector<Eigen::Vector2d> samples;
    Eigen::Vector2d centre;
    ObjectShape boundary;
  };
  constexpr std::size_t kEntries = 16;  // distinct linkages kept; the oldest goes first
  static std::mutex mutex;
  static std::deque<Entry> cache;
  {
    std::lock_guard lock(mutex);
    for (const Entry& e : cache) {
      if (e.params == params_) {
        samples_ = e.samples;
        centre_ = e.centre;
        return e.boundary;
      }
    }
  }
  ObjectShape boundary = BuildWorkspace();  // outside the lock: it takes a while
  std::lock_guard lock(mutex);
  if (cache.size() == kEntries) cache.pop_front();
  cache.push_back(Entry{params_, samples_, centre_, boundary});
  return boundary;
}

ObjectShape Linkage::BuildWorkspace() {
  // Called from the constructor's initialiser list once params_, samples_ and centre_ exist.
  Linkage& self = *this;
  const LinkageParams& p = self.params_;
  const int n = p.workspace_grid;
  bool any_closed = false;
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  self.samples_.reserve(static_cast<std::size_t>(n * n));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d q(p.q1_min + (p.q1_max - p.q1_min) * i / (n - 1),
                              p.q4_min + (p.q4_max - p.q4_min) * j / (n - 1));
      LinkagePose pose;
      if (!self.Loop(q, &pose)) continue;
      any_closed = true;
      if (self.IsSingular(q)) continue;
      self.samples_.push_back(pose.endpoint);
      sum += pose.endpoint;
    }
  }
  if (!any_closed) {
    throw std::invalid_argument("LinkageParams: link lengths l1=" + std::to_string(p.l1) +
                                ", l2=" + std::to_string(p.l2) + ", l3=" + std::to_string(p.l3) +
                                ", l4=" + std::to_string(p.l4) +
                                " (ground_length=" + std::to_string(p.ground_length) +
                                ") cannot close the loop anywhere in the joint ranges");
  }
  if (self.samples_.empty()) {
    throw std::invalid_argument(
        "LinkageParams: every configuration in the joint ranges is singular (check "
        "assembly_branch, joint ranges and singularity_tolerance)");
  }
  // Centre: the point of a Cartesian grid over the reachable cloud farthest from any
  // unreachable grid point (an approximate Chebyshev centre), ties broken towards the centroid.
  const Eigen::Vector2d centroid = sum / static_cast<double>(self.samples_.size());
  Eigen::Vector2d lo = self.samples_.front(), hi = self.samples_.front();
  for (const Eigen::Vector2d& s : self.samples_) {
    lo = lo.cwiseMin(s);
    hi = hi.cwiseMax(s);
  }
  constexpr int kCells = 48;
  const Eigen::Vector2d pad = 0.05 * (hi - lo) + Eigen::Vector2d::Constant(1e-4);
  lo -= pad;
  hi += pad;
  std::vector<Eigen::Vector2d> inside, outside;
  for (int i = 0; i <= kCells; ++i) {
    for (int j = 0; j <= kCells; ++j) {
      const Eigen::Vector2d c(lo.x() + (hi.x() - lo.x()) * i / kCells,
                              lo.y() + (hi.y() - lo.y()) * j / kCells);
      (self.IsReachable(c) ? inside : outside).push_back(c);
    }
  }
  self.centre_ = centroid;
  double best_clearance = -1.0;
  double best_offset = 0.0;
  for (const Eigen::Vector2d& c : inside) {
    double clearance = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector2d& o : outside) clearance = std::min(clearance, (o - c).norm());
    const double offset = (c - centroid).norm();
    if (clearance > best_clearance + 1e-12 ||
        (std::abs(clearance - best_clearance) <= 1e-12 && offset < best_offset)) {
      best_clearance = clearance;
      best_offset = offset;
      self.centre_ = c;
    }
  }
  if (inside.empty()) self.centre_ = self.samples_.front();
  double reach = 0.0;
  for (const Eigen::Vector2d& s : self.samples_) reach = std::max(reach, (s - self.centre_).norm());
  const double step = std::max(reach, 1e-4) / 400.0;
  std::vector<double> angles, radii;
  for (int k = 0; k < p.workspace_rays; ++k) {
    const double angle = kTwoPi * k / p.workspace_rays;
    const Eigen::Vector2d u = Unit(angle);
    double r = step;
    while (r < 2.0 * reach + step && self.IsReachable(self.centre_ + (r + step) * u)) r += step;
    angles.push_back(angle);
    radii.push_back(r);
  }
  // Erode by one ray so that the interpolating spline stays inside the marched region.
  std::vector<double> eroded(radii.size());
  for (std::size_t k = 0; k < radii.size(); ++k) {
    eroded[k] = std::min(
        {radii[(k + radii.size() - 1) % radii.size()], radii[k], radii[(k + 1) % radii.size()]});
  }
  return ObjectShape::FromRadii(std::move(angles), std::move(eroded));
}

bool Linkage::Loop(const Eigen::Vector2d& q, LinkagePose* pose) const {
  const LinkageParams& p = params_;
  const Eigen::Vector2d e1 = p.l1 * Unit(q.x());
  const Eigen::Vector2d e4 = Eigen::Vector2d(p.ground_length, 0.0) + p.l4 * Unit(q.y());
  Eigen::Vector2d passive;
  if (!IntersectCircles(e1, p.l2, e4, p.l3, p.assembly_branch, &passive)) return false;
  pose->elbow1 = e1;
  pose->elbow4 = e4;
  pose->passive = passive;
  pose->endpoint = e1 + (p.l2 + p.extension) / p.l2 * (passive - e1);
  return true;
}

bool Linkage::ForwardKinematics(const Eigen::Vector2d& q, LinkagePose* pose) const {
  return Loop(q, pose);
}

bool Linkage::Jacobian(const Eigen::Vector2d& q, Eigen::Matrix2d* jacobian) const {
  LinkagePose pose;
  if (!Loop(q, &pose)) return false;
  const LinkageParams& p = params_;
  const Eigen::Vector2d a = pose.passive - pose.elbow1;
  const Eigen::Vector2d b = pose.passive - pose.elbow4;
  const double det = Cross(a, b);
  if (std::abs(det) < 1e-12 * p.l2 * p.l3) return false;
  const Eigen::Vector2d de1 = p.l1 * Perp(Unit(q.x()));
  const Eigen::Vector2d de4 = p.l4 * Perp(Unit(q.y()));
  // Rows of M = [a; b]; M dP = [a·dE1; b·dE4]; M⁻¹ = [[b_y, -a_y], [-b_x, a_x]] / det.
  Eigen::Matrix2d m_inv;
  m_inv << b.y(), -a.y(), -b.x(), a.x();
  m_inv /= det;
  const Eigen::Vector2d dp_dq1 = m_inv.col(0) * a.dot(de1);
  const Eigen::Vector2d dp_dq4 = m_inv.col(1) * b.dot(de4);
  const double k = (p.l2 + p.extension) / p.l2;
  jacobian->col(0) = (1.0 - k) * de1 + k * dp_dq1;
  jacobian->col(1) = k * dp_dq4;
  return true;
}

bool Linkage::InverseKinematics(const Eigen::Vector2d& endpoint, const Eigen::Vector2d& q_hint,
                                Eigen::Vector2d* q) const {
  const LinkageParams& p = params_;
  const double reach2 = p.l2 + p.extension;
  const Eigen::Vector2d base4(p.ground_length, 0.0);
  bool found = false;
  double best = std::numeric_limits<double>::infinity();
  for (int s1 : {1, -1}) {
    Eigen::Vector2d e1;
    if (!IntersectCircles(Eigen::Vector2d::Zero(), p.l1, endpoint, reach2, s1, &e1)) continue;
    const Eigen::Vector2d passive = e1 + (endpoint - e1) * (p.l2 / reach2);
    for (int s4 : {1, -1}) {
      Eigen::Vector2d e4;
      if (!IntersectCircles(base4, p.l4, passive, p.l3, s4, &e4)) continue;
      const double side = Cross(e4 - e1, passive - e1);
      if (side * p.assembly_branch <= 0.0) continue;
      const Eigen::Vector2d candidate(
          WrapFrom(std::atan2(e1.y(), e1.x()), p.q1_min),
          WrapFrom(std::atan2(e4.y() - base4.y(), e4.x() - base4.x()), p.q4_min));
      if (!InJointRange(candidate)) continue;
      const double dist =
          AngleDistance(candidate.x(), q_hint.x()) + AngleDistance(candidate.y(), q_hint.y());
      if (dist < best) {
        best = dist;
        *q = candidate;
        found = true;
      }
    }
  }
  return found;
}

double Linkage::SingularityMeasure(const Eigen::Vector2d& q) const {
  LinkagePose pose;
  if (!Loop(q, &pose)) return 0.0;
  const double loop = std::abs(Cross(pose.passive - pose.elbow1, pose.passive - pose.elbow4)) /
                      (params_.l2 * params_.l3);
  Eigen::Matrix2d jac;
  if (!Jacobian(q, &jac)) return 0.0;
  const double norms = jac.col(0).norm() * jac.col(1).norm();
  const double boundary = norms > 0.0 ? std::abs(jac.determinant()) / norms : 0.0;
  return std::min(loop, boundary);
}

bool Linkage::IsSingular(const Eigen::Vector2d& q) const {
  return SingularityMeasure(q) < params_.singularity_tolerance;
}

bool Linkage::InJointRange(const Eigen::Vector2d& q) const {
  const LinkageParams& p = params_;
  return WrapFrom(q.x(), p.q1_min) <= p.q1_max && WrapFrom(q.y(), p.q4_min) <= p.q4_max;
}

Eigen::Vector2d Linkage::ClipTorques(const Eigen::Vector2d& tau) const {
  const auto clip = [](double t, double limit) {
    return std::isnan(t) ? 0.0 : std::clamp(t, -limit, limit);
  };
  return {clip(tau.x(), params_.tau1_max), clip(tau.y(), params_.tau4_max)};
}

Eigen::Vector2d Linkage::EndpointForce(const Eigen::Vector2d& q, const Eigen::Vector2d& tau) const {
  Eigen::Matrix2d jac;
  if (!Jacobian(q, &jac)) return Eigen::Vector2d::Zero();
  const Eigen::Vector2d t = ClipTorques(tau);
  const double norms = jac.col(0).norm() * jac.col(1).norm();
  const double det = jac.determinant();
  if (norms > 0.0 && std::abs(det) >= params_.singularity_tolerance * norms) {
    return jac.transpose().inverse() * t;
  }
  // Damped least squares: b = (J Jᵀ + λ² I)⁻¹ J τ.
  const double lambda2 = std::pow(params_.singularity_tolerance, 2) * jac.squaredNorm();
  const Eigen::Matrix2d jjt = jac * jac.transpose() + lambda2 * Eigen::Matrix2d::Identity();
  return jjt.inverse() * (jac * t);
}

bool Linkage::IsReachable(const Eigen::Vector2d& endpoint) const {
  Eigen::Vector2d q;
  const Eigen::Vector2d hint(0.5 * (params_.q1_min + params_.q1_max),
                             0.5 * (params_.q4_min + params_.q4_max));
  return InverseKinematics(endpoint, hint, &q) && !IsSingular(q);
}

bool Linkage::InWorkspace(const Eigen::Vector2d& endpoint) const {
  return boundary_.Contains(endpoint - centre_);
}

double Linkage::WorkspaceDistance(const Eigen::Vector2d& endpoint) const {
  return -boundary_.ClosestPoint(endpoint - centre_).signed_distance;
}

}  // namespace palm::sim
