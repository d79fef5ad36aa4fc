#pragma once

// Test and benchmark fixture: n contacts evenly around a disc of radius 3 cm (first at 0.1 rad),
// outward normals, each bounded by `max_force` [N].

#include <cmath>
#include <limits>
#include <vector>

#include "palm/coordinator/contact_force_qp.h"

namespace palm::coordinator {

inline std::vector<ContactInput> RingContacts(
    int n, double max_force = std::numeric_limits<double>::infinity()) {
  std::vector<ContactInput> c(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double th = 2.0 * M_PI * i / n + 0.1;
    c[i].id = i;
    c[i].normal = {std::cos(th), std::sin(th)};
    c[i].offset = 0.03 * c[i].normal;
    c[i].max_force = max_force;
  }
  return c;
}

}  // namespace palm::coordinator
