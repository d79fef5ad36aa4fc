#include "palm/hand/contact_estimator.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace palm::hand {
namespace {

constexpr double kObjectRadius = 0.05, kFingerRadius = 0.005;
constexpr std::int64_t kMs = 1'000'000;

sim::ObjectShape Circle() {
  sim::ShapeConfig c;
  c.kind = sim::ShapeConfig::Kind::kCircle;
  c.radius = kObjectRadius;
  return sim::ObjectShape::FromConfig(c);
}

msg::ObjectState Object(double x, double y, double theta) {
  msg::ObjectState o;
  o.x = x;
  o.y = y;
  o.theta = theta;
  return o;
}

// A joint state whose endpoint lies at world angle `phi` from the object's centre, its sphere
// `gap` away from the boundary.
msg::JointState EndpointAt(const msg::ObjectState& o, double phi, double gap) {
  msg::JointState js;
  const double d = kObjectRadius + kFingerRadius + gap;
  js.endpoint = {o.x + d * std::cos(phi), o.y + d * std::sin(phi)};
  js.contact_force = {9.0, 9.0};  // must not survive: no hardware measures it
  return js;
}

TEST(ContactEstimator, TouchesWithinTheEnterGapAtTheObjectFrameAngle) {
  ContactEstimator e(Circle(), kFingerRadius, {});
  const msg::ObjectState o = Object(0.1, 0.2, 0.3);
  ASSERT_TRUE(e.OnObject(o, 0));
  msg::JointState js = EndpointAt(o, 1.2, 0.0003);  // within the default enter gap (0.5 mm)
  e.Estimate(&js, 10 * kMs);
  EXPECT_TRUE(js.in_contact);
  EXPECT_NEAR(js.contact_angle, 1.2 - 0.3, 1e-6);  // object frame
  ASSERT_TRUE(e.last_gap().has_value());
  EXPECT_NEAR(*e.last_gap(), 0.0003, 1e-6);
  EXPECT_EQ(js.contact_force[0], 0.0);
  EXPECT_EQ(e.onsets(), 1u);
}

TEST(ContactEstimator, LetsGoOnlyPastTheLeaveGap) {
  ContactEstimator e(Circle(), kFingerRadius, {.enter_gap = 0.002, .leave_gap = 0.004});
  const msg::ObjectState o = Object(0.0, 0.0, 0.0);
  e.OnObject(o, 0);
  msg::JointState js = EndpointAt(o, 0.5, 0.003);
  e.Estimate(&js, kMs);
  EXPECT_FALSE(js.in_contact) << "approaching, 3 mm away: not yet";
  js = EndpointAt(o, 0.5, 0.0015);
  e.Estimate(&js, 2 * kMs);
  EXPECT_TRUE(js.in_contact);
  js = EndpointAt(o, 0.5, 0.0035);
  e.Estimate(&js, 3 * kMs);
  EXPECT_TRUE(js.in_contact) << "touching, 3.5 mm away: still (hysteresis)";
  js = EndpointAt(o, 0.5, 0.0045);
  e.Estimate(&js, 4 * kMs);
  EXPECT_FALSE(js.in_contact);
  js = EndpointAt(o, 0.5, 0.2);
  e.Estimate(&js, 5 * kMs);
  EXPECT_FALSE(js.in_contact);
  EXPECT_GT(*e.last_gap(), 0.1);
  EXPECT_EQ(e.onsets(), 1u);
}

// A finger that arrives fast, overshoots into the boundary and bounces off touches nothing (in the
// world its drive pulls it back, and the world reports no contact); one that comes to rest on the
// surface, or moves with it, touches.
TEST(ContactEstimator, AFingerPassingThroughTheGapFastStartsNoContact) {
  ContactEstimator e(Circle(), kFingerRadius, {});
  msg::ObjectState o = Object(0.0, 0.0, 0.0);
  e.OnObject(o, 0);
  const double phi = 0.7;
  const Eigen::Vector2d n(std::cos(phi), std::sin(phi));
  auto at = [&](double gap, double normal_speed) {
    msg::JointState js = EndpointAt(o, phi, gap);
    js.endpoint_velocity = {normal_speed * n.x(), normal_speed * n.y()};
    return js;
  };
  msg::JointState js = at(-0.0013, -0.4);  // 1.3 mm in, still going in at 0.4 m/s
  e.Estimate(&js, kMs);
  EXPECT_FALSE(js.in_contact);
  js = at(-0.0007, 0.11);  // bouncing back out
  e.Estimate(&js, 2 * kMs);
  EXPECT_FALSE(js.in_contact);
  js = at(0.0004, 0.22);
  e.Estimate(&js, 3 * kMs);
  EXPECT_FALSE(js.in_contact);
  EXPECT_EQ(e.too_fast(), 3u);
  EXPECT_EQ(e.onsets(), 0u);
  js = at(-0.0002, -0.01);  // landed: at rest on the surface
  e.Estimate(&js, 4 * kMs);
  EXPECT_TRUE(js.in_contact);
  js = at(0.001, 0.3);  // a touching finger lets go by its gap only (hysteresis)
  e.Estimate(&js, 5 * kMs);
  EXPECT_TRUE(js.in_contact);
  EXPECT_EQ(e.onsets(), 1u);

  // Riding on an object that moves at 0.3 m/s along the normal and turns: the relative speed
  // counts, not the finger's own.
  ContactEstimator riding(Circle(), kFingerRadius, {});
  o = Object(0.01, 0.02, 0.4);
  o.vx = 0.3 * n.x();
  o.vy = 0.3 * n.y();
  o.omega = 3.0;
  riding.OnObject(o, 0);
  js = EndpointAt(o, phi, 0.0);
  // The finger moves with the boundary point under it: the object's velocity plus ω × r.
  const Eigen::Vector2d r = (kObjectRadius)*n;
  js.endpoint_velocity = {o.vx - o.omega * r.y(), o.vy + o.omega * r.x()};
  riding.Estimate(&js, kMs);
  EXPECT_TRUE(js.in_contact);
  EXPECT_EQ(riding.too_fast(), 0u);
}

TEST(ContactEstimator, FollowsTheObjectAsItTurns) {
  ContactEstimator e(Circle(), kFingerRadius, {});
  // The finger stays on the object's boundary at body angle 2.0 while the object turns a full turn.
  for (int k = 0; k <= 64; ++k) {
    const double theta = 2.0 * std::numbers::pi * k / 64.0;
    const msg::ObjectState o = Object(0.01 * k, -0.02, theta);
    e.OnObject(o, k * kMs);
    msg::JointState js = EndpointAt(o, theta + 2.0, -0.0005);  // pressed in 0.5 mm
    e.Estimate(&js, k * kMs);
    ASSERT_TRUE(js.in_contact) << k;
    EXPECT_NEAR(std::remainder(js.contact_angle - 2.0, 2.0 * std::numbers::pi), 0.0, 1e-6) << k;
  }
}

TEST(ContactEstimator, NoObjectPoseOrAStaleOneIsNoContact) {
  ContactEstimator e(Circle(), kFingerRadius, {.max_age_s = 0.05});
  const msg::ObjectState o = Object(0.0, 0.0, 0.0);
  msg::JointState js = EndpointAt(o, 0.0, 0.0);
  e.Estimate(&js, 0);
  EXPECT_FALSE(js.in_contact) << "no pose received yet";
  EXPECT_FALSE(e.last_gap().has_value());
  e.OnObject(o, 0);
  js = EndpointAt(o, 0.0, 0.0);
  e.Estimate(&js, 40 * kMs);
  EXPECT_TRUE(js.in_contact);
  js = EndpointAt(o, 0.0, 0.0);
  e.Estimate(&js, 60 * kMs);
  EXPECT_FALSE(js.in_contact) << "the tracker went quiet 60 ms ago";
  e.OnObject(o, 61 * kMs);
  js = EndpointAt(o, 0.0, 0.0);
  e.Estimate(&js, 62 * kMs);
  EXPECT_TRUE(js.in_contact) << "back with the tracker";
}

TEST(ContactEstimator, NonFiniteInputIsRefusedAndChangesNothingHeld) {
  ContactEstimator e(Circle(), kFingerRadius, {});
  const msg::ObjectState o = Object(0.0, 0.0, 0.0);
  e.OnObject(o, 0);
  EXPECT_FALSE(e.OnObject(Object(NAN, 0.0, 0.0), kMs));
  EXPECT_FALSE(e.OnObject(Object(0.0, 0.0, INFINITY), kMs));
  EXPECT_EQ(e.refused(), 2u);
  msg::JointState js = EndpointAt(o, 1.0, 0.0);
  e.Estimate(&js, 2 * kMs);
  EXPECT_TRUE(js.in_contact) << "the pose held before the refused ones is still used";
  js.endpoint = {NAN, 0.0};
  e.Estimate(&js, 3 * kMs);
  EXPECT_FALSE(js.in_contact);
}

TEST(ContactEstimator, BadSettingsAreRefusedByName) {
  auto message = [](ContactEstimatorSettings s, double radius = kFingerRadius) {
    try {
      ContactEstimator e(Circle(), radius, s);
    } catch (const std::invalid_argument& ex) {
      return std::string(ex.what());
    }
    return std::string();
  };
  EXPECT_NE(message({.enter_gap = 0.003, .leave_gap = 0.002}).find("leave_gap"), std::string::npos);
  EXPECT_NE(message({.enter_gap = -1.0}).find("enter_gap"), std::string::npos);
  EXPECT_NE(message({.max_age_s = 0.0}).find("max_age_s"), std::string::npos);
  EXPECT_NE(message({.max_normal_speed = 0.0}).find("max_normal_speed"), std::string::npos);
  EXPECT_NE(message({.max_normal_speed = NAN}).find("max_normal_speed"), std::string::npos);
  EXPECT_NE(message({}, 0.0).find("finger radius"), std::string::npos);
  EXPECT_EQ(message({}), "");
}

}  // namespace
}  // namespace palm::hand
