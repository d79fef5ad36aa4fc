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

double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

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
              Has(duplicate.Log(), "error: finger 1 is held by incarnation " + Hex(live)))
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
              Has(loser->Log(), "error: finger 1 is held by incarnation"))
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
  auto states =
      injector->CreateWriter<msg::FingerState>(topics::kFingerState, topics::kCycleReliable, {}, in1);
  auto actuations = injector->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {}, in1);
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
  descriptors->Write(phantom);
  // A second at a finger's own rate, 3 s at most when the nodes (SCHED_FIFO) starve this process.
  int n = 0;
  for (int i = 0; i < 200 && Clock::now() - start < 3s; ++i, ++n) {
    const std::uint64_t k = observer.Object().step;
    states->Write({.finger_id = 1, .step = k, .mode = msg::FingerMode::kContact,
                   .incarnation = 1});
    actuations->Write({.finger_id = 1, .step = k, .torque = {0.05, -0.05}, .incarnation = 1});
    // An id the hand does not have.
    states42->Write({.finger_id = 42, .step = k, .incarnation = 5});
    actuations42->Write({.finger_id = 42, .step = k, .incarnation = 5});
    commands->Write({.finger_id = 42, .step = k});
    if (i % 50 == 0) descriptors->Write(phantom);
    std::this_thread::sleep_for(5ms);
  }
  states->Write({.finger_id = 1, .step = observer.Object().step,
                 .mode = msg::FingerMode::kLeaving, .incarnation = 1});
  msg::FingerState state_key;
  state_key.finger_id = 1;
  states->Dispose(state_key);
  msg::FingerDescriptor descriptor_key;
  descriptor_key.finger_id = 1;
  descriptors->Dispose(descriptor_key);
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

// ---- a finger id speaks for its partition; authority in membership, not start times --------

// Whether finger `id` is commanded more than `after_s` after `since`, waited for up to `timeout`.
bool CommandedAfter(const Observer& o, std::uint32_t id, Clock::time_point since, double after_s,
                    std::chrono::milliseconds timeout) {
  return WaitUntil(
      [&] {
        const auto c = o.Finger(id).last_command;
        return c.has_value() && Seconds(*c - since) > after_s;
      },
      timeout);
}

// A test participant of `dds` with writers in finger partitions (as any participant of the
// domain can make them unsecured).
struct Injector {
  Injector(int domain, const std::string& dds) {
    transport::ParticipantOptions o;
    o.backend = transport::ParseBackend(dds);
    o.domain_id = domain;
    o.name = "palm_test_injector";
    participant = transport::Participant::Create(o);
  }
  template <class M>
  std::unique_ptr<transport::Writer<M>> In(std::uint32_t partition_of, const char* topic,
                                           const char* profile) {
    return participant->CreateWriter<M>(topic, profile, {},
                                        {.partition = topics::FingerPartition(partition_of)});
  }
  std::unique_ptr<transport::Participant> participant;
};

msg::FingerDescriptor DescriptorLike(std::uint32_t spec, std::uint32_t id, std::uint64_t incarnation) {
  const hand::Scenario scenario = hand::LoadScenario(kHold);
  msg::FingerDescriptor d = hand::MakeDescriptor(*scenario.Finger(spec));
  d.finger_id = id;
  d.incarnation = incarnation;
  d.host = "phantom";
  return d;
}

// The same finger moved 0.4 m away, clear of the object and the other fingers: a phantom that the
// world simulates changes it by its answers only, not by a linkage in another finger's place.
msg::FingerDescriptor DescriptorAway(std::uint32_t id, std::uint64_t incarnation) {
  msg::FingerDescriptor d = DescriptorLike(1, id, incarnation);
  d.base_y += 0.4;
  d.workspace_centre[1] += 0.4;
  d.initial_endpoint[1] += 0.4;
  for (std::size_t i = 0; i < d.workspace_points && i < d.workspace_y.size(); ++i) {
    d.workspace_y[i] += 0.4;
  }
  return d;
}

class ForeignPartition : public Membership, public ::testing::WithParamInterface<const char*> {};

// From finger 1's partition: a phantom finger 7's descriptor, finger 2's LEAVING state (with
// finger 2's real incarnation) and its actuations. Each is refused by the world and the coordinator
// (its finger id is not its partition's): finger 7 is never commanded, finger 2 stays.
TEST_P(ForeignPartition, SamplesForAnotherFingerAreRefusedAndCounted) {
  Injector injector(domain_, GetParam());
  auto descriptors = injector.In<msg::FingerDescriptor>(1, topics::kFingerDescriptor,
                                                        topics::kDescriptorProfile);
  auto states =
      injector.In<msg::FingerState>(1, topics::kFingerState, topics::kCycleReliable);
  auto actuations =
      injector.In<msg::FingerActuation>(1, topics::kFingerActuation, topics::kCycleReliable);
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 16.0, 4);
  ASSERT_TRUE(Held(observer, 2.5)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return states->matched() >= 2 && actuations->matched() >= 1; }, 5s));
  const std::uint64_t two = observer.Finger(2).state.incarnation;
  ASSERT_NE(two, 0u);
  const auto start = Clock::now();
  int n = 0;
  for (int i = 0; i < 200 && Clock::now() - start < 3s; ++i, ++n) {
    const std::uint64_t k = observer.Object().step;
    if (i % 20 == 0) descriptors->Write(DescriptorLike(1, 7, 77));
    states->Write({.finger_id = 2, .step = k, .mode = msg::FingerMode::kLeaving, .incarnation = two});
    actuations->Write({.finger_id = 2, .step = k, .torque = {0.5, -0.5}, .incarnation = two});
    std::this_thread::sleep_for(5ms);
  }
  const auto end = Clock::now();
  ASSERT_TRUE(CommandedAfter(observer, 2, end, 1.0, 5s))
      << nodes.Logs();
  EXPECT_FALSE(observer.Finger(7).first_command.has_value()) << "finger 7 was commanded";
  EXPECT_EQ(observer.Finger(2).state.incarnation, two);
  ExpectNotDropped(nodes);
  const std::string world = nodes.Get("world").Log();
  std::printf("[ measure  ] injector %s: %d rounds; refused: world %lld, coordinator %lld\n",
              GetParam(), n, Rejected(world, "palm_world"), Rejected(world, "palm_coordinator"));
  EXPECT_GE(Rejected(world, "palm_world"), n) << world;
  EXPECT_GE(Rejected(world, "palm_coordinator"), n) << world;
}

INSTANTIATE_TEST_SUITE_P(Vendors, ForeignPartition, ::testing::Values("fastdds", "cyclone"),
                         [](const auto& p) { return std::string(p.param); });

// A claim of finger 1 with the earliest start there is (incarnation 1), made while finger 1 is in
// its first second: the running finger keeps its id and runs on.
TEST_F(Membership, AnEarlierClaimDoesNotEvictARunningFinger) {
  Injector injector(domain_, "cyclone");
  auto descriptors = injector.In<msg::FingerDescriptor>(1, topics::kFingerDescriptor,
                                                        topics::kDescriptorProfile);
  auto states = injector.In<msg::FingerState>(1, topics::kFingerState, topics::kCycleReliable);
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 12.0, 4);
  // As soon as finger 1 is in the hand's set (commanded): within the 3 s in which an earlier
  // start used to win.
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto f = observer.Finger(1);
        return f.state.incarnation != 0 && f.first_command.has_value();
      },
      20s))
      << nodes.Logs();
  const auto in_set = Clock::now();
  const std::uint64_t real = observer.Finger(1).state.incarnation;
  for (int i = 0; i < 100; ++i) {  // 0.5 s
    if (i % 20 == 0) descriptors->Write(DescriptorLike(1, 1, 1));
    states->Write({.finger_id = 1, .step = observer.Object().step, .incarnation = 1});
    std::this_thread::sleep_for(5ms);
  }
  const auto end = Clock::now();
  std::printf("[ measure  ] the earlier claim came %.3f s after finger 1 was first commanded\n",
              Seconds(in_set - *observer.Finger(1).first_command));
  ASSERT_TRUE(CommandedAfter(observer, 1, end, 3.0, 10s))
      << nodes.Logs();
  EXPECT_TRUE(nodes.Get("finger1").Running()) << nodes.Get("finger1").Log();
  EXPECT_EQ(observer.Finger(1).state.incarnation, real);
  ExpectNotDropped(nodes);
}

// Finger 1 frozen (SIGSTOP) past its lease; a replacement --id 1 started and admitted; then the
// original resumed: the replacement keeps the id (the hand's commands name it) and the original
// gives the id up and exits with status 1.
TEST_F(Membership, AReplacementKeepsItsIdAgainstTheStaleOriginal) {
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 24.0, 4);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  const std::uint64_t original = observer.Finger(1).state.incarnation;
  Process& first = nodes.Get("finger1");
  first.Signal(SIGSTOP);
  // Out of the set at its lease: no command of finger 1 for 0.5 s.
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto c = observer.Finger(1).last_command;
        return c.has_value() && Seconds(Clock::now() - *c) > 0.5;
      },
      10s))
      << nodes.Logs();
  const auto started = Clock::now();
  Process& replacement = nodes.StartFinger(1, "fastdds", {}, "finger1_replacement");
  std::uint64_t replaced = 0;
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto f = observer.Finger(1);
        replaced = f.state.incarnation;
        return replaced != original && replaced != 0 && f.last_command &&
               *f.last_command > started + 300ms;
      },
      10s))
      << nodes.Logs();
  first.Signal(SIGCONT);
  const auto code = first.WaitFor(10s);
  ASSERT_TRUE(code.has_value()) << "the stale original still runs\n" << first.Log();
  EXPECT_EQ(*code, 1) << first.Log();
  EXPECT_TRUE(Has(first.Log(), "error: finger 1 is held by incarnation " + Hex(replaced)))
      << first.Log();
  const auto gone = Clock::now();
  ASSERT_TRUE(CommandedAfter(observer, 1, gone, 1.0, 5s))
      << nodes.Logs();
  EXPECT_TRUE(replacement.Running()) << replacement.Log();
  EXPECT_EQ(observer.Finger(1).state.incarnation, replaced);
  ExpectNotDropped(nodes);
}

// A phantom finger 5 admitted from its own partition answers steps 500 behind the world's: after a
// few steps the world no longer waits for it (it leaves the wait set, counted in the world's
// summary, once: it never answers a current step).
TEST_F(Membership, APhantomAnsweringOtherStepsLeavesTheWaitSet) {
  Injector injector(domain_, "cyclone");
  auto descriptors = injector.In<msg::FingerDescriptor>(5, topics::kFingerDescriptor,
                                                        topics::kDescriptorProfile);
  auto actuations =
      injector.In<msg::FingerActuation>(5, topics::kFingerActuation, topics::kCycleReliable);
  auto states = injector.In<msg::FingerState>(5, topics::kFingerState, topics::kCycleReliable);
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 14.0, 4);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  ASSERT_TRUE(WaitUntil([&] { return actuations->matched() >= 1; }, 5s));
  const msg::FingerDescriptor far = DescriptorAway(5, 55);
  const std::uint64_t before = observer.Object().step;
  const auto start = Clock::now();
  for (int i = 0; Clock::now() - start < 4s; ++i) {
    const std::uint64_t k = observer.Object().step;
    if (i % 100 == 0) descriptors->Write(far);
    const std::uint64_t wrong = k > 500 ? k - 500 : 0;
    actuations->Write({.finger_id = 5, .step = wrong, .torque = {0.0, 0.0}, .incarnation = 55});
    states->Write({.finger_id = 5, .step = wrong, .incarnation = 55});
    std::this_thread::sleep_for(5ms);
  }
  const double rate = static_cast<double>(observer.Object().step - before) /
                      Seconds(Clock::now() - start) / 200.0;
  ExpectNotDropped(nodes);
  const std::string summary = LastJsonLine(nodes.Get("world").Log());
  const std::regex exits_re("\"wait_set_exits\":([0-9]+)");
  const std::regex restarts_re("\"clock_restarts\":([0-9]+)");
  std::smatch m;
  const std::string world = nodes.Get("world").Log();
  ASSERT_TRUE(std::regex_search(world, m, exits_re)) << world;
  const long long exits = std::stoll(m[1]);
  long long restarts = -1;
  if (std::regex_search(world, m, restarts_re)) restarts = std::stoll(m[1]);
  std::printf("[ measure  ] phantom answering old steps: %.3f of the rate, %lld wait-set exits, "
              "%lld clock restarts in the run\n", rate, exits, restarts);
  EXPECT_GE(exits, 1) << world;
  EXPECT_LE(exits, 20) << "the phantom rejoined the wait set again and again\n" << world;
  // The rate is printed, not asserted: on this shared machine it is the machine's (the clock
  // restarts of the run name the real fingers, or none).
}

// Sixteen phantom fingers announce themselves (descriptors only, never an answer) while four real
// fingers run: the set fills. Finger 3 is killed and restarted: it is admitted again, a phantom
// making room, and commanded.
TEST_F(Membership, AFloodOfDescriptorsDoesNotLockOutARealFinger) {
  Injector injector(domain_, "cyclone");
  std::vector<std::unique_ptr<transport::Writer<msg::FingerDescriptor>>> flood;
  for (std::uint32_t id = 20; id < 36; ++id) {
    flood.push_back(injector.In<msg::FingerDescriptor>(id, topics::kFingerDescriptor,
                                                       topics::kDescriptorProfile));
  }
  NodeSet nodes(kHold, domain_, "realtime", dir_);
  Observer observer(domain_);
  StartHold(nodes, {0, 1, 2, 3}, 30.0, 4);
  ASSERT_TRUE(Held(observer, 2.0)) << nodes.Logs();
  auto announce = [&] {
    for (std::uint32_t i = 0; i < flood.size(); ++i) {
      flood[i]->Write(DescriptorAway(20 + i, 1000 + i));
    }
  };
  announce();
  std::this_thread::sleep_for(2s);  // the phantoms admitted more than the fencing time ago
  announce();
  nodes.Get("finger3").Signal(SIGKILL);
  ASSERT_TRUE(nodes.Get("finger3").WaitFor(5s).has_value());
  ASSERT_TRUE(WaitUntil(
      [&] {
        const auto c = observer.Finger(3).last_command;
        return c.has_value() && Seconds(Clock::now() - *c) > 0.5;
      },
      10s))
      << nodes.Logs();
  announce();  // the freed place is taken by a phantom
  std::this_thread::sleep_for(500ms);
  const auto restarted = Clock::now();
  nodes.StartFinger(3, "fastdds", {}, "finger3_again");
  const bool back = WaitUntil(
      [&] {
        const auto c = observer.Finger(3).last_command;
        return c.has_value() && *c > restarted + 200ms;
      },
      10s);
  EXPECT_TRUE(back) << nodes.Logs();
  std::printf("[ measure  ] flood: finger 3 commanded again %.3f s after its restart\n",
              Seconds(observer.Finger(3).last_command.value_or(restarted) - restarted));
  ExpectNotDropped(nodes);
}

}  // namespace
}  // namespace palm::testing
