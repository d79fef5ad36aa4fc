#pragma once

// Test/benchmark helper: a circular translation with a sinusoidal angle, sampled every dt.

#include <cmath>

#include "palm/planner/types.h"

namespace palm::planner::testing {

/// n + 1 samples from t0: pose (r cos wt, r sin wt, a sin t) with its derivatives.
inline Reference CircleReference(double t0, int n, double dt, double radius = 0.05,
                                 double omega = 2.0, double angle_amplitude = 0.3) {
  Reference ref;
  ref.points.reserve(static_cast<std::size_t>(n + 1));
  for (int j = 0; j <= n; ++j) {
    const double t = t0 + j * dt;
    const double c = std::cos(omega * t);
    const double s = std::sin(omega * t);
    ReferencePoint p;
    p.pose = {radius * c, radius * s, angle_amplitude * std::sin(t)};
    p.velocity = {-radius * omega * s, radius * omega * c, angle_amplitude * std::cos(t)};
    p.acceleration = {-radius * omega * omega * c, -radius * omega * omega * s,
                      -angle_amplitude * std::sin(t)};
    ref.points.push_back(p);
  }
  return ref;
}

}  // namespace palm::planner::testing
