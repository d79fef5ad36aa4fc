#include "palm/coordinator/force_field.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace palm::coordinator {

void ForceFieldSettings::Validate() const {
  auto check = [](double v, const char* name, bool strict) {
    if (!std::isfinite(v) || (strict ? !(v > 0.0) : !(v >= 0.0))) {
      throw std::invalid_argument(std::string("ForceFieldSettings: ") + name +
                                  " must be finite and " + (strict ? "> 0" : ">= 0"));
    }
  };
  check(k_e, "k_e", false);
  check(length_scale, "length_scale", true);
  check(k_s, "k_s", false);
  check(a, "a", false);
  check(k_k, "k_k", false);
  check(break_weight, "break_weight", true);
}

ForceField::ForceField(const ForceFieldSettings& settings) : settings_(settings) {
  settings_.Validate();
}

FieldOutput ForceField::Evaluate(const FieldInput& in, const Workspace& workspace) const {
  FieldOutput out;
  const Eigen::Vector2d x_w = workspace.centre();
  if (!workspace.Contains(in.position)) {
    out.region = FieldRegion::kOutside;
    out.force = settings_.k_k * (x_w - in.position);
    return out;
  }
  const double dw2 = (in.position - x_w).squaredNorm();
  const double l2 = settings_.length_scale * settings_.length_scale;
  out.attraction = settings_.k_e * (in.attractor - in.position) / (1.0 + dw2 / l2);
  const double d_obj2 = (in.position - in.object_centre).squaredNorm();
  out.push_off = settings_.k_s * std::sqrt(dw2) * std::exp(-settings_.a * d_obj2) * in.normal;
  out.force = out.attraction + out.push_off;
  return out;
}

bool ForceField::FieldWins(const Eigen::Vector2d& field_force, const Eigen::Vector2d& contact_force,
                           const Eigen::Vector2d& normal) const {
  return settings_.break_weight * field_force.dot(normal) > -contact_force.dot(normal);
}

}  // namespace palm::coordinator
