#include "palm/sim/periodic_spline.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace palm::sim {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Solves the cyclic tridiagonal system
//   a[i] x[i-1] + b[i] x[i] + c[i] x[i+1] = d[i]   (indices modulo n)
// by the Sherman-Morrison correction of the Thomas algorithm. Requires n >= 3 and a diagonally
// dominant matrix (true for spline systems).
std::vector<double> SolveCyclicTridiagonal(const std::vector<double>& a, std::vector<double> b,
                                           const std::vector<double>& c,
                                           const std::vector<double>& d) {
  const std::size_t n = b.size();
  const double gamma = -b[0];
  b[0] -= gamma;
  b[n - 1] -= a[0] * c[n - 1] / gamma;
  auto thomas = [&](std::vector<double> rhs) {
    std::vector<double> cp(n), x(n);
    double denom = b[0];
    cp[0] = c[0] / denom;
    rhs[0] /= denom;
    for (std::size_t i = 1; i < n; ++i) {
      denom = b[i] - a[i] * cp[i - 1];
      cp[i] = c[i] / denom;
      rhs[i] = (rhs[i] - a[i] * rhs[i - 1]) / denom;
    }
    x[n - 1] = rhs[n - 1];
    for (std::size_t i = n - 1; i-- > 0;) x[i] = rhs[i] - cp[i] * x[i + 1];
    return x;
  };
  std::vector<double> x = thomas(d);
  std::vector<double> u(n, 0.0);
  u[0] = gamma;
  u[n - 1] = c[n - 1];
  const std::vector<double> z = thomas(u);
  const double factor = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
  for (std::size_t i = 0; i < n; ++i) x[i] -= factor * z[i];
  return x;
}

}  // namespace

PeriodicSpline::PeriodicSpline(std::vector<double> x, std::vector<double> y)
    : x_(std::move(x)), y_(std::move(y)) {
  const std::size_t n = x_.size();
  if (n != y_.size()) {
    throw std::invalid_argument("PeriodicSpline: knots (" + std::to_string(n) + ") and values (" +
                                std::to_string(y_.size()) + ") differ in size");
  }
  if (n < 3) throw std::invalid_argument("PeriodicSpline: at least 3 knots are needed");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(x_[i]) || !std::isfinite(y_[i])) {
      throw std::invalid_argument("PeriodicSpline: knot " + std::to_string(i) + " is not finite");
    }
    if (i > 0 && !(x_[i] > x_[i - 1])) {
      throw std::invalid_argument("PeriodicSpline: knots must be strictly increasing (knot " +
                                  std::to_string(i) + ")");
    }
  }
  if (!(x_.back() - x_.front() < kTwoPi)) {
    throw std::invalid_argument("PeriodicSpline: knots must span less than 2*pi");
  }
  x_.push_back(x_.front() + kTwoPi);
  std::vector<double> h(n), a(n), b(n), c(n), d(n);
  for (std::size_t i = 0; i < n; ++i) h[i] = x_[i + 1] - x_[i];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t im = (i + n - 1) % n;
    const std::size_t ip = (i + 1) % n;
    a[i] = h[im] / 6.0;
    b[i] = (h[im] + h[i]) / 3.0;
    c[i] = h[i] / 6.0;
    d[i] = (y_[ip] - y_[i]) / h[i] - (y_[i] - y_[im]) / h[im];
  }
  m_ = SolveCyclicTridiagonal(a, b, c, d);
}

PeriodicSpline::Sample PeriodicSpline::Evaluate(double x) const {
  const std::size_t n = y_.size();
  double t = x - x_.front();
  t -= kTwoPi * std::floor(t / kTwoPi);
  t += x_.front();
  // Interval k with x_[k] <= t < x_[k+1].
  std::size_t k = static_cast<std::size_t>(std::upper_bound(x_.begin(), x_.end(), t) - x_.begin());
  k = std::clamp<std::size_t>(k, 1, n) - 1;
  const std::size_t kp = (k + 1) % n;
  const double h = x_[k + 1] - x_[k];
  const double A = (x_[k + 1] - t) / h;
  const double B = 1.0 - A;
  Sample s;
  s.value =
      A * y_[k] + B * y_[kp] + ((A * A * A - A) * m_[k] + (B * B * B - B) * m_[kp]) * h * h / 6.0;
  s.first = (y_[kp] - y_[k]) / h - (3.0 * A * A - 1.0) / 6.0 * h * m_[k] +
            (3.0 * B * B - 1.0) / 6.0 * h * m_[kp];
  s.second = A * m_[k] + B * m_[kp];
  return s;
}

}  // namespace palm::sim
