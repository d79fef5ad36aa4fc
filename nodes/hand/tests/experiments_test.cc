// The paper's experiments (Section III) as scenario runs, each asserting the measures of
// Section IV: force-sum error while in contact, tracking error, regrasps during continuous
// rotation, centre held, object never dropped.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "palm/hand/hand_loop.h"
#include "palm/hand/scenario.h"

namespace palm::hand {
namespace {

constexpr double kForceSumP99 = 0.020;  // [N] (paper: ~10 mN on a ~20 N scale)

RunSummary RunScenario(const std::string& file) {
  const Scenario s = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/" + file);
  HandLoop loop(s, nullptr);
  loop.Run();
  const RunSummary summary = loop.Summary();
  std::cout << FormatSummary(summary);
  return summary;
}

void ExpectHeldWithAccurateForces(const RunSummary& s) {
  EXPECT_FALSE(s.dropped);
  EXPECT_GT(s.force_sum_error.count, 100u);
  EXPECT_LT(s.force_sum_error.p99, kForceSumP99);
  EXPECT_EQ(s.rejected, 0u);
}

TEST(ExperimentsTest, Exp1GrabsFromRandomStartsAndTracksASinusoidalAngle) {
  const RunSummary s = RunScenario("exp1_grab_sine_angle.yaml");
  ExpectHeldWithAccurateForces(s);
  EXPECT_GT(s.first_contact_time, 0.0);
  EXPECT_LT(s.grasp_time, 1.0);
  EXPECT_LT(s.tracking_error[0].max, 0.002);  // position held at zero within 2 mm
  EXPECT_LT(s.tracking_error[1].max, 0.002);
  EXPECT_LT(s.tracking_error[2].rms, 0.02);  // angle within 20 mrad rms
}

TEST(ExperimentsTest, Exp1bTracksSinusoidsInPositionAndOrientation) {
  const RunSummary s = RunScenario("exp2_sine_pose.yaml");
  ExpectHeldWithAccurateForces(s);
  EXPECT_LT(s.tracking_error[0].rms, 0.001);  // 8 mm sinusoid tracked within 1 mm rms
  EXPECT_LT(s.tracking_error[1].rms, 0.001);
  EXPECT_LT(s.tracking_error[2].rms, 0.01);
}

// The same experiment with the model-predictive high level (iLQG, ten-step horizon, paper Sec. II):
// held with the same force accuracy, and its preview of the reference tracks the sinusoids
// closer than PD feedback does.
TEST(ExperimentsTest, Exp1bWithIlqgTracksCloserThanPd) {
  const RunSummary pd = RunScenario("exp2_sine_pose.yaml");
  const RunSummary ilqg = RunScenario("exp2_sine_pose_ilqg.yaml");
  ExpectHeldWithAccurateForces(ilqg);
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_LT(ilqg.tracking_error[axis].rms, pd.tracking_error[axis].rms) << "axis " << axis;
  }
  EXPECT_LT(ilqg.tracking_error[0].rms, 0.0005);
  EXPECT_LT(ilqg.tracking_error[1].rms, 0.0005);
}

TEST(ExperimentsTest, Exp3FastCircleKeepsTheObjectHorizontal) {
  const RunSummary s = RunScenario("exp3_fast_circle.yaml");
  ExpectHeldWithAccurateForces(s);
  EXPECT_LT(std::hypot(s.tracking_error[0].rms, s.tracking_error[1].rms), 0.002);
  EXPECT_LT(s.tracking_error[2].max, 0.01);  // horizontal within 10 mrad
}

// Continuous rotation (Fig. 8): mean angular velocity within 10 % for at least two turns, at
// least four regrasps, centre within 1 cm, never dropped.
void ExpectContinuousRotation(const RunSummary& s) {
  ExpectHeldWithAccurateForces(s);
  EXPECT_GE(s.turns, 2.0);
  EXPECT_NEAR(s.mean_angular_velocity, s.mean_reference_angular_velocity,
              0.1 * std::abs(s.mean_reference_angular_velocity));
  EXPECT_GE(s.regrasps, 4);
  EXPECT_LT(s.centre_deviation, 0.01);
}

TEST(ExperimentsTest, Exp4RotationWithThreeFingers) {
  ExpectContinuousRotation(RunScenario("exp4_rotation.yaml"));
}
TEST(ExperimentsTest, Exp4RotationWithFourFingers) {
  ExpectContinuousRotation(RunScenario("exp4_rotation_4f.yaml"));
}
TEST(ExperimentsTest, Exp4RotationWithFiveFingers) {
  ExpectContinuousRotation(RunScenario("exp4_rotation_5f.yaml"));
}
TEST(ExperimentsTest, Exp4RotationWhenAFingerIsRemoved) {
  ExpectContinuousRotation(RunScenario("exp4_rotation_remove_finger.yaml"));
}

}  // namespace
}  // namespace palm::hand
