// The whole node set in one process on the in-memory transport: the real node classes (world,
// planner, coordinator, three fingers), each on its own thread, in lockstep. The run equals the
// in-process reference (HandLoop) bit for bit: the node runtime, the policies and the wiring add
// nothing to the physics and the control.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <thread>

#include "integration/node_set.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/hand_loop.h"
#include "palm/nodes/coordinator_node.h"
#include "palm/nodes/finger_node.h"
#include "palm/nodes/planner_node.h"
#include "palm/nodes/world_node.h"
#include "palm/runtime/standby.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"
#include "support/json.h"
#include "support/process.h"

namespace palm {
namespace {

const std::string kScenarios = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/";

node::NodeOptions InMemory(const std::string& name, const std::string& config) {
  node::NodeOptions o;
  o.name = name;
  o.config = config;
  o.backend = transport::Backend::kInMemory;
  o.clock = node::Clock::kLockstep;
  return o;
}

// `hostile`: a participant on the bus writes absurd but finite samples (forces, torques, poses of
// 1e300) on every stream each time the object state comes: every node refuses and counts them
// and the trajectory stays equal to the clean run.
void RunNodeSetAndCompare(bool hostile) {
  const std::string dir = ::palm::testing::MakeTempDir("palm_inprocess");
  const std::string config = kScenarios + "exp1_grab_sine_angle.yaml";
  const hand::Scenario scenario = hand::LoadScenario(config);
  {
    std::ofstream csv(dir + "/inprocess.csv");
    hand::HandLoop loop(scenario, &csv);
    loop.Run();
  }

  auto bus = transport::MakeInMemoryBus();
  std::atomic<bool> stop{false};
  auto stopping = [&] { return stop.load(); };
  nodes::PlannerNode planner(InMemory("palm_planner", config), scenario, stopping, bus);
  nodes::CoordinatorNode coordinator(InMemory("palm_coordinator", config), scenario, stopping, bus);
  std::vector<std::unique_ptr<nodes::FingerNode>> fingers;
  for (std::uint32_t id = 0; id < 3; ++id) {
    nodes::FingerOptions f;
    f.node = InMemory("palm_finger_" + std::to_string(id), config);
    f.id = id;
    fingers.push_back(std::make_unique<nodes::FingerNode>(f, scenario, nullptr, stopping, bus));
  }
  nodes::WorldOptions w;
  w.node = InMemory("palm_world", config);
  w.record = dir + "/world.csv";
  w.start_timeout_s = 30;
  nodes::WorldNode world(w, scenario, stopping, bus);

  // The injector and an observer of every node's last health report.
  transport::ParticipantOptions po;
  po.backend = transport::Backend::kInMemory;
  po.bus = bus;
  po.name = "injector";
  auto injector = transport::Participant::Create(po);
  auto actuation = injector->CreateWriter<msg::FingerActuation>(
      topics::kFingerActuation, topics::kCycleReliable, {},
      {.partition = topics::FingerPartition(1)});  // finger 1's stream, in its partition
  // The command and wrench streams have EXCLUSIVE ownership: an injected sample reaches the
  // nodes' listeners only from a writer stronger than the node's, which then owns the instance;
  // each injection writes from a writer of its own, gone at once, so the node's next sample owns
  // the instance again.
  auto inject = [&](auto sample, const char* topic) {
    transport::EndpointOptions eo{.ownership_strength = 1000};
    if constexpr (requires { sample.finger_id; }) {
      if (topics::IsPerFingerTopic(topic)) eo.partition = topics::FingerPartition(sample.finger_id);
    }
    auto writer =
        injector->CreateWriter<decltype(sample)>(topic, topics::kCycleReliableExclusive, {}, eo);
    EXPECT_TRUE(writer->Write(sample));
  };
  std::mutex reports_mutex;
  std::map<std::string, std::uint64_t> rejected;
  auto reports = injector->CreateReader<msg::NodeDiagnostics>(
      topics::kDiagnostics, topics::kDiagnosticsProfile,
      {.on_data = [&](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
        std::lock_guard lock(reports_mutex);
        rejected[d.node] = d.rejected_samples;
      }});
  std::atomic<int> injected{0};
  // A step's object state comes again when the world resends it: inject once per step.
  std::atomic<std::uint64_t> last_injected{0};
  auto object = injector->CreateReader<msg::ObjectState>(
      topics::kObjectState, topics::kMonitorProfile,
      {.on_data = [&](const msg::ObjectState& o, const transport::SampleInfo&) {
        if (!hostile || o.step < 20 || o.step > 40 || o.step % 4 != 0) return;
        if (last_injected.exchange(o.step) == o.step) return;
        inject(msg::FingerCommand{.finger_id = 0, .step = o.step, .force = {1e300, 0.0}},
               topics::kFingerCommand);
        EXPECT_TRUE(actuation->Write({.finger_id = 1, .step = o.step, .torque = {0.1, -1e300}}));
        inject(msg::WrenchCommand{.step = o.step, .mz = 1e300}, topics::kWrench);
        ++injected;
      }});

  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  auto run = [&](auto& n) {
    threads.emplace_back([&] {
      try {
        if (n.Run() != 0) ++failures;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "node failed: %s\n", e.what());
        ++failures;
      }
    });
  };
  run(planner);
  run(coordinator);
  for (auto& f : fingers) run(*f);
  int world_rc = -1;
  try {
    world_rc = world.Run();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "world: " << e.what();
  }
  stop = true;
  for (auto& t : threads) t.join();
  ASSERT_EQ(world_rc, 0);
  EXPECT_EQ(failures.load(), 0);

  if (!hostile) {
    std::lock_guard lock(reports_mutex);
    for (const auto& [name, count] : rejected) EXPECT_EQ(count, 0u) << name;
    EXPECT_EQ(rejected.size(), 6u) << "every node's last report";
  }
  const auto expected = ::palm::testing::ReadObjectTrajectory(dir + "/inprocess.csv");
  const auto actual = ::palm::testing::ReadObjectTrajectory(dir + "/world.csv");
  ASSERT_EQ(actual.size(), expected.size());
  ASSERT_GT(actual.size(), 100u);
  std::size_t differing = 0;
  for (std::size_t k = 0; k < expected.size(); ++k) {
    if (actual[k] != expected[k]) ++differing;  // exact: bit for bit
  }
  EXPECT_EQ(differing, 0u) << "steps whose object state differs from the in-process run";
  std::printf("[ measure  ] %zu steps, %zu differing\n", actual.size(), differing);
  if (hostile) {
    std::lock_guard lock(reports_mutex);
    const auto n = static_cast<std::uint64_t>(injected.load());
    // Steps 20, 24, .., 40: 6, and one more for each of those steps the world resent.
    EXPECT_GE(n, 6u);
    // Each injection is refused once by each node that reads its stream (the nodes' last
    // reports, published as they end): the finger its 1e300 N command; the world the command,
    // the actuation and the wrench (it records all three); the coordinator the wrench; nothing
    // else.
    EXPECT_EQ(rejected["palm_finger_0"], n) << "the 1e300 N command";
    EXPECT_EQ(rejected["palm_finger_1"], 0u);
    EXPECT_EQ(rejected["palm_world"], 3 * n) << "the command, the actuation and the wrench";
    EXPECT_EQ(rejected["palm_coordinator"], n) << "the 1e300 N m wrench";
    EXPECT_EQ(rejected["palm_planner"], 0u);
    std::printf(
        "[ measure  ] %d injections; refused: finger 0 %llu, world %llu, coordinator %llu\n",
        injected.load(), static_cast<unsigned long long>(rejected["palm_finger_0"]),
        static_cast<unsigned long long>(rejected["palm_world"]),
        static_cast<unsigned long long>(rejected["palm_coordinator"]));
  }
}

TEST(InProcessNodeSet, LockstepOnTheInMemoryTransportEqualsTheInProcessRunBitForBit) {
  RunNodeSetAndCompare(/*hostile=*/false);
}

TEST(InProcessNodeSet, AbsurdButFiniteSamplesAreRefusedCountedAndChangeNothing) {
  RunNodeSetAndCompare(/*hostile=*/true);
}

// A participant on the bus for the tests below: readers of the diagnostics (every node's last
// report kept) and writers as a test needs them.
struct Peer {
  explicit Peer(std::shared_ptr<transport::InMemoryBus> bus) {
    transport::ParticipantOptions po;
    po.backend = transport::Backend::kInMemory;
    po.bus = std::move(bus);
    po.name = "peer";
    participant = transport::Participant::Create(po);
    reports = participant->CreateReader<msg::NodeDiagnostics>(
        topics::kDiagnostics, topics::kDiagnosticsProfile,
        {.on_data = [this](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
          std::lock_guard lock(mutex);
          last[d.node] = d;
        }});
  }
  std::optional<msg::NodeDiagnostics> Last(const std::string& node) {
    std::lock_guard lock(mutex);
    auto it = last.find(node);
    if (it == last.end()) return std::nullopt;
    return it->second;
  }
  std::unique_ptr<transport::Participant> participant;
  std::mutex mutex;
  std::map<std::string, msg::NodeDiagnostics> last;
  std::unique_ptr<transport::Reader<msg::NodeDiagnostics>> reports;
};

// Defect: a refusal of the coordinator's stage was counted twice, by the stage (stage_rejected)
// and by the node (rejected), and rejected_samples sums both. Seventeen valid descriptors: the
// stage takes sixteen fingers and refuses the seventeenth. Failed before the fix: 2 refusals.
TEST(InProcessNodeSet, ARefusalOfTheCoordinatorsStageIsCountedOnce) {
  const std::string config = kScenarios + "hold_4f.yaml";
  const hand::Scenario scenario = hand::LoadScenario(config);
  auto bus = transport::MakeInMemoryBus();
  std::atomic<bool> stop{false};
  node::NodeOptions o = InMemory("palm_coordinator", config);
  o.clock = node::Clock::kRealtime;  // a cycle waits half a period for missing states
  auto coordinator = std::make_unique<nodes::CoordinatorNode>(
      o, scenario, [&] { return stop.load(); }, bus);
  std::thread thread([&] { coordinator->Run(); });
  Peer peer(bus);
  std::vector<std::unique_ptr<transport::Writer<msg::FingerDescriptor>>> descriptors;
  for (std::uint32_t id = 0; id < 17; ++id) {
    hand::FingerSpec spec = scenario.fingers[id % scenario.fingers.size()];
    spec.id = id;
    msg::FingerDescriptor d = hand::MakeDescriptor(spec);
    d.incarnation = 100 + id;
    descriptors.push_back(peer.participant->CreateWriter<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile, {},
        {.partition = topics::FingerPartition(id)}));
    ASSERT_TRUE(descriptors.back()->Write(d));
  }
  // A wrench and an object state of step 1: the coordinator runs a cycle over its fingers.
  auto wrench = peer.participant->CreateWriter<msg::WrenchCommand>(
      topics::kWrench, topics::kCycleReliableExclusive, {}, {.ownership_strength = 1});
  auto object = peer.participant->CreateWriter<msg::ObjectState>(topics::kObjectState,
                                                                 topics::kCycleReliable);
  msg::ObjectState state;
  state.step = 1;
  state.y = 0.1;
  ASSERT_TRUE(object->Write(state));
  ASSERT_TRUE(wrench->Write({.step = 1}));
  EXPECT_TRUE(::palm::testing::WaitUntil(
      [&] {
        const auto d = peer.Last("palm_coordinator");
        return d && d->cycles >= 1;
      },
      std::chrono::seconds(20)))
      << "the coordinator's cycle";
  stop = true;
  thread.join();
  coordinator.reset();
  const auto d = peer.Last("palm_coordinator");  // its last report, as it stopped
  ASSERT_TRUE(d);
  EXPECT_EQ(d->rejected_samples, 1u) << "the seventeenth finger";
  EXPECT_EQ(d->write_failures, 0u);
}

// Defect: the world's start gate counted matched readers of the object state ("planner and
// coordinator"), so two other readers (a recorder and a viewer, started first by the launcher)
// opened it. Now it waits for the roles. Failed before the fix: the world started (exit status 0,
// object states published) with neither planner nor coordinator.
TEST(InProcessNodeSet, TheWorldDoesNotStartOnReadersThatAreNeitherPlannerNorCoordinator) {
  const std::string config = kScenarios + "exp1_grab_sine_angle.yaml";
  const hand::Scenario scenario = hand::LoadScenario(config);
  auto bus = transport::MakeInMemoryBus();
  Peer peer(bus);
  std::atomic<int> objects{0};
  std::vector<std::unique_ptr<transport::Reader<msg::ObjectState>>> readers;
  for (int i = 0; i < 2; ++i) {  // as palm_record and palm_foxglove read it
    readers.push_back(peer.participant->CreateReader<msg::ObjectState>(
        topics::kObjectState, topics::kMonitorProfile,
        {.on_data = [&](const msg::ObjectState&, const transport::SampleInfo&) { ++objects; }}));
  }
  nodes::WorldOptions w;
  w.node = InMemory("palm_world", config);
  w.steps = 5;
  w.wait_fingers = 0;
  w.start_timeout_s = 1.0;
  nodes::WorldNode world(
      w, scenario, [] { return false; }, bus);
  ::testing::internal::CaptureStdout();
  const int rc = world.Run();
  const std::string out = ::testing::internal::GetCapturedStdout();
  EXPECT_EQ(rc, 1) << "the world started";
  EXPECT_EQ(objects.load(), 0) << "object states published";
  const auto start =
      ::palm::testing::Json::LastObjectWith(out, "palm_world_start")["palm_world_start"];
  EXPECT_TRUE(start["timed_out"].AsBool());
}

// ---- hot standby in one process ---------------------------------------------------------------

double Norm(const msg::Vec2& a, const msg::Vec2& b) {
  return std::hypot(a[0] - b[0], a[1] - b[1]);
}

// Two coordinator replicas (strengths 2 and 1) under the realtime clock on the in-memory bus,
// with the planner, four fingers and the world (hold_4f). At 2 s the owner (2) stops: its writer
// stays but writes no more, and the fingers' readers pass each command instance to the standby
// once the owner's last sample is older than their deadline. At 3 s a new replica of strength 2
// starts: cold, it writes only after its warm-up, then takes its rank back. Measured: the gap in
// each finger's commands at each change and the jump of the commanded force across it. Bounds:
// the standby's commands come within two deadlines; across a change the force moves by no more
// than the owner's own largest change over an interval as long as the gap (what the state's
// motion explains) plus 0.5 N; a returning replica computes from the same inputs as the one it
// replaces, so the change back is a small fraction of that. The object is held.
TEST(InProcessNodeSet, AStandbyCoordinatorTakesOverWithoutAJumpAndAReturningOneOnlyOnceWarm) {
  const std::string config = kScenarios + "hold_4f.yaml";
  const hand::Scenario scenario = hand::LoadScenario(config);
  auto realtime = [&](const std::string& name, int replica = -1) {
    node::NodeOptions o = InMemory(name, config);
    o.clock = node::Clock::kRealtime;
    o.replica = replica;
    return o;
  };
  auto bus = transport::MakeInMemoryBus();
  std::atomic<bool> stop{false}, stop_owner{false}, stop_returned{false};
  auto stopping = [&] { return stop.load(); };
  nodes::PlannerNode planner(realtime("palm_planner"), scenario, stopping, bus);
  auto owner = std::make_unique<nodes::CoordinatorNode>(
      realtime("palm_coordinator_r2", 2), scenario, [&] { return stop || stop_owner; }, bus);
  nodes::CoordinatorNode standby(realtime("palm_coordinator_r1", 1), scenario, stopping, bus);
  std::vector<std::unique_ptr<nodes::FingerNode>> fingers;
  for (std::uint32_t id = 0; id < 4; ++id) {
    nodes::FingerOptions f;
    f.node = realtime("palm_finger_" + std::to_string(id));
    f.id = id;
    fingers.push_back(std::make_unique<nodes::FingerNode>(f, scenario, nullptr, stopping, bus));
  }
  nodes::WorldOptions w;
  w.node = realtime("palm_world");
  w.steps = 5 * 200;
  w.wait_fingers = 4;
  w.start_timeout_s = 30;
  nodes::WorldNode world(w, scenario, stopping, bus);

  // What the fingers see: the command stream with their QoS (EXCLUSIVE, their deadline).
  transport::ParticipantOptions po;
  po.backend = transport::Backend::kInMemory;
  po.bus = bus;
  po.name = "observer";
  auto observer = transport::Participant::Create(po);
  using Clock = std::chrono::steady_clock;
  struct Seen {
    Clock::time_point at;
    msg::FingerCommand command;
  };
  std::mutex mutex;
  std::map<std::uint32_t, std::vector<Seen>> seen;
  std::atomic<std::uint64_t> step{0};
  const double deadline = node::DeadlineFor(realtime("x"), scenario.time_step);
  auto commands = observer->CreateReader<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive,
      {.on_data =
           [&](const msg::FingerCommand& c, const transport::SampleInfo&) {
             std::lock_guard lock(mutex);
             seen[c.finger_id].push_back({Clock::now(), c});
           }},
      {.deadline_s = deadline, .partition = topics::kEveryFingerPartition});
  auto objects = observer->CreateReader<msg::ObjectState>(
      topics::kObjectState, topics::kMonitorProfile,
      {.on_data = [&](const msg::ObjectState& o, const transport::SampleInfo&) { step = o.step; }});

  std::vector<std::thread> threads;
  std::atomic<int> failures{0};
  auto run = [&](auto& n) {
    threads.emplace_back([&] {
      try {
        if (n.Run() != 0) ++failures;
      } catch (const std::exception& e) {
        std::fprintf(stderr, "node failed: %s\n", e.what());
        ++failures;
      }
    });
  };
  run(planner);
  run(*owner);
  run(standby);
  for (auto& f : fingers) run(*f);
  std::unique_ptr<nodes::CoordinatorNode> returned;
  Clock::time_point stopped_at, returned_at;
  std::thread script([&] {
    // At 2 s the owner stops; at 3 s a replica of its strength starts again.
    if (!::palm::testing::WaitUntil([&] { return step >= 400 || stop; }, std::chrono::seconds(60)))
      return;
    stopped_at = Clock::now();
    stop_owner = true;
    if (!::palm::testing::WaitUntil([&] { return step >= 600 || stop; }, std::chrono::seconds(30)))
      return;
    returned_at = Clock::now();
    returned = std::make_unique<nodes::CoordinatorNode>(
        realtime("palm_coordinator_r2", 2), scenario, [&] { return stop || stop_returned; }, bus);
    try {
      returned->Run();
    } catch (const std::exception& e) {
      std::fprintf(stderr, "returned replica failed: %s\n", e.what());
      ++failures;
    }
  });
  ::testing::internal::CaptureStdout();
  int world_rc = -1;
  try {
    world_rc = world.Run();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "world: " << e.what();
  }
  const std::string out = ::testing::internal::GetCapturedStdout();
  stop = true;
  for (auto& t : threads) t.join();
  script.join();
  ASSERT_EQ(world_rc, 0);
  EXPECT_EQ(failures.load(), 0);
  EXPECT_NE(out.find("\"dropped\":false"), std::string::npos) << out;

  std::lock_guard lock(mutex);
  ASSERT_EQ(seen.size(), 4u);
  for (auto& [id, log] : seen) {
    // The owner's largest force change over an interval of `gap` while it owned, before the stop
    // and after the grasp (1 s).
    auto largest_change = [&](double gap) {
      double worst = 0.0;
      for (std::size_t i = 0; i < log.size(); ++i) {
        if (log[i].command.replica != 2 || log[i].at >= stopped_at ||
            log[i].at < stopped_at - std::chrono::seconds(1)) {
          continue;
        }
        for (std::size_t j = i + 1;
             j < log.size() && log[j].command.replica == 2 && log[j].at < stopped_at; ++j) {
          if (std::chrono::duration<double>(log[j].at - log[i].at).count() > gap) break;
          worst = std::max(worst, Norm(log[j].command.force, log[i].command.force));
        }
      }
      return worst;
    };
    std::vector<std::size_t> changes;
    for (std::size_t i = 1; i < log.size(); ++i) {
      if (log[i].command.replica != log[i - 1].command.replica) changes.push_back(i);
    }
    // 2 (from the start: the standby is weaker), then 1 after the stop, then 2 again.
    ASSERT_GE(changes.size(), 2u) << "finger " << id;
    const std::size_t to_standby = changes[changes.size() - 2], back = changes.back();
    ASSERT_EQ(log[to_standby].command.replica, 1u) << "finger " << id;
    ASSERT_EQ(log[back].command.replica, 2u) << "finger " << id;
    const double gap =
        std::chrono::duration<double>(log[to_standby].at - log[to_standby - 1].at).count();
    const double jump = Norm(log[to_standby].command.force, log[to_standby - 1].command.force);
    const double explained = largest_change(gap);
    const double back_gap = std::chrono::duration<double>(log[back].at - log[back - 1].at).count();
    const double back_jump = Norm(log[back].command.force, log[back - 1].command.force);
    const double warm = std::chrono::duration<double>(log[back].at - returned_at).count();
    std::printf(
        "[ measure  ] finger %u: owner stopped -> standby after %.1f ms, force jump %.3f N "
        "(owner's largest change over %.1f ms: %.3f N); replica 2 back %.1f ms after its "
        "start, gap %.1f ms, jump %.4f N\n",
        id, gap * 1e3, jump, gap * 1e3, explained, warm * 1e3, back_gap * 1e3, back_jump);
    EXPECT_LT(gap, 2 * deadline) << "finger " << id;
    EXPECT_LE(jump, explained + 0.5) << "finger " << id;
    EXPECT_LE(back_jump, 0.25 * (explained + 0.5)) << "finger " << id;
    // The returning replica wrote nothing during its warm-up.
    EXPECT_GE(warm, node::Standby::kWarmCycles * scenario.time_step * 0.9) << "finger " << id;
    EXPECT_LT(back_gap, deadline) << "finger " << id;
  }
}

}  // namespace
}  // namespace palm
