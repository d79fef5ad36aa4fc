// Multi-process tests of the node set: each node its own process and DDS participant, traffic on
// 127.0.0.1 (loopback profile) on a domain id of this test process, every process ended by PID.

#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <thread>

#include "integration/node_set.h"
#include "palm/transport/topics.h"
#include "support/json.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

const std::string kScenarios = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/";

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

class NodesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("palm_nodes_");
    domain_ = TestDomainId();
  }
  void TearDown() override {
    EXPECT_TRUE(shm_.NewSegments().empty()) << "shared-memory segments were left behind";
    shm_.Remove();
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  // The in-process run of `scenario` (palm_run), recorded to inprocess.csv in the test's dir.
  void RecordInProcess(const std::string& scenario) { testing::RecordInProcess(scenario, dir_); }
  // The largest difference of the object's state between the world's recording and the
  // in-process one, over every step (both must have the same steps).
  double LargestDifferenceFromInProcess() {
    return LargestStateDifference(dir_ + "/inprocess.csv", dir_ + "/world.csv");
  }
  std::string dir_;
  int domain_ = 0;
  ShmWatch shm_;
};

// ---- lockstep: the distributed run equals the in-process run --------------------------------

struct Mix {
  const char* name;
  const char* world;
  const char* planner;
  const char* coordinator;
  const char* fingers[3];
};

class Lockstep : public NodesTest, public ::testing::WithParamInterface<Mix> {};

TEST_P(Lockstep, EqualsTheInProcessRun) {
  const Mix& mix = GetParam();
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario));

  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  nodes.StartPlanner(mix.planner);
  nodes.StartCoordinator(mix.coordinator);
  for (std::uint32_t i = 0; i < 3; ++i) nodes.StartFinger(i, mix.fingers[i]);
  Process& world = nodes.StartWorld(mix.world);
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();

  const double worst = LargestDifferenceFromInProcess();
  EXPECT_LE(worst, 1e-9) << "largest difference of the object's state";
  std::printf("[ measure  ] %s: largest state difference %.3g\n", mix.name, worst);
}

#ifndef PALM_REALTIME_HOLD_ONLY
#ifndef PALM_REALTIME_HOLD_ONLY
// Malformed samples on the topics (NaN values, an unknown finger id) are refused, counted and
// logged; the lockstep run goes on exactly as without them.
TEST_F(NodesTest, BadSamplesAreRefusedCountedAndChangeNothing) {
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario));

  // The injector (Cyclone) is up before the nodes, so that every node finds it as it starts: the
  // lockstep run takes under a second, less than a late cross-vendor match can.
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.domain_id = domain_;
  o.name = "palm_test_injector";
  auto injector = transport::Participant::Create(o);
  // A finger's streams are in its partition (finger 0's actuation, finger 1's state, and the
  // unknown finger 99's actuation).
  auto in = [](std::uint32_t id) {
    return transport::EndpointOptions{.partition = topics::FingerPartition(id)};
  };
  auto actuation = injector->CreateWriter<msg::FingerActuation>(topics::kFingerActuation,
                                                                topics::kCycleReliable, {}, in(0));
  auto actuation99 = injector->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {}, in(99));
  auto state = injector->CreateWriter<msg::FingerState>(topics::kFingerState,
                                                        topics::kCycleReliable, {}, in(1));
  // The wrench stream has EXCLUSIVE ownership: the injector's writer (strength 0) is weaker than
  // the planner's (1), so its samples never reach a reader while the planner writes (ownership
  // keeps them out before any listener; the in-process hostile test injects from a stronger one).
  auto wrench = injector->CreateWriter<msg::WrenchCommand>(
      "palm/object/wrench", "palm.cycle.reliable.exclusive", {}, {.ownership_strength = 0});
  auto object =
      injector->CreateWriter<msg::ObjectState>("palm/object/state", "palm.cycle.reliable");

  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Observer observer(domain_);
  nodes.StartPlanner("fastdds");
  nodes.StartCoordinator("fastdds");
  for (std::uint32_t i = 0; i < 3; ++i) nodes.StartFinger(i, "fastdds");
  Process& world = nodes.StartWorld("fastdds");
  // Readers: actuation (world), state (coordinator, world, observer), wrench (world,
  // coordinator), object state (planner, coordinator, observer).
  ASSERT_TRUE(WaitUntil(
      [&] {
        return actuation->matched() >= 1 && actuation99->matched() >= 1 && state->matched() >= 3 &&
               wrench->matched() >= 2 && object->matched() >= 3;
      },
      30s))
      << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return observer.Object().step >= 50; }, 60s)) << nodes.Logs();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (int i = 0; i < 100 && world.Running(); ++i) {
    const std::uint64_t k = observer.Object().step;
    EXPECT_TRUE(actuation->Write({.finger_id = 0, .step = k, .torque = {nan, 0.1}}));
    EXPECT_TRUE(
        actuation99->Write({.finger_id = 99, .step = k, .torque = {0.1, 0.1}}));  // no such finger
    EXPECT_TRUE(state->Write({.finger_id = 1, .step = k, .position = {nan, 0.0}}));
    EXPECT_TRUE(wrench->Write({.step = k, .fx = nan}));
    EXPECT_TRUE(object->Write({.step = k, .x = nan}));
    std::this_thread::sleep_for(2ms);
  }
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();
  // Each node's refusals by topic and reason, from its end-of-run report (every bad sample kind
  // reached each of its readers while the run went on: how many of each depends on the timing).
  // The state of finger 1 without its incarnation is refused for that before its NaN is seen.
  const auto refused = [&](const std::string& node, const char* topic, const char* why) {
    const Json by = nodes.Report(node)["refused_by"];
    if (!by.Has(topic)) return std::uint64_t{0};
    if (why != nullptr) return by[topic].Has(why) ? by[topic][why].AsCount() : 0u;
    std::uint64_t n = 0;
    for (const auto& [reason, count] : by[topic].AsObject()) n += count.AsCount();
    return n;
  };
  EXPECT_GE(refused("world", topics::kFingerActuation, "non_finite"), 1u) << nodes.Logs();
  EXPECT_GE(refused("world", topics::kFingerActuation, "no_such_finger"), 1u);
  EXPECT_GE(refused("world", topics::kFingerState, nullptr), 1u);
  EXPECT_GE(refused("coordinator", topics::kFingerState, nullptr), 1u);
  EXPECT_GE(refused("coordinator", topics::kObjectState, "non_finite"), 1u);
  EXPECT_GE(refused("planner", topics::kObjectState, "non_finite"), 1u);
  EXPECT_EQ(nodes.Report("planner")["refused_by"].size(), 1u) << "the planner refused another kind";

  EXPECT_EQ(LargestDifferenceFromInProcess(), 0.0)
      << "the run differs from the one without bad input";
}
#endif

// Lockstep decides nothing on the wall clock: a finger, the coordinator and the planner, each
// stopped (SIGSTOP) for longer than the lockstep deadline (0.2 s) and shorter than its writers'
// liveliness lease (0.5 s), are waited for: the world does not step on without them, and the run
// equals the in-process run. (Before, the world stepped on without a finger after 0.2 s and the
// coordinator left a finger late by 0.2 s out of the distribution.)
TEST_F(NodesTest, LockstepNodesStoppedPastTheDeadlineChangeNoStep) {
  const std::string scenario = kScenarios + "exp1_grab_sine_angle.yaml";
  ASSERT_NO_FATAL_FAILURE(RecordInProcess(scenario));
  NodeSet nodes(scenario, domain_, "lockstep", dir_);
  Observer observer(domain_);
  nodes.StartPlanner("fastdds");
  nodes.StartCoordinator("cyclone");
  for (std::uint32_t i = 0; i < 3; ++i) nodes.StartFinger(i, "fastdds");
  Process& world = nodes.StartWorld("fastdds");
  std::uint64_t next = 20;
  for (const char* victim : {"finger1", "coordinator", "planner"}) {
    ASSERT_TRUE(WaitUntil([&] { return observer.Object().step >= next; }, 60s)) << nodes.Logs();
    ASSERT_TRUE(world.Running()) << "the run ended before " << victim << " was stopped";
    nodes.Get(victim).Signal(SIGSTOP);
    const std::uint64_t at_stop = observer.Object().step;
    std::this_thread::sleep_for(300ms);  // the stall itself: past the deadline, within the lease
    const std::uint64_t at_cont = observer.Object().step;
    nodes.Get(victim).Signal(SIGCONT);
    std::printf("[ measure  ] %s stopped 0.3 s at step %llu: the world stepped %llu times\n",
                victim, static_cast<unsigned long long>(at_stop),
                static_cast<unsigned long long>(at_cont - at_stop));
    EXPECT_LE(at_cont - at_stop, 1u) << "the world stepped on without " << victim;
    next = at_cont + 150;
  }
  ASSERT_EQ(world.WaitFor(120s), 0) << nodes.Logs();
  const auto timing = Json::LastObjectWith(world.Log(), "palm_world_timing")["palm_world_timing"];
  EXPECT_EQ(timing["lockstep_misses"].AsCount(), 0u) << "a step went on without a finger";
  const Json events = nodes.Report("coordinator")["events"];
  EXPECT_FALSE(events.Has("lockstep_went_on")) << "the coordinator went on without an input\n"
                                               << nodes.Get("coordinator").Log();
  EXPECT_EQ(LargestDifferenceFromInProcess(), 0.0)
      << "the stalled run differs from the in-process run";
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, Lockstep,
    ::testing::Values(
        Mix{"fastdds", "fastdds", "fastdds", "fastdds", {"fastdds", "fastdds", "fastdds"}},
        Mix{"cyclone", "cyclone", "cyclone", "cyclone", {"cyclone", "cyclone", "cyclone"}},
        Mix{"mixed", "fastdds", "cyclone", "fastdds", {"cyclone", "fastdds", "cyclone"}}),
    [](const auto& p) { return std::string(p.param.name); });
#endif

// ---- realtime: fingers join and leave while the object is held -------------------------------

// The node set holds the object while fingers join, leave and die (Hold), and the fingers keep safe
// when other nodes die (Safety). Each case runs under a clock given as its parameter.
class Realtime : public NodesTest, public ::testing::WithParamInterface<const char*> {
 protected:
  const char* clock() const { return GetParam(); }
  // Four-finger hold at 200 Hz for `seconds`; starts fingers `ids` (the world waits for them).
  // In lockstep the simulation runs faster than the wall clock: it is given three times the
  // simulated time, so that what the test does within wall-clock bounds happens while it runs.
  void StartHold(NodeSet& nodes, const std::vector<std::uint32_t>& ids, double seconds,
                 const char* coordinator_dds = "cyclone") {
    const char* dds = "fastdds";
    if (std::string(clock()) == "lockstep") seconds *= 3;
    nodes.StartPlanner(dds);
    nodes.StartCoordinator(coordinator_dds);
    for (std::uint32_t id : ids) nodes.StartFinger(id, dds);
    nodes.StartWorld(dds, {"--steps", std::to_string(static_cast<int>(seconds * 200)),
                           "--wait-fingers", std::to_string(ids.size())});
  }
  // The coordinator's live fingers in its newest health report (published about once a second;
  // 0 before the first).
  static std::uint32_t LiveFingers(const Observer& o) {
    const auto d = o.Diagnostics("palm_coordinator");
    return d ? d->live_fingers : 0u;
  }
  // Waits until the object has been held for `seconds` of realtime steps.
  bool Held(const Observer& o, double seconds) {
    return WaitUntil([&] { return o.Object().step >= seconds * 200; }, 60s);
  }
  // The world ran to its end and did not drop the object.
  void ExpectNotDropped(NodeSet& nodes) {
    Process& world = nodes.Get("world");
    ASSERT_EQ(world.WaitFor(90s), 0) << nodes.Logs();
    const std::string summary = LastJsonLine(world.Log());
    ASSERT_FALSE(summary.empty()) << world.Log();
    EXPECT_NE(summary.find("\"dropped\":false"), std::string::npos) << summary;
  }
  const std::string scenario_ = kScenarios + "hold_4f.yaml";
};

class Safety : public Realtime {};

class Hold : public Realtime {
 protected:
  // Finger 3 on `finger_dds` joins a node set on Fast DDS that holds the object with fingers
  // 0-2, and is commanded within a second of its process start.
  void ExpectJoinWithinOneSecond(const char* finger_dds) {
    NodeSet nodes(scenario_, domain_, clock(), dir_);
    Observer observer(domain_);
    StartHold(nodes, {0, 1, 2}, 6.0, "fastdds");
    ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
    const auto start = Clock::now();
    nodes.StartFinger(3, finger_dds);
    ASSERT_TRUE(WaitUntil([&] { return observer.Finger(3).first_command.has_value(); }, 5s))
        << nodes.Logs();
    const double join = Seconds(*observer.Finger(3).first_command - start);
    std::printf("[ measure  ] join (%s finger): process start to first command %.3f s\n",
                finger_dds, join);
    EXPECT_LT(join, 1.0) << "the finger's first command came " << join
                         << " s after its process started\n"
                         << nodes.Logs();
    ExpectNotDropped(nodes);
  }
};

TEST_P(Hold, AFingerStartedMidRunIsUsedWithinOneSecond) {
  ExpectJoinWithinOneSecond("fastdds");
}

// Cyclone newcomer, Fast DDS peers: the case the Cyclone backend's discovery wait is for.
TEST_P(Hold, AFingerOfTheOtherVendorStartedMidRunIsUsedWithinOneSecond) {
  ExpectJoinWithinOneSecond("cyclone");
}

TEST_P(Hold, AFingerStoppedBySigtermIsReplacedAndTheObjectHeld) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 6.0);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  const auto stop = Clock::now();
  nodes.Get("finger2").Signal(SIGTERM);
  ASSERT_EQ(nodes.Get("finger2").WaitFor(5s), 0) << nodes.Logs();
  std::this_thread::sleep_for(300ms);  // commands would keep coming in this window if it stayed
  const auto last = observer.Finger(2).last_command;
  ASSERT_TRUE(last.has_value());
  const double exclusion = std::max(0.0, Seconds(*last - stop));
  std::printf("[ measure  ] SIGTERM: last command %.4f s after the signal\n", exclusion);
  EXPECT_LT(exclusion, 0.1);
  ExpectNotDropped(nodes);
}

TEST_P(Hold, AFingerKilledBySigkillLeavesTheDistributionThenTheSet) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 6.0);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  const auto kill = Clock::now();
  const std::uint64_t step_at_kill = observer.Object().step;
  nodes.Get("finger2").Signal(SIGKILL);
  std::this_thread::sleep_for(500ms);
  const std::uint64_t steps_after_kill = observer.Object().step - step_at_kill;
  if (std::string(clock()) == "realtime") {
    // The others go on at the rate (100 steps in 0.5 s at 200 Hz) rather than waiting for the
    // dead finger each step until its lease ends.
    std::printf("[ measure  ] SIGKILL: %llu steps in the 0.5 s after the kill\n",
                static_cast<unsigned long long>(steps_after_kill));
    EXPECT_GT(steps_after_kill, 60u);
  }
  const auto last = observer.Finger(2).last_command;
  ASSERT_TRUE(last.has_value());
  const double exclusion = std::max(0.0, Seconds(*last - kill));
  std::printf("[ measure  ] SIGKILL: last command %.4f s after the kill\n", exclusion);
  // Realtime excludes a dead finger at its missed deadlines. Lockstep decides nothing on the wall
  // clock: the world waits for the step's answer (the coordinator answers each resend with the
  // step's commands) until DDS ends the finger's instances at its writers' liveliness lease
  // (500 ms, deploy/dds/palm_qos.xml).
  EXPECT_LT(exclusion, std::string(clock()) == "realtime" ? 0.25 : 0.5 + 0.25);
  EXPECT_TRUE(WaitUntil([&] { return LiveFingers(observer) == 3u; }, 5s))
      << "the coordinator still has the killed finger\n"
      << nodes.Logs();
  ExpectNotDropped(nodes);
}

// Readmission: a finger paused past its lease is removed by the hand; once it runs again it is
// no longer commanded, announces itself again and is taken back and commanded within a second.
TEST_P(Hold, AFingerPausedPastItsLeaseIsReadmittedWithinOneSecond) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 9.0);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  Process& finger = nodes.Get("finger3");
  finger.Signal(SIGSTOP);
  const bool out = WaitUntil([&] { return LiveFingers(observer) == 3u; }, 5s);
  const auto resume = Clock::now();
  finger.Signal(SIGCONT);
  ASSERT_TRUE(out) << "the paused finger was never removed\n" << nodes.Logs();
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto c = observer.Finger(3).last_command;
        return c.has_value() && *c > resume;
      },
      5s))
      << nodes.Logs();
  const double back = Seconds(*observer.Finger(3).last_command - resume);
  std::printf("[ measure  ] paused past its lease: commanded again %.3f s after SIGCONT\n", back);
  EXPECT_LT(back, 1.0);
  ExpectNotDropped(nodes);
  const Json events = nodes.Report("finger3")["events"];
  EXPECT_TRUE(events.Has("reannouncements") && events["reannouncements"].AsCount() >= 1u)
      << "the readmitted finger never announced itself again\n"
      << finger.Log();
}

// ---- safety ----------------------------------------------------------------------------------

bool AllIn(const Observer& o, std::initializer_list<std::uint32_t> ids, msg::FingerMode mode) {
  for (std::uint32_t id : ids) {
    if (o.Finger(id).state.mode != mode) return false;
  }
  return true;
}

// The largest distance of the object from `from` seen until `until` (polled; a measurement over a
// fixed window, not a wait for something to happen).
double LargestExcursion(const Observer& o, const msg::ObjectState& from, Clock::time_point until) {
  double largest = 0.0;
  while (Clock::now() < until) {
    const msg::ObjectState s = o.Object();
    largest = std::max(largest, std::hypot(s.x - from.x, s.y - from.y));
    std::this_thread::sleep_for(10ms);
  }
  return largest;
}

// No commander: the fingers hold what they hold for the hold time (2 s), then release on their own.
TEST_P(Safety, FingersHoldWhenCommandsStopThenRelease) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 8.0);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  const msg::ObjectState before = observer.Object();
  const auto kill = Clock::now();
  nodes.Get("coordinator").Signal(SIGKILL);
  ASSERT_TRUE(WaitUntil(
      [&] {
        return AllIn(observer, {0, 1, 2, 3}, msg::FingerMode::kHold);
      },
      2s))
      << nodes.Logs();
  const double holding = Seconds(Clock::now() - kill);
  const double sag = LargestExcursion(observer, before, kill + 1800ms);
  std::printf(
      "[ measure  ] coordinator killed: every finger holding after %.3f s; the object "
      "moved %.1f mm in the first 1.8 s\n",
      holding, sag * 1e3);
  EXPECT_LT(sag, 0.01) << "the hold let the object go";
  ASSERT_TRUE(WaitUntil(
      [&] {
        return AllIn(observer, {0, 1, 2, 3}, msg::FingerMode::kRelease);
      },
      3s))
      << nodes.Logs();
  std::printf("[ measure  ] releasing %.3f s after the kill\n", Seconds(Clock::now() - kill));
}

TEST_P(Safety, APlannerThatDiesMakesTheFingersHold) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 5.0);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  nodes.Get("planner").Signal(SIGKILL);
  EXPECT_TRUE(WaitUntil(
      [&] {
        return AllIn(observer, {0, 1, 2, 3}, msg::FingerMode::kHold);
      },
      2s))
      << nodes.Logs();
}

// A coordinator restarted within the hold time takes the held object over: held to the end.
TEST_P(Safety, ARestartedCoordinatorPicksTheLiveFingersUpAgain) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 8.0);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  nodes.Get("coordinator").Signal(SIGKILL);
  ASSERT_TRUE(WaitUntil(
      [&] {
        return AllIn(observer, {0, 1, 2, 3}, msg::FingerMode::kHold);
      },
      2s))
      << nodes.Logs();
  for (std::uint32_t id : {0u, 1u, 2u, 3u}) observer.Reset(id);
  const auto restart = Clock::now();
  nodes.StartCoordinator("fastdds", "coordinator2");
  EXPECT_TRUE(WaitUntil(
      [&] {
        for (std::uint32_t id : {0u, 1u, 2u, 3u}) {
          const auto f = observer.Finger(id);
          const auto m = f.state.mode;
          if (!f.first_command || m == msg::FingerMode::kSafe || m == msg::FingerMode::kHold ||
              m == msg::FingerMode::kRelease) {
            return false;
          }
        }
        return true;
      },
      5s))
      << nodes.Logs();
  std::printf("[ measure  ] coordinator restarted: every finger commanded again after %.3f s\n",
              Seconds(Clock::now() - restart));
  ExpectNotDropped(nodes);
}

// ---- hot standby: replicas of the planner and the coordinator
// ------------------------------------

// Two replicas of the coordinator (or the planner), strengths 2 and 1 on different vendors, with
// four fingers holding the object in realtime. The owner (2) is killed (SIGKILL) or frozen
// (SIGSTOP, then SIGCONT): the standby's samples take over and the object is held. Takeovers are
// measured at the observer, whose readers request the fingers' DEADLINE (50 ms) so that it passes
// ownership on when they do, and printed; the bound asserted is loose (a timing target is not a
// test on this shared machine), the hold is the result.
class Standby : public Realtime {
 protected:
  // `planners` and `coordinators`: the vendors of replicas 2 and 1 (one name: a single node).
  void StartReplicas(NodeSet& nodes, const std::vector<std::string>& planners,
                     const std::vector<std::string>& coordinators, double seconds) {
    auto start = [&](const std::vector<std::string>& vendors, bool planner) {
      for (std::size_t i = 0; i < vendors.size(); ++i) {
        const std::string k = std::to_string(vendors.size() - i);
        const std::vector<std::string> replica = vendors.size() > 1
                                                     ? std::vector<std::string>{"--replica", k}
                                                     : std::vector<std::string>{};
        const std::string name =
            std::string(planner ? "planner" : "coordinator") + (vendors.size() > 1 ? "_r" + k : "");
        if (planner) {
          nodes.StartPlanner(vendors[i], name, replica);
        } else {
          nodes.StartCoordinator(vendors[i], name, replica);
        }
      }
    };
    start(planners, true);
    start(coordinators, false);
    for (std::uint32_t id : {0u, 1u, 2u, 3u}) nodes.StartFinger(id, "fastdds");
    nodes.StartWorld("fastdds", {"--steps", std::to_string(static_cast<int>(seconds * 200)),
                                 "--wait-fingers", "4"});
  }
  static bool CommandsFrom(const Observer& o, std::uint32_t replica) {
    for (std::uint32_t id : {0u, 1u, 2u, 3u}) {
      if (!o.Finger(id).last_command || o.Finger(id).command.replica != replica) return false;
    }
    return true;
  }
  // The change of owner to `to` that came after `since`, of finger `id`'s commands (or of the
  // wrench when id is negative).
  static std::optional<Observer::OwnerChange> ChangeTo(const Observer& o, int id, std::uint32_t to,
                                                       Clock::time_point since) {
    const auto changes =
        id < 0 ? o.WrenchOwners() : o.CommandOwners(static_cast<std::uint32_t>(id));
    for (const auto& c : changes) {
      if (c.to == to && c.first_to > since) return c;
    }
    return std::nullopt;
  }
  void Report(const char* what, const Observer::OwnerChange& c, Clock::time_point event) {
    std::printf(
        "[ measure  ] %s: standby's first sample %.1f ms after the event, %.1f ms after "
        "the owner's last\n",
        what, Seconds(c.first_to - event) * 1e3, Seconds(c.first_to - c.last_from) * 1e3);
    // Not asserted: the nodes run SCHED_FIFO and can starve this test process, whose observer then
    // sees nothing for seconds (seen: 4 s) while the fingers were commanded all along; the hold is
    // the result.
  }
  // The change of owner of every finger's commands from `from` to `to` after `since`: no jump in
  // the commanded force beyond what the state explains (the old owner's own largest change over as
  // many steps, plus 0.5 N, as the in-process test InProcessNodeSet.AStandbyCoordinator...);
  // `share` < 1 bounds a warm replica's return tighter.
  static void ExpectNoJump(const Observer& o, std::uint32_t from, std::uint32_t to,
                           Clock::time_point since, double share = 1.0) {
    for (std::uint32_t id : {0u, 1u, 2u, 3u}) {
      const auto t = MeasureTakeover(o.Commands(id), from, to, since);
      EXPECT_TRUE(t.has_value()) << "finger " << id << ": no change " << from << " -> " << to;
      if (!t) continue;
      std::printf(
          "[ measure  ] finger %u, replica %u -> %u: %llu steps apart, force jump %.3f N "
          "(the old owner's largest change over as many steps %.3f N)\n",
          id, from, to, static_cast<unsigned long long>(t->gap_steps), t->jump, t->explained);
      EXPECT_LE(t->jump, share * (t->explained + 0.5)) << "finger " << id;
    }
  }
  const double kFingersDeadline = 0.05;  // DeadlineFor(realtime, 5 ms)
};

TEST_P(Standby, AKilledOwnerCoordinatorIsReplacedByItsStandbyAndTheObjectHeld) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_, kFingersDeadline);
  StartReplicas(nodes, {"fastdds"}, {"cyclone", "fastdds"}, 6.0);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return CommandsFrom(observer, 2); }, 2s))
      << "replica 2 does not own every command stream\n"
      << nodes.Logs();
  const auto kill = Clock::now();
  nodes.Get("coordinator_r2").Signal(SIGKILL);
  ASSERT_TRUE(WaitUntil([&] { return CommandsFrom(observer, 1); }, 3s)) << nodes.Logs();
  for (int id = 0; id < 4; ++id) {
    const auto c = ChangeTo(observer, id, 1, kill);
    ASSERT_TRUE(c.has_value()) << "finger " << id;
    Report(("coordinator SIGKILL, finger " + std::to_string(id)).c_str(), *c, kill);
  }
  ExpectNoJump(observer, 2, 1, kill);
  ExpectNotDropped(nodes);
}

TEST_P(Standby, AKilledOwnerPlannerIsReplacedByItsStandbyAndTheObjectHeld) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_, kFingersDeadline);
  StartReplicas(nodes, {"cyclone", "fastdds"}, {"fastdds"}, 6.0);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return observer.WrenchReplica() == 2; }, 2s)) << nodes.Logs();
  const auto kill = Clock::now();
  nodes.Get("planner_r2").Signal(SIGKILL);
  ASSERT_TRUE(WaitUntil([&] { return ChangeTo(observer, -1, 1, kill).has_value(); }, 3s))
      << nodes.Logs();
  Report("planner SIGKILL, wrench", *ChangeTo(observer, -1, 1, kill), kill);
  ExpectNotDropped(nodes);
}

// A frozen owner is replaced; once it runs again it warms up on fresh inputs and takes its rank
// back, and the object is held throughout.
TEST_P(Standby, AFrozenOwnerCoordinatorIsReplacedAndTakesItsRankBackOnceWarm) {
  NodeSet nodes(scenario_, domain_, clock(), dir_);
  Observer observer(domain_, kFingersDeadline);
  StartReplicas(nodes, {"fastdds"}, {"fastdds", "cyclone"}, 7.0);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return CommandsFrom(observer, 2); }, 2s)) << nodes.Logs();
  Process& owner = nodes.Get("coordinator_r2");
  const auto freeze = Clock::now();
  owner.Signal(SIGSTOP);
  const bool replaced = WaitUntil([&] { return CommandsFrom(observer, 1); }, 3s);
  std::this_thread::sleep_for(500ms);
  const auto resume = Clock::now();
  owner.Signal(SIGCONT);
  ASSERT_TRUE(replaced) << nodes.Logs();
  Report("coordinator SIGSTOP, finger 0", *ChangeTo(observer, 0, 1, freeze), freeze);
  ASSERT_TRUE(WaitUntil([&] { return CommandsFrom(observer, 2); }, 3s)) << nodes.Logs();
  const auto back = ChangeTo(observer, 0, 2, resume);
  ASSERT_TRUE(back.has_value());
  std::printf("[ measure  ] SIGCONT: replica 2 owns finger 0's commands again %.1f ms later\n",
              Seconds(back->first_to - resume) * 1e3);
  ExpectNoJump(observer, 2, 1, freeze);
  // The returning replica computes from the same inputs as the one it replaces.
  ExpectNoJump(observer, 1, 2, resume, 0.25);
  ExpectNotDropped(nodes);
  const Json events = nodes.Report("coordinator_r2")["events"];
  EXPECT_TRUE(events.Has("standby_warm_ups") && events["standby_warm_ups"].AsCount() >= 1u)
      << "the frozen owner wrote again without warming up\n"
      << owner.Log();
}

auto ClockName = [](const auto& info) { return std::string(info.param); };
// Holding through a change of fingers in realtime depends on every cycle finishing within its
// 5 ms period; on a loaded 2-core machine it does not always (see the notes of the node-set
// issue), so those cases run in their own binary (label realtime), apart from the default suite.
INSTANTIATE_TEST_SUITE_P(Clocks, Hold, ::testing::Values(PALM_HOLD_CLOCK), ClockName);
#ifndef PALM_REALTIME_HOLD_ONLY
INSTANTIATE_TEST_SUITE_P(Clocks, Safety, ::testing::Values("realtime", "lockstep"), ClockName);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Standby);
#else
// Hot standby is a realtime matter: it runs with the realtime hold cases.
INSTANTIATE_TEST_SUITE_P(Clocks, Standby, ::testing::Values("realtime"), ClockName);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Safety);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Lockstep);
#endif

}  // namespace
}  // namespace palm::testing
