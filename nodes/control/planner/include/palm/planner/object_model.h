#pragma once

// The planar object as an iLQG model: state s = (x, y, theta, vx, vy, omega), control
// u = (Fx, Fy, Mz) at the centre of mass, world frame, gravity along -y.

#include "palm/planner/ilqg.h"
#include "palm/planner/types.h"

namespace palm::planner {

inline constexpr int kObjectStateSize = 6;
inline constexpr int kObjectControlSize = 3;
using ObjectVector = Eigen::Matrix<double, kObjectStateSize, 1>;

/// Packs an ObjectState into s = (pose, velocity).
ObjectVector ToVector(const ObjectState& state);

/// Symplectic-Euler object dynamics (the integrator of the world, paper Sec. III):
///   v+ = v + dt (M^-1 u - (0, g, 0)),  p+ = p + dt v+,  M = diag(m, m, J).
class ObjectDynamics final : public DynamicsModel<kObjectStateSize, kObjectControlSize> {
 public:
  /// Throws std::invalid_argument if `params` is invalid.
  explicit ObjectDynamics(const ObjectParams& params);
  void Step(const State& x, const Control& u, State* x_next) const override;
  void Linearize(const State& x, const Control& u, StateJacobian* fx,
                 ControlJacobian* fu) const override;

 private:
  ObjectParams params_;
};

/// Weights of the tracking cost (diagonal).
struct TrackingCostWeights {
  Eigen::Vector3d pose{2e4, 2e4, 2e2};       // on (x, y, theta) error [1/m^2, 1/m^2, 1/rad^2]
  Eigen::Vector3d velocity{1e2, 1e2, 1.0};   // on velocity error
  Eigen::Vector3d control{1e-2, 1e-2, 1.0};  // on (u - u_ff), u_ff = feed-forward wrench
  double terminal_factor = 10.0;             // terminal weights = factor * (pose, velocity)
  bool periodic_angle = true;  // angle cost w (1 - cos(dtheta)) (smooth, 2 pi periodic, nonlinear)
                               // instead of 0.5 w dtheta^2

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// Quadratic tracking cost over a preallocated reference window of horizon + 1 samples:
///   l_k = 0.5 e_p' Qp e_p + 0.5 e_v' Qv e_v + 0.5 (u - u_ff,k)' R (u - u_ff,k),
/// with the angle term replaced by w_theta (1 - cos(theta - theta_ref)) when periodic_angle.
/// SetReference() copies a window of a Reference (no allocation).
class TrackingCost final : public CostModel<kObjectStateSize, kObjectControlSize> {
 public:
  /// Throws std::invalid_argument if horizon < 1 or the weights/params are invalid.
  TrackingCost(const ObjectParams& params, const TrackingCostWeights& weights, int horizon);

  /// Copies ref.points[0..horizon] (holding the last point); ref must be non-empty.
  void SetReference(const Reference& ref);
  /// Reference state for step k (0..horizon).
  const ObjectVector& reference_state(int k) const { return ref_states_[k]; }
  /// Feed-forward control for step k (0..horizon-1).
  const Control& feedforward(int k) const { return ref_controls_[k]; }

  double Running(int k, const State& x, const Control& u) const override;
  void RunningDerivatives(int k, const State& x, const Control& u,
                          CostDerivatives<kObjectStateSize, kObjectControlSize>* d) const override;
  double Terminal(const State& x) const override;
  void TerminalDerivatives(
      const State& x, Eigen::Matrix<double, kObjectStateSize, 1>* vx,
      Eigen::Matrix<double, kObjectStateSize, kObjectStateSize>* vxx) const override;

 private:
  double StateCost(const State& x, const ObjectVector& ref, double factor) const;
  void StateDerivatives(const State& x, const ObjectVector& ref, double factor,
                        Eigen::Matrix<double, kObjectStateSize, 1>* gx,
                        Eigen::Matrix<double, kObjectStateSize, kObjectStateSize>* hxx) const;

  ObjectParams params_;
  TrackingCostWeights weights_;
  int horizon_;
  std::vector<ObjectVector> ref_states_;
  std::vector<Control> ref_controls_;
};

}  // namespace palm::planner
