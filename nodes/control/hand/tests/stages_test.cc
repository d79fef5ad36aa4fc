#include "palm/hand/stages.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

#include "palm/hand/descriptor.h"
#include "palm/hand/hand_loop.h"
#include "palm/hand/scenario.h"
#include "palm/policy/ranges.h"

namespace palm::hand {
namespace {

Scenario Small() {
  return ParseScenario(R"(
duration: 0.5
world: {support: {until_contacts: 3, max_time: 0.4}}
coordinator: {qp: {min_normal_force: 1.0}, contact_point: {blend: 0.6}}
)",
                       "small");
}

TEST(StagesTest, DescriptorRebuildsTheSimulatedFingerExactly) {
  const Scenario s = Small();
  const FingerSpec& f = s.fingers[1];
  const msg::FingerDescriptor d = MakeDescriptor(f);
  const sim::FingerConfig c = ToFingerConfig(d);
  EXPECT_EQ(c.base_position, f.base_position);
  EXPECT_EQ(c.base_angle, f.base_angle);
  EXPECT_EQ(c.linkage.l2, f.linkage.l2);
  EXPECT_EQ(c.linkage.q4_max, f.linkage.q4_max);
  EXPECT_EQ(c.linkage.assembly_branch, f.linkage.assembly_branch);
  EXPECT_EQ(c.mass, f.mass);
  EXPECT_EQ(c.initial_position, f.initial_position);
  EXPECT_TRUE(std::isinf(c.friction));
  // The workspace polygon contains its centre and the finger's start.
  const coordinator::PolygonWorkspace ws = ToWorkspace(d);
  EXPECT_TRUE(ws.Contains(ws.centre()));
  EXPECT_TRUE(ws.Contains(f.initial_position));
  msg::FingerDescriptor bad = d;
  bad.assembly_branch = 0;
  EXPECT_THROW(ToFingerConfig(bad), std::invalid_argument);
}

TEST(StagesTest, StagesRefuseAndCountBadInput) {
  const Scenario s = Small();
  WorldStage world(s);
  CoordinatorStage coordinator(s);
  FingerStage finger(s, 0);
  EXPECT_THROW(FingerStage(s, 42), std::invalid_argument);
  const msg::FingerDescriptor d = finger.Descriptor();
  ASSERT_TRUE(world.AddFinger(d));
  EXPECT_FALSE(world.AddFinger(d));  // duplicate
  ASSERT_TRUE(coordinator.UpsertFinger(d));
  EXPECT_EQ(coordinator.finger_count(), 1u);

  msg::FingerActuation a;
  a.finger_id = 9;
  EXPECT_FALSE(world.Apply(a));
  a.finger_id = 0;
  a.torque = {NAN, 0.0};
  EXPECT_FALSE(world.Apply(a));
  EXPECT_EQ(world.rejected(), 3u);

  const msg::JointState j = world.Joints(0);
  msg::FingerState state = finger.Sense(j);
  msg::FingerState unknown = state;
  unknown.finger_id = 5;
  msg::FingerState nan_state = state;
  nan_state.position[0] = NAN;
  std::vector<msg::FingerState> states = {state};
  std::vector<msg::FingerCommand> commands;
  msg::WrenchCommand w;
  w.fy = 4.9;
  coordinator.Step(w, world.Object(), states, &commands);
  ASSERT_EQ(commands.size(), 1u);
  EXPECT_EQ(commands[0].mode, msg::FingerMode::kApproach);
  states = {unknown, nan_state};
  coordinator.Step(w, world.Object(), states, &commands);
  EXPECT_TRUE(commands.empty());
  EXPECT_EQ(coordinator.rejected(), 2u);

  // No command: the finger's safe behaviour, a torque that holds its weight and springs back.
  const msg::FingerActuation safe = finger.Act(nullptr, j);
  EXPECT_TRUE(std::isfinite(safe.torque[0]) && std::isfinite(safe.torque[1]));
  EXPECT_EQ(finger.Sense(j).mode, msg::FingerMode::kSafe);
  msg::FingerCommand bad;
  bad.finger_id = 0;
  bad.force = {INFINITY, 0.0};
  (void)finger.Act(&bad, j);
  EXPECT_EQ(finger.rejected(), 1u);
}

// A finger is never sent a target beyond its reach: with the object far out of every finger's
// workspace (a dropped object 50 m below the hand), each command's target is the point of the
// finger's workspace nearest the contact point it would head for, and no field of the command is
// out of the physical range a finger's listener checks (a target 50 m away would be refused).
TEST(StagesTest, ACommandsTargetIsWithinTheFingersReach) {
  const Scenario s = Small();
  WorldStage world(s);
  CoordinatorStage coordinator(s);
  std::vector<msg::FingerState> states;
  std::vector<coordinator::PolygonWorkspace> workspaces;
  for (const FingerSpec& f : s.fingers) {
    FingerStage finger(s, f.id);
    const msg::FingerDescriptor d = finger.Descriptor();
    ASSERT_TRUE(world.AddFinger(d));
    ASSERT_TRUE(coordinator.UpsertFinger(d));
    workspaces.push_back(ToWorkspace(d));
    states.push_back(finger.Sense(world.Joints(f.id)));
  }
  msg::WrenchCommand w;
  w.fy = 4.9;
  std::vector<msg::FingerCommand> commands;
  for (const double y : {0.0, -0.3, -50.0}) {
    msg::ObjectState far = world.Object();
    far.y = y;
    coordinator.Step(w, far, states, &commands);
    ASSERT_EQ(commands.size(), s.fingers.size());
    for (std::size_t i = 0; i < commands.size(); ++i) {
      const msg::FingerCommand& c = commands[i];
      const Eigen::Vector2d target(c.target[0], c.target[1]);
      EXPECT_LE(workspaces[i].SignedDistance(target), 1e-9)
          << "finger " << c.finger_id << " object at y " << y << ": target (" << target.x() << ", "
          << target.y() << ")";
      EXPECT_EQ(core::FirstOutOfRange(c), nullptr) << "finger " << c.finger_id << " y " << y;
    }
  }
}

TEST(StagesTest, PlannerStageTracksTheScenarioReference) {
  Scenario s = Small();
  s.reference.kind = ReferenceSettings::Kind::kRotation;
  s.reference.angular_velocity = 2.0;
  PlannerStage planner(s);
  msg::ObjectState o;
  o.step = 100;  // t = 0.5 s
  msg::ObjectReference r;
  const msg::WrenchCommand w = planner.Step(o, &r);
  EXPECT_EQ(w.step, 100u);
  EXPECT_NEAR(r.omega, 2.0, 1e-12);
  EXPECT_NEAR(r.theta, 1.0, 1e-12);
  EXPECT_GT(w.mz, 0.0);                                 // pulls toward the reference angle
  EXPECT_NEAR(w.fy, s.world.object.mass * 9.81, 1e-9);  // gravity feed-forward at the pose
  o.x = NAN;
  (void)planner.Step(o, nullptr);
  EXPECT_EQ(planner.rejected(), 1u);
}

TEST(StagesTest, InProcessRunIsDeterministic) {
  const Scenario s = Small();
  std::ostringstream a, b;
  HandLoop(s, &a).Run();
  HandLoop(s, &b).Run();
  // Solve-time columns differ between runs; compare everything before them.
  auto strip = [](const std::string& csv) {
    std::istringstream in(csv);
    std::string line, out;
    while (std::getline(in, line)) {
      std::size_t pos = 0;
      for (int comma = 0; comma < 26 && pos != std::string::npos; ++comma) {
        pos = line.find(',', pos + 1);
      }
      out += line.substr(0, pos) + "\n";
    }
    return out;
  };
  EXPECT_EQ(strip(a.str()), strip(b.str()));
  EXPECT_GT(a.str().size(), 1000u);
}

// The run's counters reach every report with the same values: the summary, its JSON object
// "counters", the last CSV row's counter columns and the world's ObjectState.
TEST(StagesTest, CountersReachTheSummaryTheJsonTheCsvAndTheObjectState) {
  const Scenario s = LoadScenario(std::string(PALM_SCENARIO_DIR) + "/exp4_rotation.yaml");
  std::ostringstream csv;
  HandLoop loop(s, &csv);
  loop.Run();
  const RunSummary summary = loop.Summary();
  EXPECT_GT(summary.counters.regrasps, 4u);  // a rotation regrasps
  EXPECT_EQ(summary.counters.regrasps, static_cast<std::uint64_t>(summary.regrasps));
  EXPECT_EQ(summary.counters.contact_breaks, static_cast<std::uint64_t>(summary.contact_breaks));
  // The CSV: header names and the last row.
  std::istringstream in(csv.str());
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) last = line;
  auto split = [](const std::string& text) {
    std::vector<std::string> out;
    std::istringstream cells(text);
    for (std::string cell; std::getline(cells, cell, ',');) out.push_back(cell);
    return out;
  };
  const std::vector<std::string> names = split(header), values = split(last);
  ASSERT_EQ(names.size(), values.size());
  // The JSON: the "counters" object's members.
  const std::string json = SummaryJson(summary);
  const std::size_t at = json.find("\"counters\":{");
  ASSERT_NE(at, std::string::npos) << json;
  const std::string object = json.substr(at, json.find('}', at) - at);
  int seen = 0;
  ForEachCounter(summary.counters, [&](const char* name, std::uint64_t value) {
    ++seen;
    const auto column = std::find(names.begin(), names.end(), name);
    ASSERT_NE(column, names.end()) << name;
    EXPECT_EQ(std::stoull(values[column - names.begin()]), value) << name;
    const std::string key = std::string("\"") + name + "\":";
    const std::size_t k = object.find(key);
    ASSERT_NE(k, std::string::npos) << name << " not in " << object;
    EXPECT_EQ(std::stoull(object.substr(k + key.size())), value) << name;
  });
  EXPECT_EQ(seen, 9);
}

TEST(StagesTest, TheWorldsObjectStateCarriesItsCounters) {
  Scenario s = Small();
  WorldStage world(s);
  std::uint32_t id = s.fingers.front().id;
  FingerStage finger(s, id);
  ASSERT_TRUE(world.AddFinger(finger.Descriptor()));
  msg::FingerActuation absurd;
  absurd.finger_id = id;
  absurd.torque = {50.0, -50.0};  // beyond the 1 N m limits: clipped every step
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(world.Apply(absurd));
    world.Step();
  }
  const msg::ObjectState o = world.Object();
  EXPECT_EQ(o.torque_clips, 20u);
  EXPECT_EQ(o.torque_clips, world.limits().torque_clips);
  EXPECT_EQ(o.reach_stops, world.limits().reach_stops);
  EXPECT_EQ(o.speed_clips, world.limits().speed_clips);
  EXPECT_EQ(world.Report().counters, world.limits());
}

}  // namespace
}  // namespace palm::hand
