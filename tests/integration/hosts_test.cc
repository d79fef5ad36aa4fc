// Finger hosts in the node set: several fingers in one palm_finger process, each its own DDS
// participant, beside finger processes. Lockstep (the world waits for every live finger each
// step): what a host changes shows in the trajectory, which the wall clock does not. Traffic on
// 127.0.0.1 on a domain id of this test process; every process ended by PID.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "integration/node_set.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

const std::string kScenarios = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/";

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// The processes of the fingers: each entry a finger host (two ids or more) or a finger process.
struct Layout {
  const char* name;
  std::vector<std::vector<std::uint32_t>> processes;
  const char* host_dds;     // the hosts' vendor
  const char* fingers_dds;  // the finger processes'
};

std::string ProcessName(const std::vector<std::uint32_t>& ids) {
  std::string name = ids.size() > 1 ? "host" : "finger";
  for (std::uint32_t id : ids) name += std::to_string(id);
  return name;
}

void StartFingers(NodeSet& nodes, const Layout& layout) {
  for (const auto& ids : layout.processes) {
    if (ids.size() > 1) {
      nodes.StartFingerHost(ProcessName(ids), ids, layout.host_dds);
    } else {
      nodes.StartFinger(ids.front(), layout.fingers_dds);
    }
  }
}

// True once each of fingers `ids` was commanded after `since` (5 s bound each).
::testing::AssertionResult CommandedAfter(const Observer& o, const std::vector<std::uint32_t>& ids,
                                          Clock::time_point since) {
  for (std::uint32_t id : ids) {
    if (!WaitUntil(
            [&] {
              const auto c = o.Finger(id).last_command;
              return c.has_value() && *c > since;
            },
            5s)) {
      return ::testing::AssertionFailure() << "finger " << id << " is no longer commanded";
    }
  }
  return ::testing::AssertionSuccess();
}

class HostTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("palm_hosts_");
    domain_ = TestDomainId();
  }
  void TearDown() override {
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  // hold_4f cut to `seconds` (its 30 s are more than a lockstep proof needs), in the test's dir.
  std::string Hold4f(double seconds) {
    std::ifstream in(kScenarios + "hold_4f.yaml");
    std::stringstream text;
    text << in.rdbuf();
    std::string s = text.str();
    const std::string from = "duration: 30.0";
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << "hold_4f.yaml has no '" << from << "'";
    if (at != std::string::npos) s.replace(at, from.size(), "duration: " + std::to_string(seconds));
    const std::string path = dir_ + "/hold_4f_short.yaml";
    std::ofstream(path) << s;
    return path;
  }
  void WriteList(const std::string& path, const std::vector<std::uint32_t>& ids) {
    std::string list;
    for (std::uint32_t id : ids) list += (list.empty() ? "" : ", ") + std::to_string(id);
    const std::string partial = path + ".partial";
    std::ofstream(partial) << "fingers: [" << list << "]\n";
    std::filesystem::rename(partial, path);  // the host never reads half a file
  }
  std::string dir_;
  int domain_ = 0;
};

class Layouts : public HostTest, public ::testing::WithParamInterface<Layout> {};

// A host's fingers are indistinguishable from finger processes: the lockstep run of hold_4f with
// hosts equals the in-process run step for step, and the object is held to the end.
TEST_P(Layouts, HoldTheObjectAndEqualTheInProcessRun) {
  const Layout& layout = GetParam();
  const std::string scenario = Hold4f(4.0);
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario, dir_));
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Observer observer(domain_);
  nodes.StartPlanner("fastdds");
  nodes.StartCoordinator("cyclone");
  StartFingers(nodes, layout);
  nodes.StartWorld("fastdds");
  ASSERT_NO_FATAL_FAILURE(ExpectWorldNotDropped(nodes));
  for (std::uint32_t id = 0; id < 4; ++id) {
    EXPECT_TRUE(observer.Finger(id).first_command.has_value())
        << "finger " << id << " never commanded";
  }
  const double worst = LargestStateDifference(dir_ + "/inprocess.csv", dir_ + "/world.csv");
  EXPECT_LE(worst, 1e-9) << "largest difference of the object's state\n" << nodes.Logs();
  std::printf("[ measure  ] %s: largest state difference %.3g\n", layout.name, worst);
  for (const auto& ids : layout.processes) {
    if (ids.size() < 2) continue;
    Process& host = nodes.Get(ProcessName(ids));
    host.Signal(SIGTERM);
    EXPECT_EQ(host.WaitFor(10s), 0) << host.Log();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Hosts, Layouts,
    ::testing::Values(Layout{"cyclone_host_of_0_1_beside_two_processes",
                             {{0, 1}, {2}, {3}},
                             "cyclone",
                             "fastdds"},
                      Layout{"fastdds_host_of_all_four", {{0, 1, 2, 3}}, "fastdds", "fastdds"},
                      Layout{"cyclone_host_of_all_four", {{0, 1, 2, 3}}, "cyclone", "fastdds"}),
    [](const auto& p) { return std::string(p.param.name); });

// A host re-reads its list on SIGHUP: finger 3 added to the running host is commanded within a
// second, finger 2 removed leaves as a finger process on SIGTERM (LEAVING, then no command), and
// fingers 0 and 1 run on, commanded throughout; the object is held to the end.
TEST_F(HostTest, AFingerAddedToAndStoppedInARunningHost) {
  const std::string scenario = kScenarios + "hold_4f.yaml";
  const std::string list = dir_ + "/host.yaml";
  WriteList(list, {0, 1, 2});
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Observer observer(domain_);
  nodes.StartPlanner("fastdds");
  nodes.StartCoordinator("cyclone");
  Process& host = nodes.StartFingerHost("host", {}, "fastdds", {}, list);
  nodes.StartWorld("fastdds", {"--steps", "6000", "--wait-fingers", "3"});
  ASSERT_TRUE(HeldFor(observer, 2.0)) << nodes.Logs();

  WriteList(list, {0, 1, 2, 3});
  const auto added = Clock::now();
  host.Signal(SIGHUP);
  ASSERT_TRUE(WaitUntil([&] { return observer.Finger(3).first_command.has_value(); }, 5s))
      << nodes.Logs();
  const double join = Seconds(*observer.Finger(3).first_command - added);
  std::printf("[ measure  ] finger 3 added to the host: first command %.3f s after SIGHUP\n", join);
  EXPECT_LT(join, 1.0);
  ASSERT_TRUE(HeldFor(observer, 4.0)) << nodes.Logs();

  WriteList(list, {0, 1, 3});
  const auto removed = Clock::now();
  host.Signal(SIGHUP);
  ASSERT_TRUE(
      WaitUntil([&] { return observer.Finger(2).state.mode == msg::FingerMode::kLeaving; }, 5s))
      << nodes.Logs();
  std::this_thread::sleep_for(300ms);  // commands would keep coming in this window if it stayed
  const auto last = observer.Finger(2).last_command;
  ASSERT_TRUE(last.has_value());
  const double exclusion = std::max(0.0, Seconds(*last - removed));
  std::printf("[ measure  ] finger 2 removed from the host: last command %.4f s after SIGHUP\n",
              exclusion);
  EXPECT_LT(exclusion, 1.0);
  EXPECT_TRUE(CommandedAfter(observer, {0, 1, 3}, Clock::now())) << nodes.Logs();
  EXPECT_TRUE(host.Running());
  ASSERT_NO_FATAL_FAILURE(ExpectWorldNotDropped(nodes));
  host.Signal(SIGTERM);
  EXPECT_EQ(host.WaitFor(10s), 0) << host.Log();
}

// A host's death is the leave of all its fingers at once: of six fingers, the host of fingers 1, 3
// and 5 killed, the hand takes the three out at their lease and fingers 0, 2 and 4 (spread around
// the object) hold it to the end.
TEST_F(HostTest, AKilledHostLeavesWithAllItsFingersAndTheOthersHold) {
  const std::string scenario = kScenarios + "hold_6f.yaml";
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Observer observer(domain_);
  nodes.StartPlanner("fastdds");
  nodes.StartCoordinator("cyclone");
  Process& host = nodes.StartFingerHost("host135", {1, 3, 5}, "fastdds");
  for (std::uint32_t id : {0u, 2u, 4u}) nodes.StartFinger(id, "fastdds");
  nodes.StartWorld("fastdds", {"--steps", "4000", "--wait-fingers", "6"});
  ASSERT_TRUE(HeldFor(observer, 2.0)) << nodes.Logs();
  const auto kill = Clock::now();
  host.Signal(SIGKILL);
  std::this_thread::sleep_for(1500ms);  // past the lease (0.5 s): all three out by then
  const auto after = Clock::now();
  for (std::uint32_t id : {1u, 3u, 5u}) {
    const auto last = observer.Finger(id).last_command;
    ASSERT_TRUE(last.has_value());
    const double exclusion = std::max(0.0, Seconds(*last - kill));
    std::printf("[ measure  ] host killed: finger %u's last command %.3f s after the kill\n", id,
                exclusion);
    // Lockstep decides nothing on the wall clock: the world waits for the step's answer until DDS
    // ends the fingers' instances at their writers' liveliness lease (500 ms).
    EXPECT_LT(exclusion, 0.5 + 0.25) << "finger " << id;
  }
  EXPECT_TRUE(CommandedAfter(observer, {0, 2, 4}, after)) << nodes.Logs();
  ASSERT_NO_FATAL_FAILURE(ExpectWorldNotDropped(nodes));
}

}  // namespace
}  // namespace palm::testing
