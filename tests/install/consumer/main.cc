// Splits a wrench between two opposed fingers with palm's installed contact-force QP and prints
// the result as one JSON line; exit code 0 when the QP reached the wrench.
#include <array>
#include <cmath>
#include <cstdio>

#include "palm/coordinator/contact_force_qp.h"

int main() {
  palm::coordinator::ContactForceQp qp;
  // Two fingers on a circle of radius 0.05 m at +x and -x, outward normals; lift by 1 N along y.
  const std::array<palm::coordinator::ContactInput, 2> contacts{{
      {.id = 0, .offset = {0.05, 0.0}, .normal = {1.0, 0.0}, .max_force = 20.0},
      {.id = 1, .offset = {-0.05, 0.0}, .normal = {-1.0, 0.0}, .max_force = 20.0},
  }};
  std::array<Eigen::Vector2d, 2> forces{};
  const auto result = qp.Solve(Eigen::Vector3d(0.0, 1.0, 0.0), contacts, forces);
  // The known answer: half the lift each, nothing along x (the default regularisation of 1e-5
  // leaves a residual of a few micronewtons).
  const bool ok = result.status == palm::coordinator::QpStatus::kOk && result.residual < 1e-4 &&
                  std::abs(forces[0].y() - 0.5) < 1e-4 && std::abs(forces[1].y() - 0.5) < 1e-4 &&
                  std::abs(forces[0].x()) < 1e-4 && std::abs(forces[1].x()) < 1e-4;
  std::printf("{\"status\": %d, \"residual\": %.3e, \"fy\": [%.6f, %.6f], \"ok\": %s}\n",
              static_cast<int>(result.status), result.residual, forces[0].y(), forces[1].y(),
              ok ? "true" : "false");
  return ok ? 0 : 1;
}
