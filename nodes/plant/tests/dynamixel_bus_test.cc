// DynamixelBus against palm_dxl_emulator over one pty: four fingers of two servos each on one bus,
// every cycle one sync write and one sync read of all eight (counted on both sides of the wire),
// each finger driven by its own torques; one servo's fault (a hardware error, a power loss,
// corrupt answers) stops only its finger, and the finger recovers when the fault clears.

#include "palm/plant/dynamixel_bus.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>

#include "dxl_emulator.h"
#include "support/json.h"
#include "support/process.h"

namespace palm::plant {
namespace {

using namespace std::chrono_literals;
using palm::plant::testing::Emulator;
namespace dxl = bridge::dxl;

const std::vector<std::string> kEightServos = {"--ids", "1,2,3,4,5,6,7,8"};

dxl::BusConfig Config(const std::string& port) {
  dxl::BusConfig c;
  c.port = port;
  c.timeout_margin_us = 20000;  // a shared host: stalls are not missing servos
  c.watchdog_ms = 500;          // a host stall during a test must not trip it
  c.miss_limit = 20;            // this shared host's stalls are not silent servos
  for (std::uint32_t k = 0; k < 4; ++k) {
    dxl::BusFinger f;
    f.finger_id = k;
    f.servos.ids = {static_cast<std::uint8_t>(2 * k + 1), static_cast<std::uint8_t>(2 * k + 2)};
    f.servos.current_limit_a = 1.0;
    f.servos.direction = {1, -1};
    c.fingers.push_back(f);
  }
  return c;
}

// What one finger's callbacks saw.
struct Seen {
  std::mutex m;
  std::uint64_t states = 0;
  msg::JointState last;
  std::vector<Health> health;
  std::uint64_t count() {
    std::lock_guard lock(m);
    return states;
  }
  bool ever_unhealthy() {
    std::lock_guard lock(m);
    return std::any_of(health.begin(), health.end(), [](const Health& h) { return !h.ok; });
  }
};

// The bus's four fingers, configured and active, each with its own torques written.
struct Hand {
  explicit Hand(const dxl::BusConfig& config)
      : bus(DynamixelBus::Open(config)), seen(bus->finger_ids().size()) {
    for (std::uint32_t id : bus->finger_ids()) {
      plants.push_back(bus->MakePlant(id));
      EXPECT_NE(plants.back(), nullptr);
    }
  }
  void Start() {
    for (std::size_t k = 0; k < plants.size(); ++k) {
      msg::FingerDescriptor d;
      ASSERT_EQ(plants[k]->Configure(&d), Status::kOk) << plants[k]->health().why;
      EXPECT_EQ(d.kind, msg::FingerKind::kDynamixel);
      EXPECT_EQ(d.finger_id, k);
      // 1.0 A clip = 371 counts of 2.69 mA, times 1.783 N m/A.
      EXPECT_NEAR(d.torque_max[0], 371 * 2.69e-3 * 4.1 / 2.3, 1e-9);
      Callbacks cb;
      Seen* s = &seen[k];
      cb.on_joints = [s](const msg::JointState& js) {
        std::lock_guard lock(s->m);
        s->last = js;
        ++s->states;
      };
      cb.on_health = [s](const Health& h) {
        std::lock_guard lock(s->m);
        s->health.push_back(h);
      };
      ASSERT_EQ(plants[k]->Activate(cb), Status::kOk) << plants[k]->health().why;
      EXPECT_EQ(plants[k]->Write(Torques(k)), Status::kOk);
    }
  }
  static msg::FingerActuation Torques(std::size_t k) {
    msg::FingerActuation a;
    a.finger_id = static_cast<std::uint32_t>(k);
    a.torque = {0.05 * static_cast<double>(k + 1), -0.03 * static_cast<double>(k + 1)};
    return a;
  }
  // Every finger has `n` more joint states than in `from`.
  bool AllGot(const std::vector<std::uint64_t>& from, std::uint64_t n,
              const std::vector<std::size_t>& which) {
    return std::all_of(which.begin(), which.end(),
                       [&](std::size_t k) { return seen[k].count() >= from[k] + n; });
  }
  std::vector<std::uint64_t> Counts() {
    std::vector<std::uint64_t> c;
    for (Seen& s : seen) c.push_back(s.count());
    return c;
  }
  bool Healthy(std::size_t k) { return plants[k]->health().ok; }
  // The torques each finger reads back are its own.
  void ExpectOwnTorques(std::size_t k) {
    std::lock_guard lock(seen[k].m);
    const msg::FingerActuation a = Torques(k);
    EXPECT_EQ(seen[k].last.finger_id, k);
    EXPECT_NEAR(seen[k].last.torque[0], a.torque[0], 0.01) << "finger " << k;
    EXPECT_NEAR(seen[k].last.torque[1], a.torque[1], 0.01) << "finger " << k;
  }
  std::shared_ptr<DynamixelBus> bus;
  std::vector<Seen> seen;  // outlives the plants, whose callbacks it takes
  std::vector<std::unique_ptr<Plant>> plants;
};

TEST(DynamixelBus, FourFingersCycleInOneSyncWriteAndOneSyncRead) {
  Emulator emu(kEightServos);
  Hand hand(Config(emu.path));
  EXPECT_EQ(hand.bus->finger_ids(), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_EQ(hand.bus->MakePlant(2), nullptr);  // its plant exists
  EXPECT_EQ(hand.bus->MakePlant(9), nullptr);  // not on this bus
  EXPECT_EQ(hand.plants[0]->Write({}), Status::kNotActive);
  hand.Start();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        return hand.AllGot({0, 0, 0, 0}, 300, {0, 1, 2, 3});
      },
      10000ms));
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_TRUE(hand.Healthy(k)) << hand.plants[k]->health().why;
    hand.ExpectOwnTorques(k);
    std::lock_guard lock(hand.seen[k].m);
    EXPECT_GE(hand.seen[k].last.step, 300u);  // the finger's own sample count
  }
  const DynamixelBusStats during = hand.bus->stats();
  EXPECT_EQ(during.servos_last, 8u);
  EXPECT_GE(during.cycles, 300u);
  EXPECT_EQ(during.sync_writes, during.cycles);  // one sync write and one sync read a cycle
  EXPECT_EQ(during.sync_reads, during.cycles);
  EXPECT_GE(during.watchdog_reads, during.cycles / 100 - 1);
  for (auto& p : hand.plants) EXPECT_EQ(p->Deactivate(), Status::kOk);
  const DynamixelBusStats after = hand.bus->stats();
  EXPECT_EQ(hand.plants[1]->Write(Hand::Torques(1)), Status::kNotActive);
  hand.plants.clear();
  hand.bus.reset();
  // The servos' side: every sync write and sync read the bus counted, each of all 8 servos.
  emu.Stop();
  const auto stats = palm::testing::Json::LastObjectWith(emu.log(), "sync_writes");
  EXPECT_EQ(stats["sync_writes"].AsCount(), after.sync_writes);
  EXPECT_EQ(stats["sync_reads"].AsCount(), after.sync_reads + after.watchdog_reads);
  EXPECT_EQ(stats["largest_sync_write"].AsCount(), 8u);
  EXPECT_EQ(stats["largest_sync_read"].AsCount(), 8u);
  EXPECT_EQ(stats["refused"].AsCount(), 0u);
}

// Servo 4 (finger 1, joint 4) overheats: finger 1 goes safe and stays so (a hardware error waits
// for a reboot); fingers 0, 2 and 3 stay healthy and keep cycling.
TEST(DynamixelBus, OneServosHardwareErrorStopsOnlyItsFinger) {
  Emulator emu({"--ids", "1,2,3,4,5,6,7,8", "--fault", "4:overheat:4"});
  const auto t0 = std::chrono::steady_clock::now();
  Hand hand(Config(emu.path));
  hand.Start();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        return hand.AllGot({0, 0, 0, 0}, 50, {0, 1, 2, 3});
      },
      10000ms));
  ASSERT_LT(std::chrono::steady_clock::now() - t0, 3500ms) << "the fault came before the test";
  for (std::size_t k = 0; k < 4; ++k) EXPECT_TRUE(hand.Healthy(k)) << hand.plants[k]->health().why;
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] { return hand.plants[1]->health().why == "servo 4: overheating"; }, 10000ms))
      << hand.plants[1]->health().why;
  EXPECT_EQ(hand.plants[1]->health().status, Status::kFault);
  EXPECT_EQ(hand.plants[1]->Write(Hand::Torques(1)), Status::kFault);
  const std::vector<std::uint64_t> at_fault = hand.Counts();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        return hand.AllGot(at_fault, 300, {0, 2, 3});
      },
      10000ms));
  for (std::size_t k : {0u, 2u, 3u}) {
    EXPECT_TRUE(hand.Healthy(k)) << hand.plants[k]->health().why;
    EXPECT_FALSE(hand.seen[k].ever_unhealthy()) << "finger " << k;
    hand.ExpectOwnTorques(k);
  }
  EXPECT_EQ(hand.plants[1]->health().why, "servo 4: overheating");  // until a reboot
}

// Servo 5 (finger 2) loses power and servo 8 (finger 3) answers with a wrong CRC, both for 1 s:
// fingers 2 and 3 go safe, fingers 0 and 1 keep cycling (the silent servos are left out of the
// sync read), and 2 and 3 come back once their servos answer again (set up again: servo 5 came back
// torque off).
TEST(DynamixelBus, FingersWhoseServosFallSilentRecoverWhenTheyAnswerAgain) {
  Emulator emu(
      {"--ids", "1,2,3,4,5,6,7,8", "--fault", "5:power-off:4:1", "--fault", "8:corrupt:4:1"});
  const auto t0 = std::chrono::steady_clock::now();
  Hand hand(Config(emu.path));
  hand.Start();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        return hand.AllGot({0, 0, 0, 0}, 50, {0, 1, 2, 3});
      },
      10000ms));
  ASSERT_LT(std::chrono::steady_clock::now() - t0, 3500ms) << "the fault came before the test";
  const std::uint64_t steps_before = hand.bus->stats().setup_steps;
  Health h2, h3;
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        h2 = hand.plants[2]->health();
        h3 = hand.plants[3]->health();
        return h2.why.find("servo 5: no answer") != std::string::npos &&
               h3.why.find("servo 8: no answer") != std::string::npos;
      },
      10000ms))
      << h2.why << " / " << h3.why;
  EXPECT_EQ(h2.status, Status::kTimeout);
  EXPECT_EQ(h3.status, Status::kTimeout);
  const std::vector<std::uint64_t> at_fault = hand.Counts();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        return hand.AllGot(at_fault, 300, {0, 1});
      },
      10000ms));
  ASSERT_TRUE(palm::testing::WaitUntil([&] { return hand.Healthy(2) && hand.Healthy(3); }, 15000ms))
      << hand.plants[2]->health().why << " / " << hand.plants[3]->health().why;
  const DynamixelBusStats st = hand.bus->stats();
  EXPECT_GT(st.probes, 0u);                 // the silent servos were pinged
  EXPECT_GT(st.setup_steps, steps_before);  // and their fingers set up again
  // Driven again: each finger reads back its own torques.
  const std::vector<std::uint64_t> back = hand.Counts();
  ASSERT_TRUE(palm::testing::WaitUntil(
      [&] {
        for (std::size_t k : {2u, 3u}) hand.plants[k]->Write(Hand::Torques(k));
        return hand.AllGot(back, 200, {0, 1, 2, 3});
      },
      10000ms));
  for (std::size_t k = 0; k < 4; ++k) hand.ExpectOwnTorques(k);
  for (std::size_t k : {0u, 1u}) EXPECT_FALSE(hand.seen[k].ever_unhealthy()) << "finger " << k;
}

TEST(DynamixelBus, ConfigureSaysWhichServoOfWhichFingerDoesNotAnswer) {
  Emulator emu({"--ids", "1,2,3,4,5,6,7", "--silent-id", "6"});
  dxl::BusConfig c = Config(emu.path);
  c.fingers[3].servos.ids = {7, 9};  // servo 9 is not on the bus
  const auto bus = DynamixelBus::Open(c);
  auto f2 = bus->MakePlant(2), f3 = bus->MakePlant(3), f0 = bus->MakePlant(0);
  EXPECT_EQ(f2->Configure(nullptr), Status::kTimeout);
  EXPECT_EQ(f2->health().why, "servo 6: no answer to ping");
  EXPECT_EQ(f3->Configure(nullptr), Status::kTimeout);
  EXPECT_EQ(f3->health().why, "servo 9: no answer to ping");
  EXPECT_EQ(f2->Activate({}), Status::kNotActive);
  EXPECT_EQ(f0->Configure(nullptr), Status::kOk) << f0->health().why;  // the others are fine
  EXPECT_EQ(f0->Activate({}), Status::kOk) << f0->health().why;
  EXPECT_TRUE(f0->health().ok);
}

TEST(DynamixelBus, OpenWithoutTheDeviceSaysSo) {
  try {
    DynamixelBus::Open(Config("/nonexistent/ttyUSB9"));
    FAIL();
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/ttyUSB9"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace palm::plant
