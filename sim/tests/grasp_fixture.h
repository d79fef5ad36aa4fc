#pragma once

#include <Eigen/LU>
#include <cmath>
#include <numbers>

#include "palm/sim/world.h"

namespace palm::sim::testing {

/// A world with `n` fingers touching `shape` at θ_k = π/2 + 2πk/n (sphere centres on the surface),
/// each commanded with a squeeze `squeeze` [N] towards the centre of mass plus its share of
/// gravity compensation. For shapes symmetric about body y this is an exact static equilibrium.
/// A minimal grasp controller for tests and benchmarks (allocation-free): every finger in contact
/// squeezes with `squeeze` [N] towards the object's centre of mass, corrected by the minimum-norm
/// force set (over the fingers in contact) that makes the total wrench on the object exactly
/// (0, m_o·g, 0) for the current contact geometry; each finger also carries its own weight.
/// Constant world-frame squeeze forces through sticky contacts are a genuinely unstable load
/// (rotation by δ gives a torque ∝ +δ), so the squeeze direction follows the object.
/// With `via_torques`, fingers whose id is even receive the equivalent joint torques τ = Jᵀb
/// instead (exercising the linkage path of World::Step()).
inline void ApplyGraspForces(World& world, double squeeze, bool via_torques = false) {
  const WorldConfig& config = world.config();
  const Eigen::Vector2d x_o = world.object().pose.head<2>();
  Eigen::Matrix<double, 3, 2 * kMaxFingers> grasp =
      Eigen::Matrix<double, 3, 2 * kMaxFingers>::Zero();
  std::array<Eigen::Vector2d, kMaxFingers> force{};
  Eigen::Vector3d wrench(0.0, config.object.mass * config.gravity, 0.0);
  const auto states = world.fingers();
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (!states[i].in_contact) continue;
    const Eigen::Vector2d lever = states[i].position - x_o;
    force[i] = -squeeze * lever.normalized();
    grasp.block<2, 2>(0, 2 * i).setIdentity();
    grasp(2, 2 * i) = -lever.y();
    grasp(2, 2 * i + 1) = lever.x();
    wrench -= grasp.block<3, 2>(0, 2 * i) * force[i];
  }
  const Eigen::Matrix3d ggt = grasp * grasp.transpose();
  const Eigen::Vector3d y = ggt.inverse() * wrench;
  for (std::size_t i = 0; i < states.size(); ++i) {
    if (!states[i].in_contact) continue;
    const double weight =
        config.gravity_on_fingers ? world.finger_config(states[i].id).mass * config.gravity : 0.0;
    const Eigen::Vector2d b =
        force[i] + grasp.block<3, 2>(0, 2 * i).transpose() * y + Eigen::Vector2d(0.0, weight);
    const int id = states[i].id;
    Eigen::Matrix2d jac;
    if (via_torques && id % 2 == 0 && world.linkage(id).Jacobian(states[i].joint_angles, &jac)) {
      const double c = std::cos(world.finger_config(id).base_angle);
      const double s = std::sin(world.finger_config(id).base_angle);
      const Eigen::Vector2d local(c * b.x() + s * b.y(), -s * b.x() + c * b.y());
      (void)world.SetJointTorques(id, jac.transpose() * local);
    } else {
      (void)world.SetEndpointForce(id, b);
    }
  }
}

inline World MakeGraspWorld(int n, const ShapeConfig& shape, double squeeze, double gravity = 9.81,
                            double friction = std::numeric_limits<double>::infinity()) {
  WorldConfig config;
  config.gravity = gravity;
  config.object.shape = shape;
  World world(config);
  const ObjectShape& s = world.object_shape();
  FingerConfig finger;
  finger.friction = friction;
  for (int k = 0; k < n; ++k) {
    const double theta = std::numbers::pi / 2 + 2 * std::numbers::pi * k / n;
    const Eigen::Vector2d target = s.Point(theta) + finger.radius * s.Normal(theta);
    world.AddFinger(k, PlaceFingerBase(finger, target, theta + std::numbers::pi));
    const Eigen::Vector2d u(std::cos(theta), std::sin(theta));
    const Eigen::Vector2d b =
        -squeeze * u + Eigen::Vector2d(0.0, (config.object.mass / n + finger.mass) * gravity);
    (void)world.SetEndpointForce(k, b);
  }
  return world;
}

}  // namespace palm::sim::testing
