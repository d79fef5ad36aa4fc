#pragma once

#include <span>
#include <vector>

namespace palm::sim {

/// A periodic cubic interpolating spline y(x) with period 2π, C² everywhere (including across the
/// wrap-around). Used for the object boundary r(θ) and for finger workspace boundaries.
///
/// The model is immutable after construction; every evaluation is allocation-free and O(log N)
/// (binary search over the knots).
class PeriodicSpline {
 public:
  /// Value and first two derivatives of the spline at one abscissa.
  struct Sample {
    double value{};   ///< y(x)
    double first{};   ///< dy/dx
    double second{};  ///< d²y/dx²
  };

  /// Builds the spline through (x_k, y_k), k = 0..N-1, with y periodic of period 2π.
  /// @param x knots [rad], strictly increasing, with x.back() - x.front() < 2π.
  /// @param y values at the knots (any unit), same size as x.
  /// @throws std::invalid_argument if sizes differ, N < 3, a value is not finite, knots are not
  ///         strictly increasing or span 2π or more.
  PeriodicSpline(std::vector<double> x, std::vector<double> y);

  /// Value and derivatives at x [rad]; x is wrapped into the period, any finite x is accepted.
  Sample Evaluate(double x) const;

  /// y(x), see Evaluate().
  double operator()(double x) const { return Evaluate(x).value; }

  /// Knot abscissae [rad] as given (size N).
  std::span<const double> knots() const { return {x_.data(), y_.size()}; }
  /// Knot values (size N).
  const std::vector<double>& values() const { return y_; }

 private:
  std::vector<double> x_;  // N knots plus the wrapped first knot x_0 + 2π (size N+1).
  std::vector<double> y_;  // N values.
  std::vector<double> m_;  // Second derivatives at the knots (size N).
};

}  // namespace palm::sim
