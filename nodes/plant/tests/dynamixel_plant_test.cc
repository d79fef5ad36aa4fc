// DynamixelPlant against palm_dxl_emulator over a pty: the lifecycle, joint states at the plant's
// rate with the torques written, a hardware error reported through the health callback, a servo
// that does not answer at configure time, and torque off after Deactivate().

#include "palm/plant/dynamixel_plant.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <fstream>
#include <sstream>

#include "dxl_emulator.h"
#include "palm/sim/linkage.h"
#include "support/process.h"

namespace palm::plant {
namespace {

using namespace std::chrono_literals;

using palm::plant::testing::Emulator;

bridge::dxl::FingerConfig Config(const std::string& port) {
  bridge::dxl::FingerConfig c;
  c.port = port;
  c.timeout_margin_us = 20000;  // a shared host: stalls are not missing servos
  c.current_limit_a = 1.0;
  c.watchdog_ms = 500;  // a host stall during a test must not trip it
  return c;
}

TEST(DynamixelPlant, LifecycleDeliversJointStatesWithTheTorquesWritten) {
  Emulator emu({"--ids", "1,2"});
  bridge::dxl::FingerConfig c = Config(emu.path);
  c.zero_offset = {1.7, 0.2};  // servo position 0 is mid-range of the linkage's joints
  DynamixelPlant plant(7, c);
  msg::FingerActuation a;
  a.torque = {0.2, -0.1};
  EXPECT_EQ(plant.Write(a), Status::kNotActive);
  // The scenario's linkage (sim's defaults), torque limits left to the servos.
  const sim::LinkageParams lp;
  msg::FingerDescriptor d;
  d.link_lengths = {lp.l1, lp.l2, lp.l3, lp.l4, lp.ground_length};
  d.effector_offset = {lp.extension, 0.0};
  d.assembly_branch = lp.assembly_branch;
  d.joint_min = {lp.q1_min, lp.q4_min};
  d.joint_max = {lp.q1_max, lp.q4_max};
  d.base_x = 0.1;  // the finger's base in the hand frame
  d.base_y = -0.05;
  d.base_angle = 0.5;
  ASSERT_EQ(plant.Configure(&d), Status::kOk) << plant.health().why;
  EXPECT_EQ(d.kind, msg::FingerKind::kDynamixel);
  EXPECT_EQ(d.finger_id, 7u);
  // 1.0 A clip = 371 counts of 2.69 mA, times 1.783 N m/A.
  EXPECT_NEAR(d.torque_max[0], 371 * 2.69e-3 * 4.1 / 2.3, 1e-9);
  sim::LinkageParams lp2 = lp;
  lp2.tau1_max = d.torque_max[0];
  lp2.tau4_max = d.torque_max[1];
  const sim::Linkage linkage(lp2);

  std::mutex m;
  msg::JointState last;
  std::atomic<int> states{0};
  std::atomic<int> health_calls{0};
  Callbacks cb;
  cb.on_joints = [&](const msg::JointState& js) {
    std::lock_guard lock(m);
    last = js;
    ++states;
  };
  cb.on_health = [&](const Health&) { ++health_calls; };
  ASSERT_EQ(plant.Activate(cb), Status::kOk) << plant.health().why;
  EXPECT_TRUE(plant.health().ok);
  a.step = 42;
  EXPECT_EQ(plant.Write(a), Status::kOk);
  msg::FingerActuation bad = a;
  bad.torque[1] = std::nan("");
  EXPECT_EQ(plant.Write(bad), Status::kRefused);
  ASSERT_TRUE(palm::testing::WaitUntil([&] { return states.load() >= 300; }, 5000ms));
  {
    std::lock_guard lock(m);
    EXPECT_EQ(last.finger_id, 7u);
    EXPECT_GE(last.step, 300u);  // the plant's own sample count
    EXPECT_NEAR(last.torque[0], 0.2, 0.01);
    EXPECT_NEAR(last.torque[1], -0.1, 0.01);
    EXPECT_GT(last.position[0], 0.0);
    EXPECT_LT(last.position[1], 0.0);
    EXPECT_GT(last.velocity[0], 0.0);
    // The endpoint is the scenario linkage's at the joint angles read from the servos, placed in
    // the hand frame by the descriptor's base pose (as palm_world gives a simulated finger's).
    sim::LinkagePose pose;
    ASSERT_TRUE(linkage.ForwardKinematics({last.position[0], last.position[1]}, &pose));
    const Eigen::Vector2d p = Eigen::Vector2d(0.1, -0.05) + Eigen::Rotation2Dd(0.5) * pose.endpoint;
    EXPECT_NEAR(last.endpoint[0], p.x(), 1e-12);
    EXPECT_NEAR(last.endpoint[1], p.y(), 1e-12);
    EXPECT_NE(last.endpoint[1], 0.0);
  }
  EXPECT_LT(plant.missed_cycles() * 100, plant.cycles());
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
  EXPECT_EQ(plant.Write(a), Status::kNotActive);
  // Torque is off: read through a fresh link on the same pty.
  bridge::dxl::DxlFinger probe(c, bridge::SerialLink::Open(emu.path, 1000000));
  probe.bus().set_return_delay(0us);
  std::int32_t torque = -1, goal = -1;
  bridge::dxl::ErrorByte e;
  probe.bus().ReadValue(1, bridge::dxl::addr::kTorqueEnable, 1, false, &torque, &e);
  probe.bus().ReadValue(1, bridge::dxl::addr::kGoalCurrent, 2, true, &goal, &e);
  EXPECT_EQ(torque, 0);
  EXPECT_EQ(goal, 0);
  // And it activates again.
  ASSERT_EQ(plant.Activate(cb), Status::kOk) << plant.health().why;
  EXPECT_EQ(plant.Deactivate(), Status::kOk);
}

TEST(DynamixelPlant, HardwareErrorGoesToTheHealthCallback) {
  Emulator emu({"--ids", "1,2", "--overheat-after", "0.6", "--fault-id", "2"});
  DynamixelPlant plant(3, Config(emu.path));
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk) << plant.health().why;
  std::mutex m;
  std::optional<Health> bad;
  Callbacks cb;
  cb.on_health = [&](const Health& h) {
    std::lock_guard lock(m);
    if (h.why == "servo 2: overheating" && !bad) bad = h;  // (a stall may cost answers first)
  };
  ASSERT_EQ(plant.Activate(cb), Status::kOk);
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        std::lock_guard lock(m);
        return bad.has_value();
      },
      5000ms));
  EXPECT_EQ(bad->status, Status::kFault);
  EXPECT_EQ(bad->why, "servo 2: overheating");
  msg::FingerActuation a;
  EXPECT_EQ(plant.Write(a), Status::kFault);
  plant.Deactivate();
}

// The bus cut for longer than the servos' bus watchdog (as a host stall past it would be): the
// servos stop on their own and refuse goals; once they answer again the plant sets them up again
// and the finger is driven again, without a restart.
TEST(DynamixelPlant, ServosStoppedByTheirWatchdogAreSetUpAgain) {
  Emulator emu({"--ids", "1,2", "--deaf-after", "0.8", "--deaf-for", "0.8"});
  bridge::dxl::FingerConfig c = Config(emu.path);
  c.watchdog_ms = 200;           // shorter than the cut
  c.watchdog_check_cycles = 20;  // the expiry is read every 20 ms at 1 kHz
  c.miss_limit = 20;             // this shared host's stalls are not a cut
  DynamixelPlant plant(4, c);
  ASSERT_EQ(plant.Configure(nullptr), Status::kOk) << plant.health().why;
  std::mutex m;
  std::vector<Health> seen;
  msg::JointState last;
  Callbacks cb;
  cb.on_health = [&](const Health& h) {
    std::lock_guard lock(m);
    seen.push_back(h);
  };
  cb.on_joints = [&](const msg::JointState& js) {
    std::lock_guard lock(m);
    last = js;
  };
  ASSERT_EQ(plant.Activate(cb), Status::kOk) << plant.health().why;
  msg::FingerActuation a;
  a.torque = {0.2, -0.1};
  plant.Write(a);
  // Unhealthy during the cut, then healthy again once set up again.
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        std::lock_guard lock(m);
        return std::any_of(seen.begin(), seen.end(), [](const Health& h) { return !h.ok; });
      },
      5000ms));
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] { return plant.setups_again() >= 1 && plant.health().ok; }, 5000ms))
      << plant.health().why;
  {
    std::lock_guard lock(m);
    const bool watchdog_named = std::any_of(seen.begin(), seen.end(), [](const Health& h) {
      return h.why.find("bus watchdog expired") != std::string::npos ||
             h.why.find("no answer") != std::string::npos;
    });
    EXPECT_TRUE(watchdog_named) << "the reason was said";
  }
  // Driven again: the goal current acts (present current follows the torque written).
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        plant.Write(a);
        std::lock_guard lock(m);
        return std::abs(last.torque[0] - 0.2) < 0.02;
      },
      2000ms))
      << last.torque[0];
  std::printf("set up again %llu time(s) after the cut\n",
              static_cast<unsigned long long>(plant.setups_again()));
  plant.Deactivate();
}

TEST(DynamixelPlant, ConfigureSaysWhichServoDoesNotAnswer) {
  Emulator emu({"--ids", "1,2", "--silent-id", "2"});
  DynamixelPlant plant(0, Config(emu.path));
  EXPECT_EQ(plant.Configure(nullptr), Status::kTimeout);
  EXPECT_EQ(plant.health().why, "servo 2: no answer to ping");
  EXPECT_EQ(plant.Activate({}), Status::kNotActive);
}

TEST(DynamixelPlant, ConfigureWithoutTheDeviceSaysSo) {
  DynamixelPlant plant(0, Config("/nonexistent/ttyUSB9"));
  EXPECT_EQ(plant.Configure(nullptr), Status::kDisconnected);
  EXPECT_NE(plant.health().why.find("/nonexistent/ttyUSB9"), std::string::npos)
      << plant.health().why;
}

}  // namespace
}  // namespace palm::plant
