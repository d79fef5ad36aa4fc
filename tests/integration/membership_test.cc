// Membership you can trust (fencing of finger ids), multi-process: each node its own process and
// DDS participant on 127.0.0.1, a domain id of this test process, every process ended by PID.
//   - a second process with a live finger's id, started mid-run, is refused and exits with a
//     message; its leave does not evict the live finger;
//   - two processes with one id started together: one goes, the other is the hand's finger 1;
//   - hostile samples from a test participant (a phantom copy of a live finger's descriptor with
//     another incarnation, its states, actuations, LEAVING and disposals; samples of an id the hand
//     does not have): no node stops or stalls, each is refused and counted.

#include <gtest/gtest.h>
#include <signal.h>

#include <cstdio>
#include <filesystem>
#include <regex>
#include <thread>

#include "integration/node_set.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/scenario.h"
#include "palm/transport/topics.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

const std::string kHold = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/hold_4f.yaml";

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

// The incarnation (hex) of the last "finger N claimed by incarnation X" line of a node's log.
std::string LastClaim(const std::string& log, std::uint32_t id) {
  const std::regex re("finger " + std::to_string(id) + " claimed by incarnation ([0-9a-f]+)");
  std::string last;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator();
       ++it) {
    last = (*it)[1];
  }
  return last;
}

std::string Hex(std::uint64_t v) {
  char text[32];
  std::snprintf(text, sizeof text, "%llx", static_cast<unsigned long long>(v));
  return text;
}

// The rejected_samples of `node` in the world's {"palm_nodes":[...]} line, or -1.
long long Rejected(const std::string& world_log, const std::string& node) {
  const std::regex re("\"node\":\"" + node + "\"[^}]*\"rejected_samples\":([0-9]+)");
  std::smatch m;
  return std::regex_search(world_log, m, re) ? std::stoll(m[1]) : -1;
}

bool Has(const std::string& text, const std::string& what) {
  return text.find(what) != std::string::npos;
}

class Membership : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("palm_membership_");
    domain_ = TestDomainId();
  }
  void TearDown() override {
    EXPECT_TRUE(shm_.NewSegments().empty()) << "shared-memory segments were left behind";
    shm_.Remove();
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  // The four-finger hold in realtime at 200 Hz for `seconds` of steps; fingers `ids` started. The
  // runs are long enough for the test's own steps when the nodes (SCHED_FIFO) starve this process.
  void StartHold(NodeSet& nodes, const std::vector<std::uint32_t>& ids, double seconds,
                 std::size_t wait) {
    nodes.StartPlanner("fastdds");
    nodes.StartCoordinator("cyclone");
    for (std::uint32_t id : ids) nodes.StartFinger(id, "fastdds");
    nodes.StartWorld("fastdds", {"--steps", std::to_string(static_cast<int>(seconds * 200)),
                                 "--wait-fingers", std::to_string(wait)});
  }
  bool Held(const Observer& o, double seconds) {
    return WaitUntil([&] { return o.Object().step >= seconds * 200; }, 60s);
  }
  void ExpectNotDropped(NodeSet& nodes) {
    Process& world = nodes.Get("world");
    ASSERT_EQ(world.WaitFor(90s), 0) << nodes.Logs();
    const std::string summary = LastJsonLine(world.Log());
    EXPECT_NE(summary.find("\"dropped\":false"), std::string::npos) << summary;
  }
  std::string dir_;
  int domain_ = 0;
  ShmWatch shm_;
};

class DuplicateMidRun : public Membership, public ::testing::WithParamInterface<const char*> {};

TEST_P(DuplicateMidRun, IsRefusedWithAMessageAndItsLeaveDoesNotEvictTheLiveFinger) {
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 16.0, 4);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  const std::uint64_t live = observer.Finger(1).state.incarnation;
  ASSERT_NE(live, 0u);

  Process& duplicate = nodes.StartFinger(1, GetParam(), {}, "finger1_duplicate");
  const auto code = duplicate.WaitFor(10s);
  const auto gone = Clock::now();
  ASSERT_TRUE(code.has_value()) << "the duplicate still runs\n" << nodes.Logs();
  EXPECT_EQ(*code, 1) << duplicate.Log();
  EXPECT_TRUE(Has(duplicate.Log(), "error: finger 1 is already live (incarnation " + Hex(live)) ||
              Has(duplicate.Log(), "error: finger 1 is claimed by an earlier process too"))
      << duplicate.Log();
  std::printf("[ measure  ] duplicate (%s) ended %s\n", GetParam(),
              Has(duplicate.Log(), "already live") ? "before announcing" : "after announcing");

  // The live finger is still the hand's finger 1, commanded after the duplicate left.
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto c = observer.Finger(1).last_command;
        return c.has_value() && Seconds(*c - gone) > 1.0;
      },
      5s))
      << nodes.Logs();
  EXPECT_TRUE(nodes.Get("finger1").Running());
  EXPECT_EQ(observer.Finger(1).state.incarnation, live);
  for (const char* node : {"world", "coordinator"}) {
    const std::string log = nodes.Get(node).Log();
    EXPECT_FALSE(Has(log, "finger 1 out")) << node << ":\n" << log;
    EXPECT_EQ(LastClaim(log, 1), Hex(live)) << node << ":\n" << log;
  }
  ExpectNotDropped(nodes);
}

INSTANTIATE_TEST_SUITE_P(Vendors, DuplicateMidRun, ::testing::Values("fastdds", "cyclone"),
                         [](const auto& p) { return std::string(p.param); });

TEST_F(Membership, TwoProcessesWithOneIdStartedTogetherOneGoesTheOtherIsTheFinger) {
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  nodes.StartFinger(1, "fastdds", {}, "finger1_a");
  nodes.StartFinger(1, "fastdds", {}, "finger1_b");
  StartHold(nodes, {0, 2, 3}, 16.0, 4);
  Process* a = &nodes.Get("finger1_a");
  Process* b = &nodes.Get("finger1_b");
  ASSERT_TRUE(WaitUntil([&] { return !a->Running() || !b->Running(); }, 10s)) << nodes.Logs();
  const auto gone = Clock::now();
  Process* loser = a->Running() ? b : a;
  Process* winner = loser == a ? b : a;
  EXPECT_EQ(loser->WaitFor(1s), 1) << loser->Log();
  EXPECT_TRUE(Has(loser->Log(), "error: finger 1 is already live") ||
              Has(loser->Log(), "error: finger 1 is claimed by an earlier process too"))
      << loser->Log();
  EXPECT_TRUE(winner->Running()) << winner->Log();

  // The hand's finger 1 is the winner: its states are the only ones, both nodes hold its
  // incarnation, and it is commanded.
  std::uint64_t incarnation = 0;
  const bool settled = WaitUntil(
      [&] {
        const auto f = observer.Finger(1);
        incarnation = f.state.incarnation;
        return f.last_state && Seconds(*f.last_state - gone) > 0.5 && incarnation != 0 &&
               f.last_command && Seconds(*f.last_command - gone) > 0.5 &&
               LastClaim(nodes.Get("world").Log(), 1) == Hex(incarnation) &&
               LastClaim(nodes.Get("coordinator").Log(), 1) == Hex(incarnation);
      },
      8s);
  EXPECT_TRUE(settled) << "incarnation " << Hex(incarnation) << "\n" << nodes.Logs();
  std::printf("[ measure  ] started together: settled %.3f s after the loser ended\n",
              Seconds(Clock::now() - gone));
  EXPECT_TRUE(winner->Running());
  ExpectNotDropped(nodes);
}

TEST_F(Membership, PhantomCopiesOfALiveFingerAreRefusedCountedAndStopNothing) {
  // The injector is up before the nodes, so that every node has found it when it writes.
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.domain_id = domain_;
  o.name = "palm_test_phantom";
  auto injector = transport::Participant::Create(o);
  // A finger's streams are in its partition: writers of finger 1's and of the unknown id 42's.
  const transport::EndpointOptions in1{.partition = topics::FingerPartition(1)};
  const transport::EndpointOptions in42{.partition = topics::FingerPartition(42)};
  auto descriptors = injector->CreateWriter<msg::FingerDescriptor>(
      topics::kFingerDescriptor, topics::kDescriptorProfile, {}, in1);
  auto states = injector->CreateWriter<msg::FingerState>(topics::kFingerState,
                                                         topics::kCycleReliable, {}, in1);
  auto actuations = injector->CreateWriter<msg::FingerActuation>(topics::kFingerActuation,
                                                                 topics::kCycleReliable, {}, in1);
  auto states42 = injector->CreateWriter<msg::FingerState>(topics::kFingerState,
                                                           topics::kCycleReliable, {}, in42);
  auto actuations42 = injector->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {}, in42);
  // The command stream has EXCLUSIVE ownership (hot standby): a writer of it must be exclusive too.
  auto commands = injector->CreateWriter<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {},
      {.ownership_strength = 0, .partition = topics::FingerPartition(42)});  // the unknown id's

  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 20.0, 4);
  // Past finger 1's joining (3 s from its announcement): a finger in use never gives its id up.
  ASSERT_TRUE(Held(observer, 4.0)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return actuations->matched() >= 1 && states->matched() >= 2; }, 5s));

  const hand::Scenario scenario = hand::LoadScenario(kHold);
  msg::FingerDescriptor phantom = hand::MakeDescriptor(*scenario.Finger(1));
  phantom.incarnation = 1;  // "older" than any real process: the strongest claim there is
  phantom.host = "phantom";
  const std::uint64_t step_before = observer.Object().step;
  const auto start = Clock::now();
  EXPECT_TRUE(descriptors->Write(phantom));
  // A second at a finger's own rate, 3 s at most when the nodes (SCHED_FIFO) starve this process.
  int n = 0;
  for (int i = 0; i < 200 && Clock::now() - start < 3s; ++i, ++n) {
    const std::uint64_t k = observer.Object().step;
    EXPECT_TRUE(states->Write(
        {.finger_id = 1, .step = k, .mode = msg::FingerMode::kContact, .incarnation = 1}));
    EXPECT_TRUE(
        actuations->Write({.finger_id = 1, .step = k, .torque = {0.05, -0.05}, .incarnation = 1}));
    // An id the hand does not have.
    EXPECT_TRUE(states42->Write({.finger_id = 42, .step = k, .incarnation = 5}));
    EXPECT_TRUE(actuations42->Write({.finger_id = 42, .step = k, .incarnation = 5}));
    EXPECT_TRUE(commands->Write({.finger_id = 42, .step = k}));
    if (i % 50 == 0) EXPECT_TRUE(descriptors->Write(phantom));
    std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(states->Write({.finger_id = 1,
                             .step = observer.Object().step,
                             .mode = msg::FingerMode::kLeaving,
                             .incarnation = 1}));
  msg::FingerState state_key;
  state_key.finger_id = 1;
  EXPECT_TRUE(states->Dispose(state_key));
  msg::FingerDescriptor descriptor_key;
  descriptor_key.finger_id = 1;
  EXPECT_TRUE(descriptors->Dispose(descriptor_key));
  const double injected_s = Seconds(Clock::now() - start);
  const std::uint64_t steps = observer.Object().step - step_before;
  std::printf("[ measure  ] %llu steps in the %.2f s of injection (%d rounds)\n",
              static_cast<unsigned long long>(steps), injected_s, n);
  EXPECT_GT(static_cast<double>(steps), 0.6 * 200 * injected_s) << "the world stalled";

  // Finger 1 stays in: commanded a second after the phantom's LEAVING and disposals.
  const auto end = Clock::now();
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto c = observer.Finger(1).last_command;
        return c.has_value() && Seconds(*c - end) > 1.0;
      },
      5s))
      << nodes.Logs();
  for (const char* name : {"finger0", "finger1", "finger2", "finger3", "coordinator", "planner"}) {
    EXPECT_TRUE(nodes.Get(name).Running()) << name << "\n" << nodes.Get(name).Log();
  }
  EXPECT_TRUE(Has(nodes.Get("finger1").Log(), "claims finger 1 too"));
  ExpectNotDropped(nodes);
  const std::string world = nodes.Get("world").Log();
  const std::string coordinator = nodes.Get("coordinator").Log();
  for (const std::string* log : {&world, &coordinator}) {
    EXPECT_TRUE(Has(*log, "refused finger 1's descriptor of incarnation 1 (host phantom)")) << *log;
    EXPECT_TRUE(Has(*log, "refused a state of finger 1 from incarnation 1")) << *log;
    EXPECT_FALSE(Has(*log, "finger 1 out")) << *log;
  }
  EXPECT_TRUE(Has(coordinator, "refused a LEAVING state of finger 1 from incarnation 1"))
      << coordinator;
  EXPECT_TRUE(Has(world, "refused an actuation of finger 1 from incarnation 1")) << world;
  EXPECT_TRUE(Has(world, "refused an actuation of finger 42: no such finger")) << world;
  EXPECT_TRUE(Has(world, "refused a finger state of finger 42: no such finger")) << world;
  EXPECT_TRUE(Has(world, "refused a command of finger 42: no such finger")) << world;
  // Counted: the world's table has every node's refusals (of n samples of each kind; the world
  // reads states best-effort).
  EXPECT_GE(Rejected(world, "palm_world"), 3 * n) << world;
  // The coordinator reads states reliably: the phantom's n and finger 42's n (its log of "no such
  // finger" may be used up by the states that came before their descriptors at the start).
  EXPECT_GE(Rejected(world, "palm_coordinator"), 2 * n) << world;
}

}  // namespace
}  // namespace palm::testing
