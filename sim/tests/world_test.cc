#include "palm/sim/world.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "grasp_fixture.h"
#include "test_util.h"

namespace palm::sim {
namespace {

constexpr double kPi = std::numbers::pi;
using testing::ApplyGraspForces;
using testing::ErrorOf;
using testing::MakeGraspWorld;

ShapeConfig Disc() {
  return ShapeConfig{};
}

ShapeConfig RoundedBox() {
  ShapeConfig c;
  c.kind = ShapeConfig::Kind::kRoundedRectangle;
  c.half_width = 0.045;
  c.half_height = 0.035;
  c.corner_radius = 0.015;
  return c;
}

WorldConfig ZeroGravity() {
  WorldConfig c;
  c.gravity = 0.0;
  return c;
}

// A free finger far from the object, at rest.
FingerConfig FarFinger(const Eigen::Vector2d& at) {
  FingerConfig f;
  f.initial_position = at;
  return f;
}

TEST(WorldTest, FreeFlyingObjectConservesEnergyExactly) {
  World world(ZeroGravity());
  world.SetObjectState({{0.0, 0.0, 0.0}, {0.1, -0.05, 0.5}});
  const double e0 = world.KineticEnergy();
  for (int i = 0; i < 1000; ++i) world.Step();
  EXPECT_NEAR(world.KineticEnergy(), e0, 1e-15);
  EXPECT_NEAR(world.object().pose.x(), 0.1 * 5.0, 1e-12);
  EXPECT_NEAR(world.object().pose.z(), 0.5 * 5.0, 1e-12);
}

TEST(WorldTest, ObjectFallsUnderGravityWithSymplecticEuler) {
  World world{WorldConfig{}};
  for (int i = 0; i < 200; ++i) world.Step();
  EXPECT_NEAR(world.time(), 1.0, 1e-12);
  EXPECT_NEAR(world.object().velocity.y(), -9.81, 1e-12);
  // Symplectic Euler: y_N = -g dt² N(N+1)/2.
  EXPECT_NEAR(world.object().pose.y(), -9.81 * 0.005 * 0.005 * 200 * 201 / 2, 1e-12);
}

TEST(WorldTest, CollisionConservesMomentum) {
  World world(ZeroGravity());
  // A finger flying at the disc above its centre (so the object also spins), no actuation: the
  // plastic impact conserves linear and angular momentum; with nothing pressing the finger on,
  // it then leaves again (holding it would need a pulling, centripetal contact force).
  world.AddFinger(7, FarFinger({-0.08, 0.02}));
  world.SetFingerState(7, {-0.08, 0.02}, {0.5, 0.0});
  const Eigen::Vector2d p0 = world.LinearMomentum();
  const double l0 = world.AngularMomentum();
  const double e0 = world.KineticEnergy();
  for (int i = 0; i < 100; ++i) world.Step();
  EXPECT_NEAR((world.LinearMomentum() - p0).norm(), 0.0, 1e-14);
  EXPECT_NEAR(world.AngularMomentum(), l0, 1e-14);
  EXPECT_LT(world.KineticEnergy(), e0 - 1e-3);  // perfectly plastic: energy was lost
  EXPECT_GT(world.object().velocity.x(), 0.0);
  EXPECT_LT(world.object().velocity.z(), 0.0);  // hit above the centre, pushing +x: clockwise
}

TEST(WorldTest, ContactOnsetMatchesVelocities) {
  WorldConfig config = ZeroGravity();
  config.stabilization = 0.0;
  World world(config);
  const Eigen::Vector2d start = 0.055 * Eigen::Vector2d(-std::cos(0.3), std::sin(0.3));
  world.AddFinger(7, FarFinger(start));
  world.SetFingerState(7, start, {0.5, 0.0});
  const Eigen::Vector2d push(1.0, 0.0);
  ASSERT_TRUE(world.SetEndpointForce(7, push));
  const Eigen::Vector2d p0 = world.LinearMomentum();
  int steps = 0;
  while (!world.finger(7).in_contact && steps < 10) {
    world.Step();
    ++steps;
  }
  ASSERT_TRUE(world.finger(7).in_contact);
  // Only the actuator force changes the total momentum.
  EXPECT_NEAR((world.LinearMomentum() - p0 - steps * config.time_step * push).norm(), 0.0, 1e-14);
  // The finger moves with the material point it touches.
  const FingerState& f = world.finger(7);
  const Eigen::Vector2d lever = f.position - world.object().pose.head<2>();
  const Eigen::Vector2d material =
      world.object().velocity.head<2>() +
      world.object().velocity.z() * Eigen::Vector2d(-lever.y(), lever.x());
  // Matched exactly when solved; reported after the position update, the lever has turned a little
  // (O(dt·ω·v)), hence 1e-4 m/s against an approach speed of 0.5 m/s.
  EXPECT_NEAR((f.velocity - material).norm(), 0.0, 1e-4);
  EXPECT_NEAR(f.contact_normal.norm(), 1.0, 1e-12);
  EXPECT_NEAR((f.contact_point + 0.005 * f.contact_normal - f.position).norm(), 0.0, 1e-4);
  EXPECT_LT(f.contact_force.dot(f.contact_normal), 0.0);
}

TEST(WorldTest, FingerFingerCollisionConservesMomentum) {
  World world(ZeroGravity());
  world.AddFinger(1, FarFinger({0.3, 0.3}));
  world.AddFinger(2, FarFinger({0.32, 0.3}));
  world.SetFingerState(1, {0.3, 0.3}, {0.4, 0.0});
  world.SetFingerState(2, {0.32, 0.3}, {-0.2, 0.0});
  const Eigen::Vector2d p0 = world.LinearMomentum();
  for (int i = 0; i < 40; ++i) world.Step();
  EXPECT_NEAR((world.LinearMomentum() - p0).norm(), 0.0, 1e-14);
  EXPECT_NEAR(world.finger(1).velocity.x(), world.finger(2).velocity.x(), 1e-12);  // plastic
  EXPECT_GE((world.finger(2).position - world.finger(1).position).norm(), 0.01 - 1e-12);
}

TEST(WorldTest, TwoOpposedFingersHoldAFreeObjectWithoutDrift) {
  World world = MakeGraspWorld(2, Disc(), 5.0, 0.0);
  for (int i = 0; i < 1000; ++i) {
    ApplyGraspForces(world, 5.0);
    world.Step();
  }
  EXPECT_LT(world.object().pose.head<2>().norm(), 1e-9);
  EXPECT_LT(std::abs(world.object().pose.z()), 1e-9);
  for (const FingerState& f : world.fingers()) {
    EXPECT_TRUE(f.in_contact);
    EXPECT_NEAR(f.contact_force.norm(), 5.0, 1e-6);
  }
}

// The acceptance test: a three-finger grasp of a rounded box under gravity, constant
// squeeze plus gravity compensation, at rest for 5 s.
TEST(WorldTest, ThreeFingerGraspOfRoundedBoxHoldsStillForFiveSeconds) {
  World world = MakeGraspWorld(3, RoundedBox(), 4.0);
  for (int i = 0; i < 1000; ++i) {
    ApplyGraspForces(world, 4.0);
    world.Step();
    ASSERT_EQ(world.fingers().size(), 3u);
    for (const FingerState& f : world.fingers()) ASSERT_TRUE(f.in_contact) << "step " << i;
  }
  EXPECT_NEAR(world.time(), 5.0, 1e-12);
  EXPECT_LT(world.object().pose.head<2>().norm(), 1e-6);  // stated bound: 1 µm
  EXPECT_LT(std::abs(world.object().pose.z()), 1e-5);     // and 10 µrad
  Eigen::Vector2d total = Eigen::Vector2d::Zero();
  for (const FingerState& f : world.fingers()) {
    total += f.contact_force;
    EXPECT_LT(f.contact_force.dot(f.contact_normal), 0.0);  // pushing, never pulling
    EXPECT_TRUE(f.joints_valid);
  }
  EXPECT_NEAR((total - Eigen::Vector2d(0.0, 0.5 * 9.81)).norm(), 0.0, 1e-6);
}

TEST(WorldTest, ContactForcesEqualPaperEquation11) {
  // Two fingers touching a free object at rest, arbitrary forces: the world's contact forces equal
  // w = A⁺b of eqs. 7-11 (corrected for signs), with A assembled explicitly here.
  WorldConfig config;
  config.stabilization = 0.0;
  config.object.shape = RoundedBox();
  World world(config);
  const ObjectShape& s = world.object_shape();
  const double thetas[2] = {0.3, 2.5};
  const Eigen::Vector2d forces[2] = {{-3.0, 1.0}, {2.0, -1.5}};
  FingerConfig finger;
  for (int k = 0; k < 2; ++k) {
    const Eigen::Vector2d target = s.Point(thetas[k]) + finger.radius * s.Normal(thetas[k]);
    world.AddFinger(k, PlaceFingerBase(finger, target, thetas[k] + kPi));
    ASSERT_TRUE(world.SetEndpointForce(k, forces[k]));
  }
  Eigen::Vector2d levers[2] = {world.finger(0).position, world.finger(1).position};
  world.Step();
  ASSERT_TRUE(world.finger(0).in_contact && world.finger(1).in_contact);

  const double mo = config.object.mass, jo = config.object.inertia, mi = finger.mass;
  const double g = config.gravity;
  Eigen::Matrix<double, 7, 7> a = Eigen::Matrix<double, 7, 7>::Zero();
  Eigen::Matrix<double, 7, 1> b = Eigen::Matrix<double, 7, 1>::Zero();
  // w = [f1x f1y f2x f2y aox aoy alpha]
  a(0, 0) = a(0, 2) = 1.0;
  a(0, 4) = -mo;
  a(1, 1) = a(1, 3) = 1.0;
  a(1, 5) = -mo;
  b(1) = mo * g;
  for (int k = 0; k < 2; ++k) {
    a(2, 2 * k) = -levers[k].y();
    a(2, 2 * k + 1) = levers[k].x();
  }
  a(2, 6) = -jo;
  for (int k = 0; k < 2; ++k) {
    const int r = 3 + 2 * k;
    a(r, 2 * k) = 1.0;
    a(r + 1, 2 * k + 1) = 1.0;
    a(r, 4) = mi;
    a(r + 1, 5) = mi;
    a(r, 6) = -mi * levers[k].y();
    a(r + 1, 6) = mi * levers[k].x();
    b(r) = forces[k].x();
    b(r + 1) = forces[k].y() - mi * g;
  }
  const Eigen::Matrix<double, 7, 1> w = a.completeOrthogonalDecomposition().solve(b);
  EXPECT_NEAR((world.finger(0).contact_force - w.segment<2>(0)).norm(), 0.0, 1e-9);
  EXPECT_NEAR((world.finger(1).contact_force - w.segment<2>(2)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(world.object().velocity.x(), w(4) * config.time_step, 1e-12);
  EXPECT_NEAR(world.object().velocity.y(), w(5) * config.time_step, 1e-12);
  EXPECT_NEAR(world.object().velocity.z(), w(6) * config.time_step, 1e-10);
}

TEST(WorldTest, ContactOnsetAndReleaseOnAPinnedObject) {
  WorldConfig config = ZeroGravity();
  config.object_pinned = true;
  World world(config);
  world.AddFinger(0, FarFinger({-0.07, 0.0}));
  ASSERT_TRUE(world.SetEndpointForce(0, {2.0, 0.0}));
  int steps = 0;
  while (!world.finger(0).in_contact && steps < 500) {
    world.Step();
    ++steps;
  }
  ASSERT_TRUE(world.finger(0).in_contact);
  for (int i = 0; i < 20; ++i) world.Step();
  const FingerState& f = world.finger(0);
  EXPECT_NEAR((f.contact_force - Eigen::Vector2d(2.0, 0.0)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(f.contact_angle, kPi, 1e-6);
  EXPECT_NEAR(f.position.x(), -0.055, 1e-5);  // sphere resting on the surface
  EXPECT_LT(f.velocity.norm(), 1e-6);
  EXPECT_EQ(world.object().pose, Eigen::Vector3d::Zero());
  // Pulling away releases the contact in the very next step, and the finger leaves.
  ASSERT_TRUE(world.SetEndpointForce(0, {-1.0, 0.0}));
  world.Step();
  EXPECT_FALSE(world.finger(0).in_contact);
  EXPECT_EQ(world.finger(0).contact_force, Eigen::Vector2d::Zero());
  for (int i = 0; i < 10; ++i) world.Step();
  EXPECT_FALSE(world.finger(0).in_contact);
  EXPECT_LT(world.finger(0).position.x(), -0.056);
}

TEST(WorldTest, FiniteFrictionSlipsOutsideTheConeAndSticksInside) {
  for (const double mu : {0.5, 1.0}) {
    WorldConfig config = ZeroGravity();
    config.object_pinned = true;
    World world(config);
    FingerConfig finger = FarFinger({-0.055, 0.0});
    finger.friction = mu;
    world.AddFinger(0, finger);
    ASSERT_TRUE(world.SetEndpointForce(0, {2.0, 1.5}));  // normal 2 N, tangential 1.5 N
    for (int i = 0; i < 10; ++i) world.Step();
    const FingerState& f = world.finger(0);
    ASSERT_TRUE(f.in_contact);
    const Eigen::Vector2d n = f.contact_normal;
    const Eigen::Vector2d t(-n.y(), n.x());
    const double fn = -f.contact_force.dot(n);
    const double ft = f.contact_force.dot(t);
    if (mu < 1.0) {
      EXPECT_TRUE(f.slipping);
      // The force was solved with the normal at the start of the step; the reported normal is the
      // one after sliding (about 0.3 rad in 10 steps), hence the loose ratio bound.
      EXPECT_NEAR(std::abs(ft) / fn, mu, 0.25 * mu);
      EXPECT_GT(f.position.y(), 0.001);               // slid up along the disc
      EXPECT_NEAR((f.position).norm(), 0.055, 1e-3);  // but stays on the surface
    } else {
      EXPECT_FALSE(f.slipping);
      EXPECT_NEAR(f.position.y(), 0.0, 1e-6);
      EXPECT_NEAR(std::abs(ft), 1.5, 1e-6);
    }
  }
}

TEST(WorldTest, RemovingAFingerMidContactLeavesAConsistentState) {
  World world = MakeGraspWorld(3, Disc(), 4.0);
  for (int i = 0; i < 50; ++i) {
    ApplyGraspForces(world, 4.0);
    world.Step();
  }
  world.RemoveFinger(1);
  EXPECT_EQ(world.num_fingers(), 2);
  EXPECT_FALSE(world.HasFinger(1));
  EXPECT_FALSE(world.SetEndpointForce(1, {1.0, 0.0}));
  EXPECT_NE(ErrorOf([&] { world.finger(1); }).find("unknown finger id 1"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { world.RemoveFinger(1); }).find("unknown finger id 1"), std::string::npos);
  ASSERT_EQ(world.fingers()[0].id, 0);
  ASSERT_EQ(world.fingers()[1].id, 2);
  for (int i = 0; i < 20; ++i) world.Step();
  for (const FingerState& f : world.fingers()) {
    EXPECT_TRUE(std::isfinite(f.position.norm()) && std::isfinite(f.contact_force.norm()));
  }
  EXPECT_TRUE(world.object().pose.allFinite());
  // The id can be reused afterwards.
  world.AddFinger(1, FarFinger({0.3, 0.3}));
  EXPECT_EQ(world.fingers()[1].id, 1);
}

TEST(WorldTest, JointTorquesActThroughTheLinkageJacobian) {
  WorldConfig config = ZeroGravity();
  World world(config);
  FingerConfig finger;
  finger.base_position = {0.5, 0.5};
  finger.base_angle = 0.7;
  world.AddFinger(3, finger);
  const FingerState& f = world.finger(3);
  ASSERT_TRUE(f.joints_valid);
  const Linkage& linkage = world.linkage(3);
  Eigen::Matrix2d jac;
  ASSERT_TRUE(linkage.Jacobian(f.joint_angles, &jac));
  const Eigen::Vector2d b_base(0.5, -0.25);
  ASSERT_TRUE(world.SetJointTorques(3, jac.transpose() * b_base));
  const Eigen::Vector2d p0 = f.position;
  world.Step();
  const Eigen::Matrix2d rot = Eigen::Rotation2Dd(0.7).toRotationMatrix();
  EXPECT_NEAR((f.applied_force - rot * b_base).norm(), 0.0, 1e-12);
  EXPECT_NEAR((f.velocity - rot * b_base / finger.mass * config.time_step).norm(), 0.0, 1e-12);
  // Joint angles reported by IK reproduce the endpoint through FK.
  LinkagePose pose;
  ASSERT_TRUE(linkage.ForwardKinematics(f.joint_angles, &pose));
  EXPECT_NEAR((finger.base_position + rot * pose.endpoint - f.position).norm(), 0.0, 1e-12);
  EXPECT_GT((f.position - p0).norm(), 0.0);
  // Torques beyond the limits are clipped.
  ASSERT_TRUE(world.SetJointTorques(3, {100.0, -100.0}));
  world.Step();
  EXPECT_EQ(f.applied_torques, Eigen::Vector2d(1.0, -1.0));
  EXPECT_FALSE(world.SetJointTorques(3, {std::nan(""), 0.0}));
}

TEST(WorldTest, StepIsDeterministic) {
  const auto run = [] {
    World world = MakeGraspWorld(4, RoundedBox(), 3.0, 9.81, 0.8);
    world.AddFinger(9, FarFinger({0.0, 0.2}));
    for (int i = 0; i < 400; ++i) {
      (void)world.SetJointTorques(9, {0.05 * std::sin(0.01 * i), -0.05});
      (void)world.SetEndpointForce(0, {0.5 * std::sin(0.02 * i), -3.0 + 2.0});
      world.Step();
    }
    return world;
  };
  const World a = run();
  const World b = run();
  EXPECT_EQ(std::memcmp(&a.object(), &b.object(), sizeof(ObjectState)), 0);
  ASSERT_EQ(a.fingers().size(), b.fingers().size());
  for (std::size_t i = 0; i < a.fingers().size(); ++i) {
    EXPECT_EQ(a.fingers()[i].position, b.fingers()[i].position);
    EXPECT_EQ(a.fingers()[i].contact_force, b.fingers()[i].contact_force);
    EXPECT_EQ(a.fingers()[i].joint_angles, b.fingers()[i].joint_angles);
  }
}

TEST(WorldTest, RejectsBadConfigurationsWithTheFieldName) {
  WorldConfig config;
  config.object.mass = -1.0;
  EXPECT_NE(ErrorOf([&] { World{config}; }).find("ObjectParams.mass"), std::string::npos);
  config = WorldConfig{};
  config.object.inertia = 0.0;
  EXPECT_NE(ErrorOf([&] { World{config}; }).find("ObjectParams.inertia"), std::string::npos);
  config = WorldConfig{};
  config.time_step = 0.0;
  EXPECT_NE(ErrorOf([&] { World{config}; }).find("WorldConfig.time_step"), std::string::npos);
  config = WorldConfig{};
  config.object.shape.kind = ShapeConfig::Kind::kPolygon;
  EXPECT_NE(ErrorOf([&] { World{config}; }).find("ShapeConfig.points"), std::string::npos);

  World world{WorldConfig{}};
  FingerConfig finger;
  finger.mass = -0.1;
  EXPECT_NE(ErrorOf([&] { world.AddFinger(0, finger); }).find("FingerConfig.mass"),
            std::string::npos);
  finger = FingerConfig{};
  finger.radius = 0.0;
  EXPECT_NE(ErrorOf([&] { world.AddFinger(0, finger); }).find("FingerConfig.radius"),
            std::string::npos);
  finger = FingerConfig{};
  finger.linkage.l2 = 0.001;
  finger.linkage.l3 = 0.001;
  finger.linkage.ground_length = 0.3;
  EXPECT_NE(ErrorOf([&] { world.AddFinger(0, finger); }).find("cannot close"), std::string::npos);
  world.AddFinger(0, FingerConfig{});
  EXPECT_NE(ErrorOf([&] { world.AddFinger(0, FingerConfig{}); }).find("already exists"),
            std::string::npos);
  for (int id = 1; id < kMaxFingers; ++id) world.AddFinger(id, FarFinger({0.5 + id, 0.5}));
  EXPECT_NE(ErrorOf([&] { world.AddFinger(99, FingerConfig{}); }).find("at most"),
            std::string::npos);
}

// A finger in contact with an object that a drive turns at 3 rad/s (the object's state is set
// before every step): the no-slip contact carries the endpoint to its linkage's limit, where it
// stops; the contact then yields and the object feels only the finger's actuator force.
struct DrivenContact {
  World::Limits limits;
  int limit_steps = 0, slips = 0, breaks = 0, max_force_excess_steps = 0;
  int unreachable_steps = 0, too_fast_steps = 0, object_mismatch_steps = 0;
  Eigen::Vector2d first_limit_position{0, 0};
  double farthest_after_limit = 0.0;  // [m] from first_limit_position
};

DrivenContact RunDrivenContact(double friction, const Eigen::Vector2d& press) {
  World world(ZeroGravity());
  // The contact point on the disc's left side is the workspace centre; the object turns
  // counter-clockwise, so it carries the endpoint downwards until the linkage's limit.
  FingerConfig f = PlaceFingerBase(FingerConfig{}, {-0.055, 0.0}, 0.0);
  f.friction = friction;
  world.AddFinger(1, f);
  const Linkage& linkage = world.linkage(1);
  const double dt = world.config().time_step;
  const double step_max = f.linkage.joint_speed_max * dt;
  const double omega = 3.0;
  DrivenContact out;
  bool seen_limit = false;
  double theta = 0.0;
  for (int k = 0; k < 400; ++k) {
    world.SetObjectState({{0.0, 0.0, theta}, {0.0, 0.0, omega}});
    EXPECT_TRUE(world.SetEndpointForce(1, press));
    const FingerState before = world.finger(1);
    world.Step();
    theta += omega * dt;
    const FingerState& s = world.finger(1);
    // Always reachable, never faster than the joints turn.
    Eigen::Vector2d q;
    const Eigen::Vector2d local = s.position - f.base_position;
    const Eigen::Vector2d in_base = Eigen::Rotation2Dd(-f.base_angle) * local;
    if (!linkage.InverseKinematics(in_base, s.joint_angles, &q)) ++out.unreachable_steps;
    if ((s.joint_angles - before.joint_angles).cwiseAbs().maxCoeff() > step_max * (1 + 1e-12)) {
      ++out.too_fast_steps;
    }
    // The object felt exactly the contact force (nothing else acts on it: zero gravity).
    const Eigen::Vector3d dv = world.object().velocity - Eigen::Vector3d(0.0, 0.0, omega);
    const double arm =
        Eigen::Vector2d(-before.position.y(), before.position.x()).dot(s.contact_force);
    const Eigen::Vector3d expect(dt * s.contact_force.x() / 0.5, dt * s.contact_force.y() / 0.5,
                                 dt * arm / 6.25e-4);
    // (Not at an onset, whose impulse matches the velocities first.)
    if (before.in_contact && (dv - expect).norm() > 1e-12) ++out.object_mismatch_steps;
    if (!s.at_limit) continue;
    ++out.limit_steps;
    if (!seen_limit) {
      seen_limit = true;
      out.first_limit_position = s.position;
    }
    out.farthest_after_limit =
        std::max(out.farthest_after_limit, (s.position - out.first_limit_position).norm());
    // At most what the actuator gives: |f| <= |b|, and within the friction cone.
    if (s.contact_force.norm() > s.applied_force.norm() * (1 + 1e-12)) {
      ++out.max_force_excess_steps;
    }
    if (!s.in_contact) {
      ++out.breaks;
    } else if ((world.object_shape().Point(s.contact_angle) -
                world.object_shape().Point(before.contact_angle))
                   .norm() > 1e-9) {
      ++out.slips;
    }
  }
  out.limits = world.limits();
  return out;
}

TEST(WorldTest, AFingerCarriedToItsLimitStopsThereAndGivesOnlyItsActuatorForce) {
  // Pressing into the surface with 0.5 N: infinite friction passes all of it on, no more.
  const DrivenContact r = RunDrivenContact(std::numeric_limits<double>::infinity(), {0.5, 0.0});
  EXPECT_EQ(r.unreachable_steps, 0);
  EXPECT_EQ(r.too_fast_steps, 0);
  EXPECT_EQ(r.object_mismatch_steps, 0);
  EXPECT_EQ(r.max_force_excess_steps, 0);
  EXPECT_GT(r.limit_steps, 50);
  // Held at the limit: the endpoint stays where it stopped (within the stop's bisection).
  EXPECT_LT(r.farthest_after_limit, 0.002);
  // The counters are exactly what the steps show.
  EXPECT_EQ(r.limits.limit_contacts, static_cast<std::uint64_t>(r.limit_steps));
  EXPECT_EQ(r.limits.limit_slips, static_cast<std::uint64_t>(r.slips));
  EXPECT_EQ(r.limits.limit_breaks, static_cast<std::uint64_t>(r.breaks));
  EXPECT_GT(r.slips, 0);
  EXPECT_EQ(r.limits.contact_overruns, 0u);
}

TEST(WorldTest, AtItsLimitAFrictionContactGivesAtMostMuTimesItsPress) {
  // Pressing 0.5 N into the surface and 0.3 N along it with mu = 0.2: the object feels the press
  // and at most 0.1 N along the surface.
  const DrivenContact r = RunDrivenContact(0.2, {0.5, 0.3});
  EXPECT_EQ(r.unreachable_steps, 0);
  EXPECT_EQ(r.too_fast_steps, 0);
  EXPECT_EQ(r.object_mismatch_steps, 0);
  EXPECT_EQ(r.max_force_excess_steps, 0);
  EXPECT_EQ(r.limits.limit_contacts, static_cast<std::uint64_t>(r.limit_steps));
  EXPECT_EQ(r.limits.limit_breaks, static_cast<std::uint64_t>(r.breaks));
  EXPECT_EQ(r.limits.contact_overruns, 0u);
}

TEST(WorldTest, AtItsLimitTheContactForceIsTheActuatorsPartIntoTheSurface) {
  // One step with known numbers: the finger at its limit pushes (0.5, -0.3) N at the disc's left
  // side; with mu = 0.2 the object feels the push's part into the surface and at most 0.2 times
  // that along it, exactly.
  World world(ZeroGravity());
  FingerConfig f = PlaceFingerBase(FingerConfig{}, {-0.055, 0.0}, 0.0);
  f.friction = 0.2;
  world.AddFinger(1, f);
  // Turn until the contact (pressed straight in: inside the cone, it sticks) is at its limit,
  // then check the step's force with the tangential push.
  double theta = 0.0;
  for (int k = 0; k < 400 && !world.finger(1).at_limit; ++k) {
    world.SetObjectState({{0.0, 0.0, theta}, {0.0, 0.0, 3.0}});
    const Eigen::Vector2d n =
        Eigen::Rotation2Dd(theta) * world.object_shape().Normal(world.finger(1).contact_angle);
    EXPECT_TRUE(world.SetEndpointForce(1, -0.5 * n));
    world.Step();
    theta += 3.0 * world.config().time_step;
  }
  ASSERT_TRUE(world.finger(1).at_limit);
  ASSERT_TRUE(world.finger(1).in_contact);
  world.SetObjectState({{0.0, 0.0, theta}, {0.0, 0.0, 3.0}});
  EXPECT_TRUE(world.SetEndpointForce(1, {0.5, -0.3}));
  const FingerState before = world.finger(1);
  world.Step();
  const FingerState& s = world.finger(1);
  ASSERT_TRUE(s.at_limit);
  const Eigen::Vector2d n =
      Eigen::Rotation2Dd(theta) * world.object_shape().Normal(before.contact_angle);
  const Eigen::Vector2d t(-n.y(), n.x());
  const double press = -n.dot(Eigen::Vector2d(0.5, -0.3));
  const double along = std::clamp(t.dot(Eigen::Vector2d(0.5, -0.3)), -0.2 * press, 0.2 * press);
  EXPECT_NEAR((s.contact_force - (-press * n + along * t)).norm(), 0.0, 1e-15);
  EXPECT_LE(std::abs(s.contact_force.dot(t)), 0.2 * press + 1e-15);
}

TEST(WorldTest, AnOnsetAfterALimitStepAppliesNoStaleForceAsAnImpulse) {
  // Finger 1 presses 0.5 N on the turning object until it is held at its limit; then finger 2
  // touches down on the other side, so the step begins with an onset impulse over every contact.
  // Finger 1's limit force of the last step must not be applied as an impulse (0.5 N as 0.5 N s:
  // about 1 m/s and 25 rad/s on the object); this step's forces change the object's velocity by
  // about 0.01 m/s and 0.4 rad/s.
  World world(ZeroGravity());
  world.AddFinger(1, PlaceFingerBase(FingerConfig{}, {-0.055, 0.0}, 0.0));
  double theta = 0.0;
  for (int k = 0; k < 400 && !world.finger(1).at_limit; ++k) {
    world.SetObjectState({{0.0, 0.0, theta}, {0.0, 0.0, 3.0}});
    EXPECT_TRUE(world.SetEndpointForce(1, {0.5, 0.0}));
    world.Step();
    theta += 3.0 * world.config().time_step;
  }
  ASSERT_TRUE(world.finger(1).at_limit);
  world.AddFinger(2, PlaceFingerBase(FingerConfig{}, {0.055, 0.0}, kPi));
  EXPECT_TRUE(world.SetEndpointForce(2, {-0.5, 0.0}));
  world.SetObjectState({{0.0, 0.0, theta}, {0.0, 0.0, 3.0}});
  world.Step();
  const Eigen::Vector3d dv = world.object().velocity - Eigen::Vector3d(0.0, 0.0, 3.0);
  EXPECT_LT(dv.head<2>().norm(), 0.1) << dv.transpose();
  EXPECT_LT(std::abs(dv.z()), 3.0) << dv.transpose();
}

TEST(WorldTest, NoEndpointMovesFasterThanItsJointsTurn) {
  // A free finger pushed with 50 N (a slow joint: 2 rad/s): every step turns each joint by at
  // most 2 rad/s x 5 ms (the endpoint moved back along its path until it does), and each step
  // held to that is counted.
  World world(ZeroGravity());
  FingerConfig f = PlaceFingerBase(FingerConfig{}, {0.3, 0.0}, 0.0);
  f.linkage.joint_speed_max = 2.0;
  world.AddFinger(1, f);
  const double step_max = 2.0 * world.config().time_step;
  std::uint64_t near_the_limit = 0;
  double fastest = 0.0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector2d push =
        (k / 50) % 2 == 0 ? Eigen::Vector2d(50.0, 20.0) : Eigen::Vector2d(-50.0, -20.0);
    EXPECT_TRUE(world.SetEndpointForce(1, push));
    const Eigen::Vector2d q0 = world.finger(1).joint_angles;
    world.Step();
    ASSERT_TRUE(world.finger(1).joints_valid);
    const double turn = (world.finger(1).joint_angles - q0).cwiseAbs().maxCoeff();
    fastest = std::max(fastest, turn);
    if (turn > 0.5 * step_max) ++near_the_limit;
  }
  EXPECT_LE(fastest, step_max * (1 + 1e-12));
  EXPECT_GT(fastest, 0.9 * step_max);
  // Pushed with 50 N the endpoint would turn its joints far faster: every step that turns them
  // by more than half the limit was held to it (and the first steps from rest are not).
  EXPECT_GT(near_the_limit, 100u);
  EXPECT_EQ(world.limits().speed_clips, near_the_limit);
}
}  // namespace
// An outside writer commanding absurd torques: they are clipped and counted, and the endpoint is
// stopped at its linkage's reach instead of being flung away with frozen joints.
double RunAbsurdTorques(bool reach_stops, World::Limits* limits, bool* always_valid) {
  WorldConfig c = ZeroGravity();
  c.reach_stops = reach_stops;
  World world(c);
  world.AddFinger(1, PlaceFingerBase(FingerConfig{}, {0.3, 0.0}, 0.0));
  const Eigen::Vector2d base = world.finger_config(1).base_position;
  double farthest = 0.0;
  *always_valid = true;
  for (int k = 0; k < 400; ++k) {
    EXPECT_TRUE(world.SetJointTorques(1, {1e3, -1e3}));
    world.Step();
    farthest = std::max(farthest, (world.finger(1).position - base).norm());
    *always_valid = *always_valid && world.finger(1).joints_valid;
  }
  *limits = world.limits();
  return farthest;
}

TEST(WorldTest, AbsurdTorquesAreClippedAndTheEndpointStaysWithinReach) {
  const LinkageParams lp = FingerConfig{}.linkage;
  const double reach = lp.l1 + lp.l2 + lp.extension + lp.ground_length;  // a loose bound
  World::Limits limits;
  bool always_valid = false;
  const double farthest = RunAbsurdTorques(true, &limits, &always_valid);
  EXPECT_TRUE(always_valid);
  EXPECT_LT(farthest, reach);
  EXPECT_EQ(limits.torque_clips, 400u);
  EXPECT_GT(limits.reach_stops, 0u);

  // Without the stops the same torques carry the endpoint out of reach (what the stops prevent).
  const double unbounded = RunAbsurdTorques(false, &limits, &always_valid);
  EXPECT_FALSE(always_valid);
  EXPECT_GT(unbounded, 10.0 * reach);
  EXPECT_EQ(limits.reach_stops, 0u);
}

}  // namespace palm::sim
