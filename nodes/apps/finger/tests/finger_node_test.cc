// palm_finger's node class on the in-memory transport, in one process (no DDS): what it counts
// and what it answers, read from its end-of-run report (JSON) and from the streams it writes. The
// supervision's phases run on a fake clock with a MockPlant: no wall-clock bound in any verdict.

#include "palm/nodes/finger_node.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <map>
#include <mutex>
#include <thread>

#include "palm/common/time.h"
#include "palm/hand/scenario.h"
#include "palm/plant/plant.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"
#include "support/json.h"
#include "support/process.h"

namespace palm {
namespace {

using namespace std::chrono_literals;
using ::palm::testing::Json;
using ::palm::testing::WaitUntil;

const std::string kConfig =
    std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/exp1_grab_sine_angle.yaml";

// One finger node (finger 0) on its own thread, on a bus the test shares; its report goes to a
// file of the test's own, read once the node has ended.
class FingerUnderTest {
 public:
  /// `clock` non-null: the node runs in realtime with that clock (lockstep otherwise).
  explicit FingerUnderTest(std::unique_ptr<plant::Plant> plant = nullptr,
                           const core::MonotonicClock* clock = nullptr)
      : scenario_(hand::LoadScenario(kConfig)),
        bus_(transport::MakeInMemoryBus()),
        report_(::palm::testing::MakeTempDir("palm_finger_node") + "/finger.json") {
    nodes::FingerOptions f;
    f.node.name = "palm_finger_0";
    f.node.config = kConfig;
    f.node.backend = transport::Backend::kInMemory;
    f.node.clock = clock != nullptr ? node::Clock::kRealtime : node::Clock::kLockstep;
    f.node.report = report_;
    f.id = 0;
    f.clock = clock;
    node_ = std::make_unique<nodes::FingerNode>(
        f, scenario_, std::move(plant), [this] { return stop_.load(); }, bus_);
    transport::ParticipantOptions po;
    po.backend = transport::Backend::kInMemory;
    po.bus = bus_;
    po.name = "test";
    peer_ = transport::Participant::Create(po);
    states_ = peer_->CreateReader<msg::FingerState>(
        topics::kFingerState, topics::kMonitorProfile,
        {.on_data =
             [this](const msg::FingerState& s, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               ++states_by_step_[s.step];
               last_state_of_[s.step] = s;
             }},
        {.partition = topics::kEveryFingerPartition});
    actuations_ = peer_->CreateReader<msg::FingerActuation>(
        topics::kFingerActuation, topics::kMonitorProfile,
        {.on_data =
             [this](const msg::FingerActuation& a, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               ++actuations_by_step_[a.step];
             }},
        {.partition = topics::kEveryFingerPartition});
    descriptors_ = peer_->CreateReader<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile,
        {.on_data = [this](const msg::FingerDescriptor&,
                           const transport::SampleInfo&) { announced_ = true; }},
        {.partition = topics::kEveryFingerPartition});
    thread_ = std::thread([this] { rc_ = node_->Run(); });
  }
  ~FingerUnderTest() { End(); }

  transport::Participant& peer() { return *peer_; }
  transport::InMemoryBus& bus() { return *bus_; }
  /// True once the finger announced itself (its id claimed, its plant active next).
  bool announced() const { return announced_; }
  int states_of(std::uint64_t step) {
    std::lock_guard lock(mutex_);
    auto it = states_by_step_.find(step);
    return it == states_by_step_.end() ? 0 : it->second;
  }
  /// The newest state of `step` (of mode kIdle before one came).
  msg::FingerState state(std::uint64_t step) {
    std::lock_guard lock(mutex_);
    auto it = last_state_of_.find(step);
    return it == last_state_of_.end() ? msg::FingerState{} : it->second;
  }
  int actuations_of(std::uint64_t step) {
    std::lock_guard lock(mutex_);
    auto it = actuations_by_step_.find(step);
    return it == actuations_by_step_.end() ? 0 : it->second;
  }
  /// Stops the node, waits for it and reads its report.
  Json End() {
    if (node_) {
      stop_ = true;
      thread_.join();
      node_.reset();  // the runtime writes the report as it ends
    }
    return Json::ReadFile(report_);
  }
  int rc() const { return rc_; }

 private:
  hand::Scenario scenario_;
  std::shared_ptr<transport::InMemoryBus> bus_;
  std::string report_;
  std::atomic<bool> stop_{false};
  std::unique_ptr<nodes::FingerNode> node_;
  std::unique_ptr<transport::Participant> peer_;
  std::mutex mutex_;
  std::map<std::uint64_t, int> states_by_step_, actuations_by_step_;
  std::map<std::uint64_t, msg::FingerState> last_state_of_;
  std::atomic<bool> announced_{false};
  std::unique_ptr<transport::Reader<msg::FingerState>> states_;
  std::unique_ptr<transport::Reader<msg::FingerActuation>> actuations_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptors_;
  std::thread thread_;
  int rc_ = -1;
};

msg::JointState Joints(std::uint64_t step) {
  msg::JointState js;
  js.finger_id = 0;
  js.step = step;
  js.position = {0.6, 2.4};
  js.endpoint = {0.05, 0.1};
  return js;
}

// Defect: the simulated plant's joint-state filter handled the sample itself and dropped it, so
// the runtime's range check never ran on joint states. Failed before the fix: 0 refused, and the
// finger answered the joint state of 1e300 rad.
TEST(FingerNode, AJointStateOutOfItsPhysicalRangeIsRefusedCountedAndNotAnswered) {
  FingerUnderTest f;
  auto joints = f.peer().CreateWriter<msg::JointState>(
      topics::kJointState, topics::kCycleReliable, {}, {.partition = topics::FingerPartition(0)});
  ASSERT_TRUE(WaitUntil([&] { return joints->matched() >= 1; }, 10s)) << "the finger's reader";
  msg::JointState absurd = Joints(1);
  absurd.position = {1e300, 0.0};  // finite, 1e297 times the bound
  ASSERT_TRUE(joints->Write(absurd));
  ASSERT_TRUE(joints->Write(Joints(2)));
  ASSERT_TRUE(WaitUntil([&] { return f.states_of(2) >= 1; }, 10s)) << "the answer to step 2";
  const Json report = f.End();
  EXPECT_EQ(f.rc(), 0);
  EXPECT_EQ(f.states_of(1), 0) << "step 1 was answered";
  EXPECT_EQ(report["rejected"].AsCount(), 1u);
  EXPECT_EQ(report["rejected_total"].AsCount(), 1u);
  EXPECT_EQ(report["refused_by"].size(), 1u);
  EXPECT_EQ(report["refused_by"][topics::kJointState]["out_of_range"].AsCount(), 1u);
  EXPECT_EQ(report["write_failures"].AsCount(), 0u);
}

// Defect: failed DDS writes vanished (Write's result unread). Now each is counted in the node's
// write_failures (NodeDiagnostics and the report); before the fix no count existed.
TEST(FingerNode, FailedStateWritesAreCountedAsWriteFailuresNotAsRefusals) {
  FingerUnderTest f;
  auto joints = f.peer().CreateWriter<msg::JointState>(
      topics::kJointState, topics::kCycleReliable, {}, {.partition = topics::FingerPartition(0)});
  auto commands = f.peer().CreateWriter<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {},
      {.ownership_strength = 1, .partition = topics::FingerPartition(0)});
  ASSERT_TRUE(WaitUntil([&] { return joints->matched() >= 1 && commands->matched() >= 1; }, 10s));
  ASSERT_TRUE(joints->Write(Joints(1)));
  ASSERT_TRUE(WaitUntil([&] { return f.states_of(1) >= 1; }, 10s));
  transport::FailInMemoryWrites(f.bus(), topics::kFingerState, 3);
  // Each step's joint state is answered by a state (the first three fail), its command (after
  // it, as the coordinator's follows the state) by an actuation; the next step is written once the
  // previous one is answered.
  for (std::uint64_t step = 2; step <= 5; ++step) {
    ASSERT_TRUE(joints->Write(Joints(step)));
    ASSERT_TRUE(commands->Write({.finger_id = 0, .step = step, .force = {0.0, -0.1}}));
    ASSERT_TRUE(WaitUntil([&] { return f.actuations_of(step) >= 1; }, 10s)) << "step " << step;
  }
  ASSERT_TRUE(WaitUntil([&] { return f.states_of(5) >= 1; }, 10s));
  for (std::uint64_t step = 2; step <= 4; ++step) EXPECT_EQ(f.states_of(step), 0) << step;
  const Json report = f.End();
  EXPECT_EQ(report["write_failures"].AsCount(), 3u);
  EXPECT_EQ(report["rejected_total"].AsCount(), 0u);
}

// Defect: the finger counted a plant's failed Write() as a refused sample (rejected). A plant in
// fault refuses every write: no input was refused, and each refused write is a failed write.
// Failed before the fix: 1 refusal per cycle; then no failed write counted.
TEST(FingerNode, APlantThatRefusesWritesCountsNoRefusedSample) {
  auto owned = std::make_unique<plant::MockPlant>(0);
  plant::MockPlant* mock = owned.get();
  FingerUnderTest f(std::move(owned));
  ASSERT_TRUE(WaitUntil([&] { return mock->active(); }, 10s)) << "the plant activated";
  mock->SetFault("servo 1: overheating");
  for (std::uint64_t step = 1; step <= 5; ++step) {
    mock->Deliver(step);
    ASSERT_TRUE(WaitUntil([&] { return f.states_of(step) >= 1; }, 10s)) << "step " << step;
  }
  EXPECT_EQ(mock->writes(), 0) << "a plant in fault took a write";
  const Json report = f.End();  // the node and its plant end here
  EXPECT_EQ(report["rejected_total"].AsCount(), 0u);
  // One refused write a step (safe: zero force), and the leave's zero torque.
  EXPECT_EQ(report["write_failures"].AsCount(), 6u);
}

// The plant's link times out on three writes: three failed writes, counted once each (not in
// rejected, not twice), and the finger goes on answering. Failed before the fix: 0 failed writes
// (a hardware plant's failed write was counted nowhere).
TEST(FingerNode, APlantWriteThatTimesOutIsCountedOnceAsAWriteFailure) {
  auto owned = std::make_unique<plant::MockPlant>(0);
  plant::MockPlant* mock = owned.get();
  mock->SetMirrorWrites(false);
  FingerUnderTest f(std::move(owned));
  auto commands = f.peer().CreateWriter<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {},
      {.ownership_strength = 1, .partition = topics::FingerPartition(0)});
  ASSERT_TRUE(WaitUntil([&] { return mock->active() && commands->matched() >= 1; }, 10s));
  mock->FailWrites(3);
  for (std::uint64_t step = 1; step <= 5; ++step) {
    mock->Deliver(step);
    ASSERT_TRUE(WaitUntil([&] { return f.states_of(step) >= 1; }, 10s)) << "step " << step;
    ASSERT_TRUE(commands->Write({.finger_id = 0, .step = step, .force = {0.0, -0.1}}));
    // Each step's command is acted on: the first three writes fail, the next two are taken.
    const int failing = step <= 3 ? 3 - static_cast<int>(step) : 0;
    const int taken = step <= 3 ? 0 : static_cast<int>(step) - 3;
    ASSERT_TRUE(WaitUntil(
        [&] { return mock->failing_writes() == failing && mock->writes() == taken; }, 10s))
        << "step " << step << ": " << mock->writes() << " writes taken";
  }
  const Json report = f.End();
  EXPECT_EQ(report["write_failures"].AsCount(), 3u);
  EXPECT_EQ(report["rejected_total"].AsCount(), 0u);
}

// The supervision's phases on a fake clock (realtime): commanded; no command for longer than the
// command timeout (half the deadline) -> HOLD; hold_time_s later -> RELEASE, the held force ramped
// down; a command back -> commanded again; a fault of the plant -> SAFE until it clears. Each
// phase is read from the finger's state of the next step (a state reports the mode of the
// previous step's actuation; SAFE at once).
TEST(FingerNode, ItsPhasesFollowTheCommandsAndThePlantOnAFakeClock) {
  core::FakeClock clock;
  auto owned = std::make_unique<plant::MockPlant>(0);
  plant::MockPlant* mock = owned.get();
  mock->SetMirrorWrites(false);
  FingerUnderTest f(std::move(owned), &clock);
  auto commands = f.peer().CreateWriter<msg::FingerCommand>(
      topics::kFingerCommand, topics::kCycleReliableExclusive, {},
      {.ownership_strength = 1, .partition = topics::FingerPartition(0)});
  ASSERT_TRUE(WaitUntil([&] { return mock->active() && commands->matched() >= 1; }, 10s));
  std::uint64_t step = 0;
  // One step: its joint state, answered by a state; a command (when `command`) after it, as the
  // coordinator's follows the state, acted on; `writes` the plant's writes it makes (a finger that
  // holds or releases acts on the joint state itself, and again on a command that comes back).
  auto Step = [&](bool command, int writes_made = 1) {
    ++step;
    const int writes = mock->writes() + writes_made;
    mock->Deliver(step);
    EXPECT_TRUE(WaitUntil([&] { return f.states_of(step) >= 1; }, 10s)) << "step " << step;
    if (command) {
      EXPECT_TRUE(commands->Write(
          {.finger_id = 0, .step = step, .mode = msg::FingerMode::kContact, .force = {0.0, -0.5}}));
    }
    EXPECT_TRUE(WaitUntil([&] { return mock->writes() == writes; }, 10s)) << "step " << step;
    return f.state(step);
  };
  Step(true);
  EXPECT_EQ(Step(true).mode, msg::FingerMode::kContact) << "commanded";
  // Silence past the command timeout (realtime's deadline is a few periods; 0.2 s is past it).
  clock.AdvanceSeconds(0.2);
  Step(false);
  EXPECT_EQ(Step(false).mode, msg::FingerMode::kHold) << "commands lost";
  // hold_time_s (2 s) after the loss, half-way through the release (1 s).
  clock.AdvanceSeconds(2.5);
  Step(false);
  EXPECT_EQ(Step(false).mode, msg::FingerMode::kRelease) << "held past its hold time";
  // Commands back: acted on again.
  Step(true, 2);
  EXPECT_EQ(Step(true).mode, msg::FingerMode::kContact) << "commands back";
  // A fault of its own plant: SAFE in the state of the same step (writes refused, counted).
  mock->SetFault("servo 1: overheating");
  ++step;
  mock->Deliver(step);
  ASSERT_TRUE(WaitUntil([&] { return f.states_of(step) >= 1; }, 10s));
  EXPECT_EQ(f.state(step).mode, msg::FingerMode::kSafe) << "plant fault";
  mock->SetFault("");
  Step(true);
  EXPECT_EQ(Step(true).mode, msg::FingerMode::kContact) << "plant healthy, commanded";
  const Json report = f.End();
  EXPECT_EQ(f.rc(), 0);
  EXPECT_EQ(report["rejected_total"].AsCount(), 0u);
  EXPECT_EQ(report["write_failures"].AsCount(), 1u) << "the write refused by the plant in fault";
}

}  // namespace
}  // namespace palm
