// The paper's experiments (Section III) as scenario runs, each asserting the measures of
// Section IV: force-sum error while in contact, tracking error, regrasps during continuous
// rotation, centre held, object never dropped.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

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
  // The world never lets a finger in contact past its reach (sim::World::limits()).
  EXPECT_EQ(s.counters.contact_overruns, 0u);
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

// --- Fingers whose actuations arrive late -------------------------------------------------------

// A hand of hardware fingers: each finger's torques reach the world one to three steps after the
// joint state they answer (a DYNAMIXEL finger's: a bus cycle's phase to the world's step, then the
// next cycle's sync write). The hold scenario the multi-process tests use must still hold, with
// its four fingers and with the six of hold_6f, and the rotation must still turn.
RunSummary RunLate(const std::string& file, std::uint32_t steps) {
  const Scenario s = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/" + file);
  HandLoop loop(s, nullptr);
  loop.SetActuationDelay(steps);
  loop.Run();
  return loop.Summary();
}

TEST(LateActuationTest, TheHoldScenariosHoldWithEveryFingersTorquesStepsLate) {
  for (const char* file : {"hold_4f.yaml", "hold_6f.yaml"}) {
    for (std::uint32_t steps : {0u, 1u, 2u, 3u}) {
      const RunSummary s = RunLate(file, steps);
      EXPECT_FALSE(s.dropped) << file << ", torques " << steps << " steps late";
      EXPECT_LT(s.centre_deviation, 0.005) << file << ", " << steps << " steps late";
      EXPECT_EQ(s.rejected, 0u) << file << ", " << steps << " steps late";
    }
  }
}

TEST(LateActuationTest, TheRotationTurnsWithEveryFingersTorquesAStepLate) {
  const RunSummary s = RunLate("exp4_rotation_4f.yaml", 1);
  EXPECT_FALSE(s.dropped);
  EXPECT_GE(s.regrasps, 4);
  EXPECT_LT(s.centre_deviation, 0.01);
  EXPECT_GT(s.mean_angular_velocity, 0.5 * s.mean_reference_angular_velocity);
}

// --- No finger is carried past its reach -------------------------------------------------------

std::vector<std::string> ShippedScenarios() {
  std::vector<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(PALM_SCENARIO_DIR)) {
    if (e.path().extension() == ".yaml") files.push_back(e.path().filename().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

class EveryScenario : public ::testing::TestWithParam<std::string> {};

// Every shipped scenario, the demo and HIL ones too: the coordinator breaks contact before a
// finger reaches its reach, or the planner holds the reference: the world never stops a finger at
// its reach and never carries one in contact past it.
TEST_P(EveryScenario, NoFingerReachesItsReach) {
  const RunSummary s = RunScenario(GetParam());
  EXPECT_EQ(s.counters.contact_overruns, 0u);
  EXPECT_EQ(s.counters.reach_stops, 0u);
  // Nor does the world have to hold a finger in contact at its limit (the hierarchy broke first).
  EXPECT_EQ(s.counters.limit_contacts, 0u);
  EXPECT_EQ(s.counters.speed_clips, 0u);
  EXPECT_FALSE(s.dropped);
  EXPECT_EQ(s.rejected, 0u);
}

INSTANTIATE_TEST_SUITE_P(Shipped, EveryScenario, ::testing::ValuesIn(ShippedScenarios()),
                         [](const ::testing::TestParamInfo<std::string>& info) {
                           std::string name = info.param.substr(0, info.param.size() - 5);
                           std::replace(name.begin(), name.end(), '.', '_');
                           return name;
                         });

// The CSV's reference angle per step (columns t and ref_theta, palm/hand/recorder.h).
struct ReferenceTrace {
  std::vector<double> t, theta;
  double ThetaAt(double time) const {
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (t[i] >= time - 1e-9) return theta[i];
    }
    return theta.back();
  }
};
ReferenceTrace ParseReference(const std::string& csv) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  {
    std::istringstream h(line);
    std::string cell;
    while (std::getline(h, cell, ',')) header.push_back(cell);
  }
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const std::size_t ct = column("t"), cth = column("ref_theta");
  ReferenceTrace r;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::istringstream row(line);
    std::string cell;
    while (std::getline(row, cell, ',')) cells.push_back(cell);
    if (cells.size() <= std::max(ct, cth)) continue;
    r.t.push_back(std::stod(cells[ct]));
    r.theta.push_back(std::stod(cells[cth]));
  }
  return r;
}

RunSummary RunRecorded(const Scenario& s, ReferenceTrace* trace) {
  std::ostringstream csv;
  HandLoop loop(s, &csv);
  loop.Run();
  const RunSummary summary = loop.Summary();
  std::cout << FormatSummary(summary);
  *trace = ParseReference(csv.str());
  return summary;
}

// The README demo: after finger 1 leaves at 4.5 s three fingers remain, and three must hold
// (min_holding_contacts): none may break, so when the first of them nears its reach the planner
// pauses the reference and holds the object there, to the end of the run, with no finger carried
// past its reach.
TEST(ReachTest, DemoWithAFingerLeavingAndNoneJoiningHoldsThePausedReference) {
  ReferenceTrace trace;
  const Scenario sc = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/demo_rotation.yaml");
  const RunSummary s = RunRecorded(sc, &trace);
  EXPECT_FALSE(s.dropped);
  EXPECT_EQ(s.counters.contact_overruns, 0u);
  EXPECT_EQ(s.counters.reach_stops, 0u);
  EXPECT_GE(s.reference_pauses, 1u);
  EXPECT_GT(s.paused_time, 0.5);
  EXPECT_LT(s.centre_deviation, 0.01);
  // It turns while finger 3 is in with the others (a finger may break), and stands still over
  // the last second.
  EXPECT_GT(trace.ThetaAt(4.5) - trace.ThetaAt(3.5), 1.0);
  EXPECT_EQ(trace.ThetaAt(sc.duration - 1.0), trace.theta.back());
}

// The demo's finger set on five finger places, with a finger joining at 5.5 s: the pause that
// began once finger 1 left ends when the new finger has touched down (a finger may break again),
// and the reference turns on.
TEST(ReachTest, AFingerJoiningResumesThePausedReference) {
  Scenario sc = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/demo_rotation.yaml");
  sc.duration = 8.0;
  sc.layout.count = 5;
  // Fingers 0, 2 and 3 grab (top, lower left, lower right); finger 1 is in from 2.5 to 4.5 s.
  sc.overrides = {{.id = 1, .join_time = 2.5, .leave_time = 4.5}, {.id = 4, .join_time = 5.5}};
  ResolveFingers(&sc);
  ReferenceTrace trace;
  const RunSummary s = RunRecorded(sc, &trace);
  EXPECT_FALSE(s.dropped);
  EXPECT_EQ(s.counters.contact_overruns, 0u);
  EXPECT_EQ(s.counters.reach_stops, 0u);
  EXPECT_GE(s.reference_pauses, 1u);
  // Paused before the join (the reference stood still for a while), turning after it.
  EXPECT_LT(trace.ThetaAt(5.5) - trace.ThetaAt(5.0), 1e-9);
  EXPECT_GT(trace.ThetaAt(8.0) - trace.ThetaAt(6.5), 1.0);
  EXPECT_LT(s.centre_deviation, 0.01);
}

}  // namespace
}  // namespace palm::hand
