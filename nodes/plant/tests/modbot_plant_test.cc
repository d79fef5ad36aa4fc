// ModBotPlant against palm_modbot_emulator over a pty (a separate process, ended by PID): the
// descriptor from the board's identify answer, joint states with the linkage's endpoint, and
// health through a board fault and an unplug/replug.

#include "palm/plant/modbot_plant.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <mutex>
#include <thread>
#include <vector>

#include "emulator_fixture.h"

namespace palm::plant {
namespace {

using bridge::modbot::testing::EmulatorProcess;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

struct Recorder {
  std::mutex mutex;
  std::vector<msg::JointState> states;
  std::vector<Health> health;
  Callbacks callbacks() {
    return {[this](const msg::JointState& s) {
              std::lock_guard lock(mutex);
              states.push_back(s);
            },
            [this](const Health& h) {
              std::lock_guard lock(mutex);
              health.push_back(h);
            }};
  }
  std::size_t count() {
    std::lock_guard lock(mutex);
    return states.size();
  }
  std::size_t health_changes() {
    std::lock_guard lock(mutex);
    return health.size();
  }
  std::optional<Health> last_health() {
    std::lock_guard lock(mutex);
    if (health.empty()) return std::nullopt;
    return health.back();
  }
};

ModBotPlantConfig ConfigFor(const std::string& port) {
  ModBotPlantConfig c;
  c.port = port;
  c.baud = 1000000;
  c.silent_after = milliseconds(20);
  c.reopen_interval = milliseconds(5);
  c.watchdog = milliseconds(200);  // longer than this shared machine's stalls of the test
  c.stream_rate_hz = 0;            // answer mode: the test's writes clock the cycle
  return c;
}

// Writes torques at 1 kHz (steps from `step`) until `until()` or `timeout`.
template <class Until>
bool WriteUntil(ModBotPlant& plant, std::uint64_t* step, Until until, milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  auto next = Clock::now();
  while (Clock::now() < end) {
    if (until()) return true;
    msg::FingerActuation a;
    a.finger_id = 3;
    a.step = (*step)++;
    a.torque = {0.05, -0.05};
    plant.Write(a);
    next += milliseconds(1);
    std::this_thread::sleep_until(next);
  }
  return until();
}

TEST(ModBotPlant, DescriptorFromTheBoardAndJointStatesWithEndpoint) {
  auto emu = EmulatorProcess::Start(
      {"--baud", "1000000", "--l1", "0.055", "--l3", "0.055", "--torque-max", "0.9"});
  Recorder rec;  // outlives the plant, whose thread calls it
  ModBotPlant plant(3, ConfigFor(emu.link));
  msg::FingerDescriptor d;
  d.kind = msg::FingerKind::kSimulated;
  d.link_lengths = {1, 1, 1, 1, 1};
  ASSERT_EQ(plant.Configure(&d), Status::kOk) << plant.health().why;
  EXPECT_EQ(d.finger_id, 3u);
  EXPECT_EQ(d.kind, msg::FingerKind::kModBot);
  EXPECT_NEAR(d.link_lengths[0], 0.055, 1e-7);
  EXPECT_NEAR(d.link_lengths[1], 0.07, 1e-7);
  EXPECT_NEAR(d.link_lengths[2], 0.055, 1e-7);
  EXPECT_NEAR(d.link_lengths[3], 0.07, 1e-7);
  EXPECT_EQ(d.link_lengths[4], 0.0);
  EXPECT_NEAR(d.effector_offset[0], 0.03, 1e-7);
  EXPECT_NEAR(d.joint_min[0], M_PI / 3, 1e-6);
  EXPECT_NEAR(d.joint_max[1], 5 * M_PI / 18, 1e-6);
  EXPECT_NEAR(d.torque_max[0], 0.9, 1e-6);
  EXPECT_EQ(d.assembly_branch, 1);
  EXPECT_EQ(plant.kind(), msg::FingerKind::kModBot);

  msg::FingerActuation a;
  EXPECT_EQ(plant.Write(a), Status::kNotActive);
  ASSERT_EQ(plant.Activate(rec.callbacks()), Status::kOk);
  std::uint64_t step = (1ull << 32) + 10;  // beyond 32 bits: the plant restores the full step
  ASSERT_TRUE(WriteUntil(
      plant, &step, [&] { return rec.count() >= 300; }, milliseconds(3000)));
  EXPECT_TRUE(plant.health().ok) << plant.health().why;
  a.torque = {NAN, 0.0};
  EXPECT_EQ(plant.Write(a), Status::kRefused);

  sim::LinkageParams p;
  p.l1 = p.l3 = 0.055;
  const sim::Linkage linkage(p);
  std::lock_guard lock(rec.mutex);
  for (std::size_t i = 0; i < rec.states.size(); ++i) {
    const msg::JointState& s = rec.states[i];
    EXPECT_EQ(s.finger_id, 3u);
    EXPECT_EQ(s.step, (1ull << 32) + 10 + i);  // every command answered, in order
    EXPECT_FLOAT_EQ(s.torque[0], 0.05f);
    sim::LinkagePose pose;
    ASSERT_TRUE(linkage.ForwardKinematics({s.position[0], s.position[1]}, &pose));
    EXPECT_NEAR(s.endpoint[0], pose.endpoint.x(), 1e-9);
    EXPECT_NEAR(s.endpoint[1], pose.endpoint.y(), 1e-9);
  }
  ASSERT_FALSE(rec.health.empty());
  EXPECT_TRUE(rec.health.back().ok);
  EXPECT_EQ(emu.process.Stop(), 0);
}

// palm_finger's mode: the board streams its state at the control rate, and each streamed state is a
// step of its own, whatever the commands do (here twice as many as states): the finger's cycle is
// the board's stream, not the round trip of its own commands.
TEST(ModBotPlant, StreamedStatesAreStepsOfTheirOwnAtTheBoardsRate) {
  auto emu = EmulatorProcess::Start({"--baud", "1000000"});
  Recorder rec;  // outlives the plant, whose thread calls it
  ModBotPlantConfig c = ConfigFor(emu.link);
  c.stream_rate_hz = 500;
  ModBotPlant plant(3, c);
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk) << plant.health().why;
  ASSERT_EQ(plant.Activate(rec.callbacks()), Status::kOk);
  std::uint64_t step = 1000;
  WriteUntil(
      plant, &step, [] { return false; }, milliseconds(1000));
  const std::uint64_t writes = step - 1000;
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
  EXPECT_EQ(emu.process.Stop(), 0);
  std::lock_guard lock(rec.mutex);
  ASSERT_FALSE(rec.states.empty());
  for (std::size_t i = 0; i < rec.states.size(); ++i) {
    ASSERT_EQ(rec.states[i].step, i + 1) << "each streamed state a step of its own, in order";
  }
  const double ratio = static_cast<double>(rec.states.size()) / static_cast<double>(writes);
  std::printf("streamed at 500 Hz: %zu states for %llu commands written at 1 kHz\n",
              rec.states.size(), static_cast<unsigned long long>(writes));
  EXPECT_GT(ratio, 0.25) << "the board streams";
  EXPECT_LT(ratio, 0.8) << "commands are not answered one by one";
  EXPECT_FLOAT_EQ(rec.states.back().torque[0], 0.05f) << "the commanded torque is applied";
}

TEST(ModBotPlant, FaultAndUnplugGoUnhealthyWithTheReasonAndComeBack) {
  auto emu = EmulatorProcess::Start({"--baud", "1000000", "--fault-after", "0.5", "--fault-for",
                                     "0.3", "--unplug-after", "1.2", "--unplug-for", "0.4"});
  Recorder rec;  // outlives the plant, whose thread calls it
  ModBotPlant plant(1, ConfigFor(emu.link));
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk) << plant.health().why;
  ASSERT_EQ(plant.Activate(rec.callbacks()), Status::kOk);
  std::uint64_t step = 1;
  auto health_is = [&](bool ok, const std::string& why) {
    return [&, ok, why] {
      const auto h = rec.last_health();
      return h && h->ok == ok && (why.empty() || h->why == why);
    };
  };
  ASSERT_TRUE(WriteUntil(plant, &step, health_is(true, ""), milliseconds(1000)));
  ASSERT_TRUE(WriteUntil(plant, &step, health_is(false, "board fault: over-temperature"),
                         milliseconds(2000)));
  EXPECT_EQ(plant.health().status, Status::kFault);
  ASSERT_TRUE(WriteUntil(plant, &step, health_is(true, ""), milliseconds(2000)));
  ASSERT_TRUE(WriteUntil(plant, &step, health_is(false, "device gone (" + emu.link + ")"),
                         milliseconds(2000)));
  EXPECT_EQ(plant.health().status, Status::kDisconnected);
  const std::size_t before = rec.count();
  ASSERT_TRUE(WriteUntil(plant, &step, health_is(true, ""), milliseconds(3000)));
  EXPECT_TRUE(WriteUntil(
      plant, &step, [&] { return rec.count() > before + 50; },
      milliseconds(1000)));  // used again
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
  EXPECT_EQ(plant.health().status, Status::kNotActive);
  EXPECT_EQ(emu.process.Stop(), 0);
}

TEST(ModBotPlant, OnePercentCorruptedBytesKeepTheFingerHealthyAtItsRate) {
  auto emu = EmulatorProcess::Start({"--baud", "3000000", "--corrupt", "0.01", "--seed", "9"});
  Recorder rec;  // outlives the plant, whose thread calls it
  ModBotPlantConfig c = ConfigFor(emu.link);
  c.baud = 3000000;
  // 50 ms: corruption alone never silences the board that long (0.45^50 per window), while this
  // shared machine's own stalls of the test's writing thread can reach 20 ms.
  c.silent_after = milliseconds(50);
  ModBotPlant plant(6, c);
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk) << plant.health().why;
  ASSERT_EQ(plant.Activate(rec.callbacks()), Status::kOk);
  std::uint64_t step = 1;
  ASSERT_TRUE(WriteUntil(
      plant, &step, [&] { return plant.health().ok; }, milliseconds(1000)));
  const std::size_t health_changes = rec.health_changes();
  const std::size_t before = rec.count();
  const std::uint64_t first = step;
  WriteUntil(
      plant, &step, [] { return false; }, milliseconds(2000));
  const double delivered = static_cast<double>(rec.count() - before) / (step - first);
  // The longest run of commands without an answer: about 0.45 of the answers are lost, each on
  // its own (the link resynchronises at the next frame), so a run of 30 has odds of 1e-7 in 1000
  // commands.
  std::uint64_t longest = 0;
  {
    std::lock_guard lock(rec.mutex);
    for (std::size_t i = before + 1; i < rec.states.size(); ++i) {
      longest = std::max(longest, rec.states[i].step - rec.states[i - 1].step - 1);
    }
  }
  std::printf(
      "1%% corrupted bytes: %.1f%% of the finger's commands answered, longest run without "
      "an answer %llu commands; health changes %zu (a silence here is this machine "
      "stalling the test)\n",
      100.0 * delivered, static_cast<unsigned long long>(longest),
      rec.health_changes() - health_changes);
  EXPECT_GT(delivered, 0.45);
  EXPECT_LE(longest, 30u);
  EXPECT_TRUE(plant.health().ok) << plant.health().why;
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
  EXPECT_EQ(emu.process.Stop(), 0);
}

TEST(ModBotPlant, SilentWhenTheBoardStallsAndMissingPortIsReported) {
  auto emu =
      EmulatorProcess::Start({"--baud", "1000000", "--stall-after", "0.6", "--stall-for", "0.3"});
  Recorder rec;  // outlives the plant, whose thread calls it
  ModBotPlant plant(2, ConfigFor(emu.link));
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk);
  ASSERT_EQ(plant.Activate(rec.callbacks()), Status::kOk);
  // No writes at all: heartbeats keep the board's silence meaningful.
  auto wait_for = [&](bool ok) {
    const auto end = Clock::now() + milliseconds(2000);
    while (Clock::now() < end) {
      const auto h = rec.last_health();
      if (h && h->ok == ok) return true;
      std::this_thread::sleep_for(milliseconds(2));
    }
    return false;
  };
  ASSERT_TRUE(wait_for(true));
  ASSERT_TRUE(wait_for(false));
  EXPECT_EQ(plant.health().status, Status::kTimeout);
  EXPECT_EQ(plant.health().why, "board silent for more than 20 ms");
  ASSERT_TRUE(wait_for(true));
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
  EXPECT_EQ(emu.process.Stop(), 0);

  ModBotPlantConfig c = ConfigFor("/nonexistent/palm_modbot");
  c.identify_timeout = milliseconds(100);
  ModBotPlant missing(4, c);
  EXPECT_EQ(missing.Configure(nullptr), Status::kDisconnected);
  EXPECT_NE(missing.health().why.find("/nonexistent/palm_modbot"), std::string::npos)
      << missing.health().why;
  EXPECT_THROW(ModBotPlant(5, ModBotPlantConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace palm::plant
