#pragma once

#include <Eigen/Core>
#include <numbers>
#include <vector>

#include "palm/sim/object_shape.h"

namespace palm::sim {

/// Geometry and limits of one ModBot finger: a planar closed chain with two actuated joints at the
/// base (the paper's four-bar; with `ground_length` > 0 it is a five-bar).
///
/// All quantities are in the finger's base frame (origin at joint 1, x along the base direction):
///   - joint 1 at the origin drives link 1 (length l1, absolute angle q1): elbow E1 = l1·u(q1);
///   - joint 4 at (ground_length, 0), coaxial with joint 1 by default, drives link 4 (length l4,
///     absolute angle q4): elbow E4 = (ground_length, 0) + l4·u(q4);
///   - link 2 (l2) from E1 and link 3 (l3) from E4 meet at the passive joint P, on the side of the
///     directed line E1→E4 chosen by `assembly_branch` (+1: left, -1: right);
///   - the end effector extends link 2 beyond P by `extension`: X = E1 + (l2+extension)/l2·(P-E1).
/// The defaults form a parallelogram (l1 = l3, l2 = l4), so X = l1·u(q1) + (l2+extension)·u(q4).
/// Physical bounds of LinkageParams (Validate()): link lengths [m], joint torques [N m], joint
/// speeds [rad/s], and the workspace sampling (its cost grows as grid^2 and rays).
inline constexpr double kMaxLength = 1.0;
inline constexpr double kMaxTorque = 100.0;
inline constexpr double kMaxJointSpeed = 1000.0;  ///< [rad/s]
inline constexpr int kMaxWorkspaceGrid = 201;
inline constexpr int kMaxWorkspaceRays = 720;

struct LinkageParams {
  double l1 = 0.05;            ///< [m] link 1 (driven by joint 1).
  double l2 = 0.07;            ///< [m] link 2 (carries the end effector).
  double l3 = 0.05;            ///< [m] link 3.
  double l4 = 0.07;            ///< [m] link 4 (driven by joint 4).
  double extension = 0.03;     ///< [m] end effector beyond the passive joint, along link 2, >= 0.
  double ground_length = 0.0;  ///< [m] distance from joint 1 to joint 4 along base x, >= 0.
  int assembly_branch = +1;    ///< +1 or -1, see above.
  double q1_min = std::numbers::pi / 3.0;         ///< [rad] joint 1 range lower bound.
  double q1_max = 7.0 * std::numbers::pi / 9.0;   ///< [rad] joint 1 range upper bound (140°).
  double q4_min = -std::numbers::pi / 6.0;        ///< [rad] joint 4 range lower bound (-30°).
  double q4_max = 5.0 * std::numbers::pi / 18.0;  ///< [rad] joint 4 range upper bound (50°).
  double tau1_max = 1.0;                          ///< [N·m] joint 1 torque limit (symmetric), > 0.
  double tau4_max = 1.0;                          ///< [N·m] joint 4 torque limit (symmetric), > 0.
  /// [rad/s] speed limit of each actuated joint (symmetric), > 0. The default is a geared DC
  /// motor's no-load speed at the joint (about 290 rev/min); it bounds how far the endpoint moves
  /// in one step (at 5 ms and l1 = 5 cm, about 8 mm per joint). Not carried by FingerDescriptor:
  /// a world built from a descriptor uses the default.
  double joint_speed_max = 30.0;
  double singularity_tolerance = 0.05;  ///< Configurations with SingularityMeasure() below this
                                        ///< are singular (excluded from the workspace), in (0,1).
  int workspace_grid = 41;              ///< Samples per joint for the reachable-set cloud, 5..201.
  int workspace_rays = 48;              ///< Rays for the usable-workspace boundary, 8..720.

  /// @throws std::invalid_argument naming the field: lengths or limits out of (0, kMax...],
  ///         empty joint ranges (min >= max, or wider than 2π), branch not ±1, tolerances out of
  ///         range, grid/ray counts out of their bounds. Loop closure is checked by the Linkage
  ///         constructor.
  void Validate() const;

  bool operator==(const LinkageParams&) const = default;
};

/// Positions of the linkage's joints for one configuration, base frame [m].
struct LinkagePose {
  Eigen::Vector2d elbow1;    ///< E1, end of link 1.
  Eigen::Vector2d elbow4;    ///< E4, end of link 4.
  Eigen::Vector2d passive;   ///< P, the passive joint closing the loop.
  Eigen::Vector2d endpoint;  ///< X, the end effector centre.
};

/// Kinematics, statics and workspace of a ModBot linkage. q = (q1, q4) [rad] are the absolute
/// angles of the two actuated joints; everything is in the base frame. Immutable after
/// construction; every query except the constructor is allocation-free.
class Linkage {
 public:
  /// Validates `params`, samples the reachable set and builds the usable workspace.
  /// @throws std::invalid_argument from LinkageParams::Validate(), or if the link lengths cannot
  ///         close the loop anywhere in the joint ranges ("LinkageParams: link lengths ... cannot
  ///         close"), or if no non-singular configuration exists.
  explicit Linkage(const LinkageParams& params);

  /// Forward kinematics. Returns false (pose untouched) if the loop cannot close at q.
  bool ForwardKinematics(const Eigen::Vector2d& q, LinkagePose* pose) const;
  /// Jacobian ∂X/∂q [m/rad] (2×2, columns q1, q4). Returns false if the loop cannot close or is
  /// singular (links 2 and 3 collinear), leaving *jacobian untouched.
  bool Jacobian(const Eigen::Vector2d& q, Eigen::Matrix2d* jacobian) const;
  /// Inverse kinematics: actuated angles q with X(q) = endpoint inside the joint ranges and in the
  /// configured assembly branch; of the (up to four) solutions, the one nearest `q_hint`. Returns
  /// false (q untouched) if none exists.
  bool InverseKinematics(const Eigen::Vector2d& endpoint, const Eigen::Vector2d& q_hint,
                         Eigen::Vector2d* q) const;

  /// Distance from singularity in [0, 1]: the smaller of |sin| of the angle between links 2 and 3
  /// (loop-closure singularity) and of the angle between the Jacobian's columns (boundary
  /// singularity). 0 if the loop cannot close.
  double SingularityMeasure(const Eigen::Vector2d& q) const;
  /// SingularityMeasure(q) < params().singularity_tolerance.
  bool IsSingular(const Eigen::Vector2d& q) const;
  /// True if q is inside both joint ranges (angles compared modulo 2π).
  bool InJointRange(const Eigen::Vector2d& q) const;

  /// Torques [N·m] clipped to ±tau1_max, ±tau4_max (NaN entries become 0).
  Eigen::Vector2d ClipTorques(const Eigen::Vector2d& tau) const;
  /// Endpoint force [N] produced by joint torques tau [N·m] at q: b = J⁻ᵀ·ClipTorques(tau)
  /// (so that τ = Jᵀb). Near singularities a damped least-squares inverse bounds the result.
  /// Returns zero if the loop cannot close at q.
  Eigen::Vector2d EndpointForce(const Eigen::Vector2d& q, const Eigen::Vector2d& tau) const;

  /// True if an IK solution exists at `endpoint` [m] that is not singular.
  bool IsReachable(const Eigen::Vector2d& endpoint) const;
  /// Reachable, non-singular endpoints sampled on a workspace_grid² grid of joint ranges [m].
  const std::vector<Eigen::Vector2d>& ReachableSamples() const { return samples_; }
  /// Centre x_w of the usable workspace [m] (centroid of the reachable samples, or the endpoint
  /// at mid joint range if that centroid is not reachable).
  const Eigen::Vector2d& WorkspaceCentre() const { return centre_; }
  /// Usable workspace boundary as a star-shaped curve about WorkspaceCentre(): along each ray
  /// from the centre, the reachable distance before the first unreachable point.
  const ObjectShape& WorkspaceBoundary() const { return boundary_; }
  /// True if `endpoint` [m] is inside the usable workspace.
  bool InWorkspace(const Eigen::Vector2d& endpoint) const;
  /// Signed distance [m] from `endpoint` to the usable workspace boundary: positive inside.
  double WorkspaceDistance(const Eigen::Vector2d& endpoint) const;

  /// The parameters this linkage was built from.
  const LinkageParams& params() const { return params_; }

 private:
  bool Loop(const Eigen::Vector2d& q, LinkagePose* pose) const;
  ObjectShape BuildWorkspace();  // Fills samples_ and centre_, returns the boundary.
  // BuildWorkspace() once per distinct parameter set in a process (it samples thousands of
  // configurations, ~0.1 s): a node that learns a finger like those it has builds it at once.
  ObjectShape CachedWorkspace();

  LinkageParams params_;
  std::vector<Eigen::Vector2d> samples_;
  Eigen::Vector2d centre_;
  ObjectShape boundary_;
};

}  // namespace palm::sim
