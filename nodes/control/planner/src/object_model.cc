#include "palm/planner/object_model.h"

#include <cmath>
#include <stdexcept>

namespace palm::planner {

ObjectVector ToVector(const ObjectState& state) {
  ObjectVector s;
  s << state.pose, state.velocity;
  return s;
}

ObjectDynamics::ObjectDynamics(const ObjectParams& params) : params_(params) {
  params_.Validate();
}

void ObjectDynamics::Step(const State& x, const Control& u, State* x_next) const {
  const double dt = params_.dt;
  const Eigen::Vector3d accel(u.x() / params_.mass, u.y() / params_.mass - params_.gravity,
                              u.z() / params_.inertia);
  const Eigen::Vector3d v = x.tail<3>() + dt * accel;
  x_next->head<3>() = x.head<3>() + dt * v;
  x_next->tail<3>() = v;
}

void ObjectDynamics::Linearize(const State& /*x*/, const Control& /*u*/, StateJacobian* fx,
                               ControlJacobian* fu) const {
  const double dt = params_.dt;
  fx->setIdentity();
  fx->topRightCorner<3, 3>().diagonal().setConstant(dt);
  const Eigen::Vector3d inv_m(1.0 / params_.mass, 1.0 / params_.mass, 1.0 / params_.inertia);
  fu->setZero();
  fu->topRows<3>().diagonal() = dt * dt * inv_m;
  fu->bottomRows<3>().diagonal() = dt * inv_m;
}

void TrackingCostWeights::Validate() const {
  auto check = [](const Eigen::Vector3d& w, const char* name, bool strict) {
    const bool ok = w.allFinite() && (strict ? (w.array() > 0.0).all() : (w.array() >= 0.0).all());
    if (!ok) {
      throw std::invalid_argument(std::string("TrackingCostWeights: ") + name +
                                  " must be finite and " + (strict ? "> 0" : ">= 0") +
                                  " on every axis");
    }
  };
  check(pose, "pose", false);
  check(velocity, "velocity", false);
  check(control, "control", true);
  if (!(terminal_factor >= 0.0 && std::isfinite(terminal_factor))) {
    throw std::invalid_argument("TrackingCostWeights: terminal_factor must be finite and >= 0");
  }
}

TrackingCost::TrackingCost(const ObjectParams& params, const TrackingCostWeights& weights,
                           int horizon)
    : params_(params), weights_(weights), horizon_(horizon) {
  params_.Validate();
  weights_.Validate();
  if (horizon < 1) throw std::invalid_argument("TrackingCost: horizon must be >= 1");
  const auto n = static_cast<std::size_t>(horizon);
  ref_states_.assign(n + 1, ObjectVector::Zero());
  ref_controls_.assign(n, FeedforwardWrench(params_, Eigen::Vector3d::Zero()));
}

void TrackingCost::SetReference(const Reference& ref) {
  for (int k = 0; k <= horizon_; ++k) {
    const ReferencePoint& p = ReferenceAt(ref, k);
    ref_states_[k] << p.pose, p.velocity;
    if (k < horizon_) ref_controls_[k] = FeedforwardWrench(params_, p.acceleration);
  }
}

double TrackingCost::StateCost(const State& x, const ObjectVector& ref, double factor) const {
  const ObjectVector e = x - ref;
  double c = 0.0;
  for (int i = 0; i < 2; ++i) c += 0.5 * weights_.pose[i] * e[i] * e[i];
  if (weights_.periodic_angle) {
    c += weights_.pose[2] * (1.0 - std::cos(e[2]));
  } else {
    c += 0.5 * weights_.pose[2] * e[2] * e[2];
  }
  for (int i = 0; i < 3; ++i) c += 0.5 * weights_.velocity[i] * e[3 + i] * e[3 + i];
  return factor * c;
}

void TrackingCost::StateDerivatives(
    const State& x, const ObjectVector& ref, double factor,
    Eigen::Matrix<double, kObjectStateSize, 1>* gx,
    Eigen::Matrix<double, kObjectStateSize, kObjectStateSize>* hxx) const {
  const ObjectVector e = x - ref;
  ObjectVector w;
  w << weights_.pose, weights_.velocity;
  *gx = w.cwiseProduct(e);
  hxx->setZero();
  hxx->diagonal() = w;
  if (weights_.periodic_angle) {
    (*gx)[2] = weights_.pose[2] * std::sin(e[2]);
    (*hxx)(2, 2) = weights_.pose[2] * std::cos(e[2]);
  }
  *gx *= factor;
  *hxx *= factor;
}

double TrackingCost::Running(int k, const State& x, const Control& u) const {
  const Control du = u - ref_controls_[k];
  return StateCost(x, ref_states_[k], 1.0) + 0.5 * du.dot(weights_.control.cwiseProduct(du));
}

void TrackingCost::RunningDerivatives(
    int k, const State& x, const Control& u,
    CostDerivatives<kObjectStateSize, kObjectControlSize>* d) const {
  StateDerivatives(x, ref_states_[k], 1.0, &d->lx, &d->lxx);
  d->lu = weights_.control.cwiseProduct(u - ref_controls_[k]);
  d->luu.setZero();
  d->luu.diagonal() = weights_.control;
  d->lux.setZero();
}

double TrackingCost::Terminal(const State& x) const {
  return StateCost(x, ref_states_[horizon_], weights_.terminal_factor);
}

void TrackingCost::TerminalDerivatives(
    const State& x, Eigen::Matrix<double, kObjectStateSize, 1>* vx,
    Eigen::Matrix<double, kObjectStateSize, kObjectStateSize>* vxx) const {
  StateDerivatives(x, ref_states_[horizon_], weights_.terminal_factor, vx, vxx);
}

}  // namespace palm::planner
