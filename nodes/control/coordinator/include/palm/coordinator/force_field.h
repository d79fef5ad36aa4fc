#pragma once

// The Force-Cost field of the paper (eqs. 14-17), world frame, SI units:
//   inside the workspace   F_t = F_e + F_s                                           (16)
//     F_e = K_e (x_c - x) / (1 + ||x - x_w||^2 / l^2)                                (14)
//     F_s = K_s n ||x - x_w|| exp(-a ||x - x_o||^2)                                  (15)
//   outside the workspace  F_t = K_k (x_w - x)                                       (17)
// Sign convention: the paper writes (x - x_c) in (14) and (x - x_w) in (17); we use (x_c - x) and
// (x_w - x) so that F_e pulls the finger TOWARD the object (attractor x_c) and (17) springs it BACK
// toward the workspace centre, as the text describes. n is the object's outward surface normal at
// the point nearest the finger, so F_s pushes off the surface; it grows with the distance from the
// workspace centre and vanishes (Gaussian) away from the object centre x_o.
// The length scale l generalises the paper's "1 +" (l = 1 m gives eq. 14 literally).

#include <Eigen/Core>

#include "palm/coordinator/workspace.h"

namespace palm::coordinator {

/// Gains of the field; every field has a default.
struct ForceFieldSettings {
  double k_e = 40.0;           // K_e [N/m]: attraction toward x_c
  double length_scale = 0.03;  // l [m]: distance from x_w at which F_e is halved
  double k_s = 150.0;          // K_s [N/m]: push-off gain (times ||x - x_w||)
  double a = 800.0;            // a [1/m^2]: Gaussian width of F_s about the object centre
  double k_k = 200.0;          // K_k [N/m]: spring back into the workspace (eq. 17)
  double break_weight = 1.0;   // weight on the field's normal component in the break comparison

  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

enum class FieldRegion { kInside, kOutside };

/// Inputs of one evaluation.
struct FieldInput {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();       // x: finger endpoint [m]
  Eigen::Vector2d attractor = Eigen::Vector2d::Zero();      // x_c: object centre or target point
  Eigen::Vector2d object_centre = Eigen::Vector2d::Zero();  // x_o: for the Gaussian of F_s
  Eigen::Vector2d normal = Eigen::Vector2d::UnitX();        // n: outward unit surface normal
};

/// Field value and its parts.
struct FieldOutput {
  Eigen::Vector2d force = Eigen::Vector2d::Zero();       // F_t [N]
  Eigen::Vector2d attraction = Eigen::Vector2d::Zero();  // F_e [N] (zero outside)
  Eigen::Vector2d push_off = Eigen::Vector2d::Zero();    // F_s [N] (zero outside)
  FieldRegion region = FieldRegion::kInside;
};

/// Stateless field evaluator.
class ForceField {
 public:
  /// Throws std::invalid_argument if `settings` is invalid.
  explicit ForceField(const ForceFieldSettings& settings = {});
  /// Evaluates F_t at in.position for `workspace`. Allocates nothing, never throws.
  FieldOutput Evaluate(const FieldInput& in, const Workspace& workspace) const;
  /// The paper's comparison: true when the field's outward-normal component (weighted) exceeds
  /// the contact force's inward-normal component, i.e. the finger should break contact.
  /// @param contact_force force the finger applies on the object [N]; @param normal outward n.
  bool FieldWins(const Eigen::Vector2d& field_force, const Eigen::Vector2d& contact_force,
                 const Eigen::Vector2d& normal) const;
  const ForceFieldSettings& settings() const { return settings_; }

 private:
  ForceFieldSettings settings_;
};

}  // namespace palm::coordinator
