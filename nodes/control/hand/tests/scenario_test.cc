#include "palm/hand/scenario.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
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
  EXPECT_NE(
      LoadError("duration: 1\nhand: {finger: {mass: -0.1}}\n")
          .find("test.yaml: hand.finger.mass: out of range: -0.1 (must be in [0.0001, 10] kg)"),
      std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nplaner: {kind: pd}\n").find("test.yaml: planer: unknown key"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nduration: 2\n").find("test.yaml: duration: duplicate key"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nworld: {object: {mass: 0.1, mass: 50}}\n")
                .find("test.yaml: world.object.mass: duplicate key"),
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

// The YAML text that sets `path` (a ConfigRanges() key) to `value` (a list of `n` for a vector),
// in a file that is valid otherwise.
std::string Mutant(const std::string& path, const std::string& value, int n) {
  std::string v = value;
  if (n > 1) {
    v = "[" + value;
    for (int i = 1; i < n; ++i) v += ", 0";
    v += "]";
  }
  std::string text = path == "duration" ? "" : "duration: 1\n";
  if (path.rfind("fingers[].", 0) == 0) {
    const std::string key = path.substr(10);
    return text + "fingers: [{" + (key == "id" ? "" : "id: 0, ") + key + ": " + v + "}]\n";
  }
  std::string open, close;
  std::size_t from = 0;
  for (std::size_t dot; (dot = path.find('.', from)) != std::string::npos; from = dot + 1) {
    open += path.substr(from, dot - from) + ": {";
    close += "}";
  }
  return text + open + path.substr(from) + ": " + v + close + "\n";
}

// Config mutants with absurd but finite values: every numeric key has a physical range, and a
// value outside it is refused with the file, the key, the value and the range.
TEST(ScenarioTest, AbsurdFiniteValuesOfEveryKeyAreRefusedWithTheKeyAndTheRange) {
  const std::map<std::string, int> vectors = {{"world.initial_pose", 3},
                                              {"hand.finger.control.pd.kp", 2},
                                              {"hand.finger.control.pd.kd", 2},
                                              {"planner.pd.kp", 3},
                                              {"planner.pd.kd", 3},
                                              {"planner.ilqg.weights.pose", 3},
                                              {"planner.ilqg.weights.velocity", 3},
                                              {"planner.ilqg.weights.control", 3},
                                              {"coordinator.qp.wrench_weights", 3},
                                              {"reference.pose", 3},
                                              {"reference.amplitude", 3},
                                              {"reference.frequency", 3},
                                              {"reference.phase", 3}};
  const auto ranges = ConfigRanges();
  EXPECT_GE(ranges.size(), 80u);
  for (const ConfigRange& r : ranges) {
    const std::string key = r.key;
    const int n = vectors.count(key) ? vectors.at(key) : 1;
    const std::string shown =
        key.rfind("fingers[].", 0) == 0 ? "fingers[0]." + key.substr(10) : key;
    for (const char* value : {"1e300", "-1e300"}) {
      const std::string text = Mutant(key, value, n);
      const std::string error = LoadError(text);
      EXPECT_NE(error.find("test.yaml: " + shown + ": out of range: "), std::string::npos)
          << text << " -> " << error;
      EXPECT_NE(error.find(value[0] == '-' ? "-1e+300" : "1e+300"), std::string::npos) << error;
      EXPECT_NE(error.find("must be in "), std::string::npos) << error;
    }
    EXPECT_TRUE(r.max > r.min && std::isfinite(r.max) && std::isfinite(r.min)) << key;
  }
  // The issue's cases.
  EXPECT_NE(LoadError("duration: 1\nworld: {object: {mass: 1e300}}\n")
                .find("world.object.mass: out of range: 1e+300 (must be in [0.0001, 100] kg)"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\ntime_step: 10\n")
                .find("time_step: out of range: 10 (must be in [0.0001, 0.1] s)"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1e300\n").find("duration: out of range: 1e+300"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\ncoordinator: {edge_margin: -1e300}\n")
                .find("coordinator.edge_margin: out of range: -1e+300 (must be in [-1, 0.1] m"),
            std::string::npos);
  EXPECT_NE(LoadError("duration: 1\nhand: {count: 2.5}\n").find("hand.count: must be an integer"),
            std::string::npos);
  // Documented infinities are taken; others are not.
  EXPECT_TRUE(std::isinf(
      ParseScenario("duration: 1\nhand: {finger: {friction: .inf}}\n", "t").fingers[0].friction));
  EXPECT_NE(LoadError("duration: .inf\n").find("duration: out of range: inf"), std::string::npos);
}

// A hand that cannot hold its object at all is refused at load time with the reason: a 100 kg
// object, fingers of 1e-300 N, one finger, frictionless fingers near the object's equator (their
// pushes nearly horizontal). Without gravity nothing is refused.
TEST(ScenarioTest, AHandThatCannotCarryItsObjectIsRefusedAtLoad) {
  const std::string base = "name: t\nduration: 0.5\n";
  std::string e = LoadError(base + "world: {gravity: 9.81, object: {mass: 100.0}}\n");
  EXPECT_NE(e.find("the hand cannot carry the object"), std::string::npos) << e;
  EXPECT_NE(e.find("max_force sum to 60 N, less than its weight of 981 N"), std::string::npos) << e;
  e = LoadError(base + "world: {gravity: 9.81}\nhand: {finger: {max_force: 1.0e-300}}\n");
  EXPECT_NE(e.find("max_force sum to"), std::string::npos) << e;
  e = LoadError(base + "world: {gravity: 9.81}\nhand: {count: 1}\n");
  EXPECT_NE(e.find("one finger cannot hold it"), std::string::npos) << e;
  e = LoadError(
      base +
      "world: {gravity: 9.81}\nhand: {count: 2, first_angle: 0.0, finger: {friction: 0.0}}\n");
  // (the fingers start off the equator by their random start offsets: a little upward push)
  EXPECT_NE(e.find("with their friction, its fingers can push it up by"), std::string::npos) << e;
  EXPECT_NE(e.find("less than its weight of 4.905 N"), std::string::npos) << e;
  // The same two fingers with friction, and the 100 kg object without gravity, are taken.
  EXPECT_EQ(
      LoadError(
          base +
          "world: {gravity: 9.81}\nhand: {count: 2, first_angle: 0.0, finger: {friction: 1.0}}\n"),
      "");
  EXPECT_EQ(LoadError(base + "world: {gravity: 0.0, object: {mass: 100.0}}\n"), "");
}

TEST(ScenarioTest, EveryShippedScenarioIsWithinTheRanges) {
  for (const auto& f : std::filesystem::directory_iterator(PALM_SCENARIO_DIR)) {
    EXPECT_NO_THROW(LoadScenario(f.path().string())) << f.path();
  }
}

// A config that is not a regular file, or too large, is refused at once (it used to hang).
TEST(ScenarioTest, DevicesFifosAndHugeFilesAreRefusedQuickly) {
  const auto start = std::chrono::steady_clock::now();
  try {
    LoadScenario("/dev/zero");
    FAIL() << "/dev/zero was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/zero: is a character device"), std::string::npos)
        << e.what();
  }
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("palm_scenario_" + std::to_string(::getpid())))
          .string();
  std::filesystem::create_directories(dir);
  ASSERT_EQ(::mkfifo((dir + "/fifo.yaml").c_str(), 0600), 0);
  EXPECT_THROW(LoadScenario(dir + "/fifo.yaml"), std::invalid_argument);
  { std::ofstream(dir + "/huge.yaml") << "duration: 1\n"; }
  std::filesystem::resize_file(dir + "/huge.yaml", 1ull << 30);
  EXPECT_THROW(LoadScenario(dir + "/huge.yaml"), std::invalid_argument);
  std::filesystem::remove_all(dir);
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(2));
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
