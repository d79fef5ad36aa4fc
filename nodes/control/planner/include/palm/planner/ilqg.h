#pragma once

// Generic iLQG (Todorov & Li 2005) core in its deterministic form (no noise terms, i.e. iLQR
// with Levenberg-Marquardt regularisation and a backtracking line search), written against a
// small dynamics/cost interface with analytic first and second derivatives.
//
// Model vs. data: the dynamics and cost models are never modified by solving; the solver owns all
// scratch memory, allocated once in the constructor, so Solve() allocates nothing.

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace palm::planner {

/// Discrete-time dynamics x_{k+1} = f(x_k, u_k) with Nx states and Nu controls.
template <int Nx, int Nu>
class DynamicsModel {
 public:
  using State = Eigen::Matrix<double, Nx, 1>;
  using Control = Eigen::Matrix<double, Nu, 1>;
  using StateJacobian = Eigen::Matrix<double, Nx, Nx>;
  using ControlJacobian = Eigen::Matrix<double, Nx, Nu>;

  virtual ~DynamicsModel() = default;
  /// Writes f(x, u) to `x_next` (must not alias `x`). Must not allocate or throw.
  virtual void Step(const State& x, const Control& u, State* x_next) const = 0;
  /// Writes the Jacobians df/dx (Nx×Nx) and df/du (Nx×Nu) at (x, u). Must not allocate or throw.
  virtual void Linearize(const State& x, const Control& u, StateJacobian* fx,
                         ControlJacobian* fu) const = 0;
};

/// Derivatives of a running cost l(k, x, u): gradient and Hessian blocks.
template <int Nx, int Nu>
struct CostDerivatives {
  Eigen::Matrix<double, Nx, 1> lx = Eigen::Matrix<double, Nx, 1>::Zero();
  Eigen::Matrix<double, Nu, 1> lu = Eigen::Matrix<double, Nu, 1>::Zero();
  Eigen::Matrix<double, Nx, Nx> lxx = Eigen::Matrix<double, Nx, Nx>::Zero();
  Eigen::Matrix<double, Nu, Nu> luu = Eigen::Matrix<double, Nu, Nu>::Zero();
  Eigen::Matrix<double, Nu, Nx> lux = Eigen::Matrix<double, Nu, Nx>::Zero();
};

/// Total cost sum_{k<N} l(k, x_k, u_k) + l_f(x_N). Step index k is 0..N-1 for the running cost.
template <int Nx, int Nu>
class CostModel {
 public:
  using State = Eigen::Matrix<double, Nx, 1>;
  using Control = Eigen::Matrix<double, Nu, 1>;

  virtual ~CostModel() = default;
  /// Running cost at step k. Must not allocate or throw.
  virtual double Running(int k, const State& x, const Control& u) const = 0;
  /// Analytic derivatives of Running(k, x, u). Must not allocate or throw.
  virtual void RunningDerivatives(int k, const State& x, const Control& u,
                                  CostDerivatives<Nx, Nu>* d) const = 0;
  /// Terminal cost l_f(x_N).
  virtual double Terminal(const State& x) const = 0;
  /// Gradient (Nx) and Hessian (Nx×Nx) of the terminal cost.
  virtual void TerminalDerivatives(const State& x, Eigen::Matrix<double, Nx, 1>* vx,
                                   Eigen::Matrix<double, Nx, Nx>* vxx) const = 0;
};

/// Solver settings; every field has a default.
struct IlqgSettings {
  int max_iterations = 10;              // outer iterations per Solve(), >= 1
  double cost_tolerance = 1e-6;         // stop when relative cost decrease is below this
  double gradient_tolerance = 1e-6;     // stop when max |k_j| / (1 + max |u_j|) is below this
  double regularization_initial = 0.0;  // Levenberg-Marquardt mu added to Quu at start
  double regularization_min = 1e-8;     // smallest non-zero mu
  double regularization_max = 1e10;     // beyond this the solve fails
  double regularization_factor = 10.0;  // mu multiplier on failure / divisor on success
  int line_search_steps = 10;           // backtracking steps (alpha = 1, 1/2, 1/4, ...), >= 1
  double line_search_armijo = 1e-4;     // accept if decrease >= armijo * expected decrease

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const {
    auto fail = [](const std::string& what) {
      throw std::invalid_argument("IlqgSettings: " + what);
    };
    if (max_iterations < 1) fail("max_iterations must be >= 1");
    if (!(cost_tolerance >= 0.0)) fail("cost_tolerance must be >= 0");
    if (!(gradient_tolerance >= 0.0)) fail("gradient_tolerance must be >= 0");
    if (!(regularization_initial >= 0.0)) fail("regularization_initial must be >= 0");
    if (!(regularization_min > 0.0)) fail("regularization_min must be > 0");
    if (!(regularization_max > regularization_min)) {
      fail("regularization_max must be > regularization_min");
    }
    if (!(regularization_factor > 1.0)) fail("regularization_factor must be > 1");
    if (line_search_steps < 1) fail("line_search_steps must be >= 1");
    if (!(line_search_armijo >= 0.0 && line_search_armijo < 1.0)) {
      fail("line_search_armijo must be in [0, 1)");
    }
  }
};

/// Outcome of one Solve().
enum class IlqgStatus {
  kConverged,             // a tolerance was met
  kMaxIterations,         // iteration limit reached; the best trajectory found is kept
  kLineSearchFailed,      // no step decreased the cost; the previous trajectory is kept
  kRegularizationFailed,  // Quu could not be made positive definite
  kNonFinite,             // the rollout produced NaN/Inf (bad input); controls were reset
};

/// Per-solve diagnostics.
struct IlqgResult {
  IlqgStatus status = IlqgStatus::kConverged;
  int iterations = 0;           // backward/forward passes performed
  double initial_cost = 0.0;    // cost of the warm-start rollout
  double cost = 0.0;            // final cost
  double regularization = 0.0;  // final mu
};

/// iLQG solver over a horizon of N steps: controls u_0..u_{N-1}, states x_0..x_N.
template <int Nx, int Nu>
class IlqgSolver {
 public:
  using State = Eigen::Matrix<double, Nx, 1>;
  using Control = Eigen::Matrix<double, Nu, 1>;
  using Gain = Eigen::Matrix<double, Nu, Nx>;

  /// Keeps references to `dynamics` and `cost` (they must outlive the solver). Allocates all
  /// scratch memory. Throws std::invalid_argument if horizon < 1 or settings are invalid.
  IlqgSolver(const DynamicsModel<Nx, Nu>& dynamics, const CostModel<Nx, Nu>& cost, int horizon,
             const IlqgSettings& settings = {})
      : dynamics_(dynamics), cost_(cost), horizon_(horizon), settings_(settings) {
    if (horizon < 1) throw std::invalid_argument("IlqgSolver: horizon must be >= 1");
    settings_.Validate();
    const auto n = static_cast<std::size_t>(horizon);
    states_.assign(n + 1, State::Zero());
    controls_.assign(n, Control::Zero());
    new_states_.assign(n + 1, State::Zero());
    new_controls_.assign(n, Control::Zero());
    k_.assign(n, Control::Zero());
    K_.assign(n, Gain::Zero());
    fx_.assign(n, Eigen::Matrix<double, Nx, Nx>::Zero());
    fu_.assign(n, Eigen::Matrix<double, Nx, Nu>::Zero());
    derivs_.assign(n, CostDerivatives<Nx, Nu>{});
  }

  int horizon() const { return horizon_; }
  const IlqgSettings& settings() const { return settings_; }
  /// Current control sequence (size N); the warm start of the next Solve().
  const std::vector<Control>& controls() const { return controls_; }
  /// State trajectory of the last rollout (size N+1).
  const std::vector<State>& states() const { return states_; }
  /// Feedback gains K_k (Nu×Nx) of the last backward pass (size N).
  const std::vector<Gain>& gains() const { return K_; }

  /// Sets every control to `u` (e.g. gravity compensation as an initial guess).
  void FillControls(const Control& u) { std::fill(controls_.begin(), controls_.end(), u); }
  /// Sets control k (0 <= k < N); out-of-range k is ignored.
  void SetControl(int k, const Control& u) {
    if (k >= 0 && k < horizon_) controls_[static_cast<std::size_t>(k)] = u;
  }
  /// MPC warm start: drops u_0, shifts the sequence by one step and repeats the last control.
  void ShiftControls() {
    std::rotate(controls_.begin(), controls_.begin() + 1, controls_.end());
    if (horizon_ > 1) controls_.back() = controls_[controls_.size() - 2];
  }

  /// Optimises the control sequence from the initial state x0, starting from controls().
  /// Allocates nothing; never throws.
  IlqgResult Solve(const State& x0) {
    IlqgResult result;
    double cost = Rollout(x0, controls_, &states_);
    result.initial_cost = cost;
    if (!std::isfinite(cost)) {
      FillControls(Control::Zero());
      result.status = IlqgStatus::kNonFinite;
      result.cost = cost;
      return result;
    }
    double mu = settings_.regularization_initial;
    result.status = IlqgStatus::kMaxIterations;
    for (int iter = 0; iter < settings_.max_iterations; ++iter) {
      result.iterations = iter + 1;
      ComputeDerivatives();
      double dv1 = 0.0;
      double dv2 = 0.0;
      bool backward_ok = false;
      while (!backward_ok) {
        backward_ok = BackwardPass(mu, &dv1, &dv2);
        if (!backward_ok) {
          mu = std::max(mu * settings_.regularization_factor, settings_.regularization_min);
          if (mu > settings_.regularization_max) {
            result.status = IlqgStatus::kRegularizationFailed;
            result.cost = cost;
            result.regularization = mu;
            return result;
          }
        }
      }
      // Gradient-based convergence: the feedforward step is negligible.
      double k_max = 0.0;
      double u_max = 0.0;
      for (int k = 0; k < horizon_; ++k) {
        k_max = std::max(k_max, k_[k].cwiseAbs().maxCoeff());
        u_max = std::max(u_max, controls_[k].cwiseAbs().maxCoeff());
      }
      if (k_max / (1.0 + u_max) < settings_.gradient_tolerance) {
        result.status = IlqgStatus::kConverged;
        break;
      }
      // Backtracking line search.
      bool accepted = false;
      double alpha = 1.0;
      double new_cost = cost;
      for (int ls = 0; ls < settings_.line_search_steps; ++ls, alpha *= 0.5) {
        new_cost = ForwardPass(x0, alpha);
        const double expected = -(alpha * dv1 + alpha * alpha * dv2);
        const double actual = cost - new_cost;
        if (std::isfinite(new_cost) && actual > 0.0 &&
            (expected <= 0.0 || actual >= settings_.line_search_armijo * expected)) {
          accepted = true;
          break;
        }
      }
      if (!accepted) {
        // Nothing left to gain: the predicted decrease is below the tolerance.
        if (-(dv1 + dv2) < settings_.cost_tolerance * (std::abs(cost) + 1e-12)) {
          result.status = IlqgStatus::kConverged;
          break;
        }
        mu = std::max(mu * settings_.regularization_factor, settings_.regularization_min);
        if (mu > settings_.regularization_max) {
          result.status = IlqgStatus::kLineSearchFailed;
          break;
        }
        continue;
      }
      std::swap(states_, new_states_);
      std::swap(controls_, new_controls_);
      const double decrease = cost - new_cost;
      cost = new_cost;
      mu = mu / settings_.regularization_factor;
      if (mu < settings_.regularization_min) mu = 0.0;
      if (decrease < settings_.cost_tolerance * (std::abs(cost) + 1e-12)) {
        result.status = IlqgStatus::kConverged;
        break;
      }
    }
    result.cost = cost;
    result.regularization = mu;
    return result;
  }

 private:
  double Rollout(const State& x0, const std::vector<Control>& u, std::vector<State>* x) const {
    (*x)[0] = x0;
    double cost = 0.0;
    for (int k = 0; k < horizon_; ++k) {
      cost += cost_.Running(k, (*x)[k], u[k]);
      dynamics_.Step((*x)[k], u[k], &(*x)[k + 1]);
    }
    return cost + cost_.Terminal((*x)[horizon_]);
  }

  void ComputeDerivatives() {
    for (int k = 0; k < horizon_; ++k) {
      dynamics_.Linearize(states_[k], controls_[k], &fx_[k], &fu_[k]);
      cost_.RunningDerivatives(k, states_[k], controls_[k], &derivs_[k]);
    }
  }

  // Riccati-like recursion; returns false when Quu + mu I is not positive definite.
  bool BackwardPass(double mu, double* dv1, double* dv2) {
    Eigen::Matrix<double, Nx, 1> vx;
    Eigen::Matrix<double, Nx, Nx> vxx;
    cost_.TerminalDerivatives(states_[horizon_], &vx, &vxx);
    *dv1 = 0.0;
    *dv2 = 0.0;
    for (int k = horizon_ - 1; k >= 0; --k) {
      const auto& d = derivs_[k];
      const auto& fx = fx_[k];
      const auto& fu = fu_[k];
      const Eigen::Matrix<double, Nx, 1> qx = d.lx + fx.transpose() * vx;
      const Eigen::Matrix<double, Nu, 1> qu = d.lu + fu.transpose() * vx;
      const Eigen::Matrix<double, Nx, Nx> qxx = d.lxx + fx.transpose() * vxx * fx;
      const Eigen::Matrix<double, Nu, Nu> quu = d.luu + fu.transpose() * vxx * fu;
      const Eigen::Matrix<double, Nu, Nx> qux = d.lux + fu.transpose() * vxx * fx;
      Eigen::Matrix<double, Nu, Nu> quu_reg = quu;
      quu_reg.diagonal().array() += mu;
      const Eigen::LLT<Eigen::Matrix<double, Nu, Nu>> llt(quu_reg);
      if (llt.info() != Eigen::Success) return false;
      k_[k] = -llt.solve(qu);
      K_[k] = -llt.solve(qux);
      const Control& kk = k_[k];
      const Gain& KK = K_[k];
      *dv1 += kk.dot(qu);
      *dv2 += 0.5 * kk.dot(quu * kk);
      vx = qx + KK.transpose() * (quu * kk) + KK.transpose() * qu + qux.transpose() * kk;
      vxx = qxx + KK.transpose() * quu * KK + KK.transpose() * qux + qux.transpose() * KK;
      vxx = 0.5 * (vxx + vxx.transpose()).eval();
    }
    return true;
  }

  double ForwardPass(const State& x0, double alpha) {
    new_states_[0] = x0;
    double cost = 0.0;
    for (int k = 0; k < horizon_; ++k) {
      new_controls_[k] = controls_[k] + alpha * k_[k] + K_[k] * (new_states_[k] - states_[k]);
      cost += cost_.Running(k, new_states_[k], new_controls_[k]);
      dynamics_.Step(new_states_[k], new_controls_[k], &new_states_[k + 1]);
    }
    return cost + cost_.Terminal(new_states_[horizon_]);
  }

  const DynamicsModel<Nx, Nu>& dynamics_;
  const CostModel<Nx, Nu>& cost_;
  int horizon_;
  IlqgSettings settings_;
  std::vector<State> states_;
  std::vector<Control> controls_;
  std::vector<State> new_states_;
  std::vector<Control> new_controls_;
  std::vector<Control> k_;
  std::vector<Gain> K_;
  std::vector<typename DynamicsModel<Nx, Nu>::StateJacobian> fx_;
  std::vector<typename DynamicsModel<Nx, Nu>::ControlJacobian> fu_;
  std::vector<CostDerivatives<Nx, Nu>> derivs_;
};

}  // namespace palm::planner
