#include "palm/hand/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace palm::hand {
namespace {

constexpr const char* kMinimal = "name: t\nduration: 0.5\n";

std::string LoadError(const std::string& text) {
  try {
    ParseScenario(text, "test.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(ScenarioTest, MinimalFileGetsDefaultsAndEvenlySpacedFingers) {
  const Scenario s = ParseScenario(kMinimal, "test.yaml");
  EXPECT_EQ(s.name, "t");
  EXPECT_DOUBLE_EQ(s.duration, 0.5);
  EXPECT_DOUBLE_EQ(s.world.time_step, s.time_step);
  ASSERT_EQ(s.fingers.size(), 3u);
  for (const FingerSpec& f : s.fingers) {
    // Initial endpoints are clear of the object (5 cm disc) by at least the clearance.
    EXPECT_GT(f.initial_position.norm(), 0.05 + f.radius + s.layout.start_clearance - 1e-9);
    EXPECT_TRUE(std::isinf(f.leave_time));
  }
}

TEST(ScenarioTest, SeedMakesInitialPositionsReproducible) {
  const Scenario a = ParseScenario("duration: 1\nseed: 3\n", "a");
  const Scenario b = ParseScenario("duration: 1\nseed: 3\n", "b");
  const Scenario c = ParseScenario("duration: 1\nseed: 4\n", "c");
  EXPECT_EQ(a.fingers[1].initial_position, b.fingers[1].initial_position);
  EXPECT_NE(a.fingers[1].initial_position, c.fingers[1].initial_position);
}

TEST(ScenarioTest, ReadsNestedSectionsAndOverrides) {
  const Scenario s = ParseScenario(R"(
duration: 2
hand: {count: 4, finger: {mass: 0.08, linkage: {tau1_max: 2.0}, control: {pd: {mode: torque}}}}
fingers: [{id: 2, leave_time: 1.0}]
planner: {kind: ilqg, ilqg: {horizon: 10}}
reference: {kind: rotation, angular_velocity: 2.5}
)",
                                   "t");
  ASSERT_EQ(s.fingers.size(), 4u);
  EXPECT_DOUBLE_EQ(s.fingers[3].mass, 0.08);
  EXPECT_DOUBLE_EQ(s.fingers[0].linkage.tau1_max, 2.0);
  EXPECT_EQ(s.fingers[0].control.pd.mode, finger::JointPdMode::kTorqueTracking);
  EXPECT_DOUBLE_EQ(s.fingers[2].leave_time, 1.0);
  EXPECT_EQ(s.planner, Scenario::PlannerChoice::kIlqg);
  EXPECT_EQ(s.reference.kind, ReferenceSettings::Kind::kRotation);
}

TEST(ScenarioTest, BadFilesNameTheFileTheKeyAndTheReason) {
  EXPECT_NE(LoadError("duration: [1, 2\n").find("test.yaml: malformed YAML"), std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nhand: {finger: {mass: -0.1}}\n")
                .find("test.yaml: hand.finger.mass: out of range"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nplaner: {kind: pd}\n").find("test.yaml: planer: unknown key"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nworld: {object: {colour: red}}\n")
                .find("world.object.colour: unknown key"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nfingers: [{id: 7}]\n").find("unknown finger id 7"),
            std::string::npos);
  EXPECT_NE(LoadError("name: x\n").find("duration: required"), std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nplanner: {kind: lqr}\n").find("unknown value 'lqr'"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nworld: {initial_pose: [0, 1]}\n").find("list of 3 numbers"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: abc\n").find("duration: must be a number"), std::string::npos);
  EXPECT_THROW(LoadScenario("/nonexistent/palm.yaml"), std::invalid_argument);
}

TEST(ScenarioTest, ResizeHandReLaysOutTheFingers) {
  Scenario s = ParseScenario("duration: 1\nfingers: [{id: 2, leave_time: 0.5}]\n", "t");
  ResizeHand(&s, 5);
  EXPECT_EQ(s.fingers.size(), 5u);
  ResizeHand(&s, 2);
  EXPECT_EQ(s.fingers.size(), 2u);
  EXPECT_TRUE(s.overrides.empty());
  EXPECT_THROW(ResizeHand(&s, 0), std::invalid_argument);
}

TEST(ScenarioTest, ReferenceKindsAreSmoothAndDifferentiable) {
  ReferenceSettings r;
  r.kind = ReferenceSettings::Kind::kSinusoid;
  r.start_time = 0.5;
  r.ramp_time = 0.4;
  r.amplitude = {0.01, 0.02, 0.3};
  r.frequency = {1.0, 0.5, 2.0};
  r.phase = {0.0, 1.0, 0.0};
  auto check = [&](const ReferenceSettings& ref) {
    const double h = 1e-5;
    for (double t : {0.3, 0.6, 0.85, 1.3}) {
      const ReferenceSample a = SampleReference(ref, t - h);
      const ReferenceSample b = SampleReference(ref, t + h);
      const ReferenceSample m = SampleReference(ref, t);
      EXPECT_LT(((b.pose - a.pose) / (2 * h) - m.velocity).norm(), 1e-5) << t;
      EXPECT_LT(((b.velocity - a.velocity) / (2 * h) - m.acceleration).norm(), 1e-3) << t;
    }
    EXPECT_EQ(SampleReference(ref, 0.0).pose, ref.pose);
  };
  check(r);
  r.kind = ReferenceSettings::Kind::kCircle;
  r.radius = 0.01;
  r.circle_frequency = 1.5;
  check(r);
  r.kind = ReferenceSettings::Kind::kRotation;
  r.angular_velocity = 2.5;
  check(r);
  EXPECT_NEAR(SampleReference(r, 10.0).velocity.z(), 2.5, 1e-12);
  EXPECT_NEAR(SampleReference(r, 10.0).pose.z(), 2.5 * (10.0 - 0.5 - 0.2), 1e-9);
}

}  // namespace
}  // namespace palm::hand
