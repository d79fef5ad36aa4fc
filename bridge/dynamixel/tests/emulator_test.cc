// The emulator's device side in-process: control table, instructions, error bits, watchdog,
// hardware errors, motor model and wire timing.

#include "palm/bridge/dynamixel/emulator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace palm::bridge::dxl {
namespace {

class Emu {
 public:
  explicit Emu(EmulatorOptions o = {}) : bus(std::move(o)) {}

  // Sends one instruction packet at time t; returns the decoded answers.
  std::vector<Packet> Send(std::span<const std::uint8_t> pkt, double t = -1) {
    if (t < 0) t = now;
    now = t;
    answers.clear();
    bus.Receive(pkt, t, &answers);
    std::vector<Packet> out;
    Packet p;
    for (const auto& a : answers) {
      std::span<const std::uint8_t> s(a.bytes);
      while (!s.empty()) {
        s = s.subspan(dec.Feed(s));
        while (dec.Next(&p)) out.push_back(p);
      }
    }
    return out;
  }
  std::vector<Packet> Ping(std::uint8_t id) { return Send({buf.data(), EncodePing(id, buf)}); }
  Packet Write(std::uint8_t id, std::uint16_t a, std::size_t size, std::int32_t v) {
    std::uint8_t b[4];
    PutValue(b, size, v);
    auto r = Send({buf.data(), EncodeWrite(id, a, {b, size}, buf)});
    EXPECT_EQ(r.size(), 1u);
    return r.empty() ? Packet{} : r[0];
  }
  std::int32_t Read(std::uint8_t id, std::uint16_t a, std::size_t size, bool is_signed,
                    ErrorByte* e = nullptr) {
    auto r = Send({buf.data(), EncodeRead(id, a, static_cast<std::uint16_t>(size), buf)});
    EXPECT_EQ(r.size(), 1u);
    if (r.empty()) return -999999;
    if (e) *e = r[0].error;
    return r[0].param_count == size ? GetValue(r[0].params.data(), size, is_signed) : -999999;
  }

  ServoBusEmulator bus;
  PacketDecoder dec{PacketDecoder::Kind::kStatus};
  std::array<std::uint8_t, kMaxPacketBytes> buf{};
  std::vector<EmulatorAnswer> answers;
  double now = 0;
};

TEST(Emulator, PingReadWriteAndTheEepromLock) {
  Emu e;
  auto p = e.Ping(2);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].id, 2);
  EXPECT_EQ(GetU16(p[0].params.data()), 1020);  // XM430-W350
  EXPECT_TRUE(e.Ping(3).empty());
  EXPECT_EQ(e.Ping(kBroadcastId).size(), 2u);

  EXPECT_EQ(e.Read(1, addr::kOperatingMode, 1, false), 3);  // position mode after boot
  EXPECT_EQ(e.Write(1, addr::kOperatingMode, 1, 0).error.raw, 0);
  EXPECT_EQ(e.Read(1, addr::kOperatingMode, 1, false), 0);
  // Switching mode reset Goal Current to Current Limit (e-Manual, Operating Mode note).
  EXPECT_EQ(e.Read(1, addr::kGoalCurrent, 2, true), 1193);
  EXPECT_EQ(e.Write(1, addr::kTorqueEnable, 1, 1).error.raw, 0);
  // EEPROM is locked while torque is on.
  EXPECT_EQ(e.Write(1, addr::kOperatingMode, 1, 3).error.result(), ResultCode::kAccessError);
  EXPECT_EQ(e.Write(1, addr::kReturnDelayTime, 1, 0).error.result(), ResultCode::kAccessError);
  EXPECT_EQ(e.Read(1, addr::kOperatingMode, 1, false), 0);
  // Read-only and undefined items, split items, ranges, limits.
  EXPECT_EQ(e.Write(1, addr::kPresentPosition, 4, 0).error.result(), ResultCode::kAccessError);
  EXPECT_EQ(e.Write(1, 66, 1, 0).error.result(), ResultCode::kAccessError);
  EXPECT_EQ(e.Write(1, addr::kGoalCurrent, 1, 0).error.result(), ResultCode::kDataLengthError);
  EXPECT_EQ(e.Write(1, addr::kTorqueEnable, 1, 2).error.result(), ResultCode::kDataRangeError);
  EXPECT_EQ(e.Write(1, addr::kGoalCurrent, 2, 1194).error.result(), ResultCode::kDataLimitError);
  EXPECT_EQ(e.Write(1, addr::kGoalCurrent, 2, -1193).error.raw, 0);
  ErrorByte eb;
  e.Read(1, 140, 10, false, &eb);  // beyond the modelled table
  EXPECT_EQ(eb.result(), ResultCode::kAccessError);
  // Unknown instruction.
  auto r = e.Send({e.buf.data(), EncodeInstruction(1, Instruction::kRegWrite, {}, e.buf)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].error.result(), ResultCode::kInstructionError);
}

TEST(Emulator, SyncWriteAndSyncReadInIdOrder) {
  Emu e;
  for (std::uint8_t id : {1, 2}) {
    e.Write(id, addr::kOperatingMode, 1, 0);
    e.Write(id, addr::kTorqueEnable, 1, 1);
  }
  const std::uint8_t ids[2] = {2, 1};
  std::uint8_t goals[4];
  PutU16(goals, 100);
  PutU16(goals + 2, static_cast<std::uint16_t>(-50));
  EXPECT_TRUE(
      e.Send({e.buf.data(), EncodeSyncWrite(addr::kGoalCurrent, 2, ids, goals, e.buf)}).empty());
  auto r = e.Send({e.buf.data(), EncodeSyncRead(kFeedbackAddress, kFeedbackLength, ids, e.buf)});
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 2);
  EXPECT_EQ(r[1].id, 1);
  EXPECT_EQ(static_cast<std::int16_t>(GetU16(r[0].params.data())), 100);  // present current
  EXPECT_EQ(static_cast<std::int16_t>(GetU16(r[1].params.data())), -50);
  EXPECT_EQ(r[0].param_count, kFeedbackLength);
}

TEST(Emulator, AnswersArePacedAtTheModelledWireTimeAndReturnDelay) {
  EmulatorOptions o;
  o.baud = 1000000;
  Emu e(o);
  // Return Delay Time 250 (500 us) after boot.
  const std::uint8_t ids[2] = {1, 2};
  const std::size_t n = EncodeSyncRead(kFeedbackAddress, kFeedbackLength, ids, e.buf);
  e.Send({e.buf.data(), n}, 1.0);
  ASSERT_EQ(e.answers.size(), 2u);
  const double t_instr = n * 10e-6;
  const double t_answer = StatusPacketBytes(kFeedbackLength) * 10e-6;
  EXPECT_NEAR(e.answers[0].ready_s, 1.0 + t_instr + 500e-6 + t_answer, 1e-9);
  EXPECT_NEAR(e.answers[1].ready_s, 1.0 + t_instr + 2 * (500e-6 + t_answer), 1e-9);
  for (std::uint8_t id : ids) e.Write(id, addr::kReturnDelayTime, 1, 0);
  e.Send({e.buf.data(), EncodeSyncRead(kFeedbackAddress, kFeedbackLength, ids, e.buf)}, 2.0);
  ASSERT_EQ(e.answers.size(), 2u);
  EXPECT_NEAR(e.answers[1].ready_s, 2.0 + t_instr + 2 * t_answer, 1e-9);
}

TEST(Emulator, BusWatchdogStopsTheServoAndLocksGoalsUntilCleared) {
  Emu e;
  e.Write(1, addr::kOperatingMode, 1, 0);
  e.Write(1, addr::kGoalCurrent, 2, 200);
  e.Write(1, addr::kTorqueEnable, 1, 1);
  e.Write(1, addr::kBusWatchdog, 1, 5);  // 100 ms
  const double t0 = e.now;
  e.bus.Advance(t0 + 0.09);
  EXPECT_EQ(GetValue(&(*e.bus.table(1))[addr::kGoalCurrent], 2, true), 200);
  e.bus.Advance(t0 + 0.11);
  EXPECT_EQ(e.Read(1, addr::kGoalCurrent, 2, true, nullptr), 0);
  EXPECT_EQ(e.Read(1, addr::kBusWatchdog, 1, true), -1);
  EXPECT_EQ(e.Read(1, addr::kTorqueEnable, 1, false), 1);
  EXPECT_EQ(e.Write(1, addr::kGoalCurrent, 2, 10).error.result(), ResultCode::kDataRangeError);
  EXPECT_EQ(e.Write(1, addr::kBusWatchdog, 1, 0).error.raw, 0);  // clears the error
  EXPECT_EQ(e.Write(1, addr::kGoalCurrent, 2, 10).error.raw, 0);
  // Out-of-range watchdog values are refused.
  EXPECT_EQ(e.Write(1, addr::kBusWatchdog, 1, -1).error.result(), ResultCode::kDataRangeError);
}

TEST(Emulator, WatchdogIsFedByAnyInstruction) {
  Emu e;
  e.Write(1, addr::kOperatingMode, 1, 0);
  e.Write(1, addr::kGoalCurrent, 2, 200);
  e.Write(1, addr::kTorqueEnable, 1, 1);
  e.Write(1, addr::kBusWatchdog, 1, 5);
  for (int k = 1; k <= 20; ++k) {  // 1 s of pings every 50 ms
    EXPECT_EQ(e.Ping(2).size(), 1u);
    e.now += 0.05;
  }
  e.Send({e.buf.data(), EncodePing(2, e.buf)}, e.now);
  EXPECT_EQ(e.Read(1, addr::kGoalCurrent, 2, true), 200);
}

TEST(Emulator, HardwareErrorSetsTheAlertShutsDownAndOnlyARebootClearsIt) {
  EmulatorOptions o;
  o.fault_after_s = 0.5;
  o.fault_ids = {2};
  Emu e(o);
  for (std::uint8_t id : {1, 2}) {
    e.Write(id, addr::kOperatingMode, 1, 0);
    e.Write(id, addr::kTorqueEnable, 1, 1);
  }
  EXPECT_FALSE(e.Ping(2)[0].error.alert());
  e.now = 0.6;
  auto p = e.Ping(2);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_TRUE(p[0].error.alert());
  EXPECT_FALSE(e.Ping(1)[0].error.alert());
  EXPECT_EQ(e.Read(2, addr::kHardwareErrorStatus, 1, false), hw::kOverheating);
  EXPECT_EQ(e.Read(2, addr::kTorqueEnable, 1, false), 0);  // overheating is in Shutdown (52)
  EXPECT_EQ(e.Write(2, addr::kTorqueEnable, 1, 1).error.raw, 0x80 | 0x01);  // alert + result fail
  auto r = e.Send({e.buf.data(), EncodeReboot(2, e.buf)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(e.Read(2, addr::kHardwareErrorStatus, 1, false), 0);
  EXPECT_EQ(e.Read(2, addr::kOperatingMode, 1, false), 0);  // EEPROM kept over the reboot
  EXPECT_EQ(e.Write(2, addr::kTorqueEnable, 1, 1).error.raw, 0);
}

TEST(Emulator, SilentServoNeverAnswers) {
  EmulatorOptions o;
  o.silent_ids = {2};
  Emu e(o);
  EXPECT_TRUE(e.Ping(2).empty());
  const std::uint8_t ids[2] = {1, 2};
  auto r = e.Send({e.buf.data(), EncodeSyncRead(kFeedbackAddress, kFeedbackLength, ids, e.buf)});
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].id, 1);
}

TEST(Emulator, MotorFollowsTheFirstOrderModel) {
  EmulatorOptions o;
  o.inertia = 0.01;
  o.damping = 0.5;
  Emu e(o);
  e.Write(1, addr::kOperatingMode, 1, 0);
  e.Write(1, addr::kGoalCurrent, 2, 100);  // 0.269 A -> 0.48 N m
  e.Write(1, addr::kTorqueEnable, 1, 1);
  const ModelInfo& m = ModelNamed("XM430-W350");
  const double tau = m.torque_per_amp * 100 * m.current_unit_a;
  const double t0 = e.now;
  e.bus.Advance(t0 + 0.05);
  const double w = tau / 0.5 * (1 - std::exp(-0.5 * 0.05 / 0.01));
  EXPECT_NEAR(e.bus.speed(1), w, 0.02 * w);
  EXPECT_GT(e.bus.angle(1), 0.0);
  const double rpm = e.Read(1, addr::kPresentVelocity, 4, true) * kVelocityUnitRpm;
  EXPECT_NEAR(rpm * 2 * M_PI / 60, w, 0.05 * w + 0.03);
  EXPECT_EQ(e.Read(1, addr::kPresentCurrent, 2, true), 100);
  EXPECT_DOUBLE_EQ(e.bus.speed(2), 0.0);  // torque off
}

TEST(Emulator, ExternalMotorGivesThePresentItemsAndTakesTheDriveCurrent) {
  EmulatorOptions o;
  o.external_motor = true;
  Emu e(o);
  e.Write(1, addr::kOperatingMode, 1, 0);
  e.Write(1, addr::kGoalCurrent, 2, 0);
  e.Write(1, addr::kTorqueEnable, 1, 1);
  const double unit = ModelNamed("XM430-W350").current_unit_a;
  // Half a turn, 10 rev/min, 0.5 A from outside.
  ASSERT_TRUE(e.bus.SetMotorState(
      1, {.angle = 3.14159265, .speed = 10 * 2 * 3.14159265 / 60, .current = 0.5}));
  EXPECT_FALSE(e.bus.SetMotorState(7, {}));                       // no such servo
  EXPECT_FALSE(e.bus.SetMotorState(1, {.angle = std::nan("")}));  // not finite: ignored
  e.now += 0.5;
  e.bus.Advance(e.now);  // no motor model: the state stays what was given
  EXPECT_EQ(e.Read(1, addr::kPresentPosition, 4, true), 2048);
  EXPECT_NEAR(e.Read(1, addr::kPresentVelocity, 4, true), 10 / 0.229, 1);
  EXPECT_NEAR(e.Read(1, addr::kPresentCurrent, 2, true), 0.5 / unit, 1);
  // Torque off: no current reported on servo 2.
  ASSERT_TRUE(e.bus.SetMotorState(2, {.angle = -1, .speed = 0, .current = 0.5}));
  EXPECT_EQ(e.Read(2, addr::kPresentCurrent, 2, true), 0);
  EXPECT_EQ(e.Read(2, addr::kPresentPosition, 4, true), -652);
  // The drive current follows Goal Current and the watchdog.
  const auto writes = e.bus.goal_writes();
  e.Write(1, addr::kGoalCurrent, 2, -300);
  EXPECT_EQ(e.bus.goal_writes(), writes + 1);
  EXPECT_NEAR(e.bus.DriveCurrent(1), -300 * unit, 1e-12);
  EXPECT_EQ(e.bus.DriveCurrent(2), 0);   // torque off
  e.Write(1, addr::kBusWatchdog, 1, 5);  // 100 ms
  e.bus.Advance(e.now + 0.09);
  EXPECT_NEAR(e.bus.DriveCurrent(1), -300 * unit, 1e-12);
  e.bus.Advance(e.now + 0.2);
  EXPECT_EQ(e.bus.DriveCurrent(1), 0);
}

TEST(Emulator, RefusesBadOptions) {
  EmulatorOptions o;
  o.ids = {1, 1};
  EXPECT_THROW(ServoBusEmulator{o}, std::invalid_argument);
  o.ids = {253};
  EXPECT_THROW(ServoBusEmulator{o}, std::invalid_argument);
  o.ids = {1};
  o.model = &ModelNamed("XL430-W250");
  EXPECT_THROW(ServoBusEmulator{o}, std::invalid_argument);
}

// Faults of single servos of a bus of eight, each in its own time window, and servos of two models.
TEST(Emulator, FaultsOfSingleServosInTimeWindows) {
  EmulatorOptions o;
  o.ids = {1, 2, 3, 4, 5, 6, 7, 8};
  o.model_of[7] = &ModelNamed("XH430-W350");
  o.faults.push_back({3, ServoFault::Kind::kHardware, 1.0, 0, hw::kOverload});
  o.faults.push_back({5, ServoFault::Kind::kPowerOff, 1.0, 0.5});
  o.faults.push_back({8, ServoFault::Kind::kCorrupt, 1.0, 0.5});
  Emu e(o);
  EXPECT_EQ(GetU16(e.Ping(7)[0].params.data()), 1000);  // XH430-W350
  EXPECT_EQ(GetU16(e.Ping(6)[0].params.data()), 1020);  // the bus's model
  EXPECT_EQ(e.Write(5, addr::kTorqueEnable, 1, 1).error.raw, 0);
  // One sync read of all eight: every servo answers, in order.
  std::array<std::uint8_t, 8> ids{1, 2, 3, 4, 5, 6, 7, 8};
  auto sync = [&](double t) {
    return e.Send({e.buf.data(), EncodeSyncRead(kFeedbackAddress, kFeedbackLength, ids, e.buf)}, t);
  };
  EXPECT_EQ(sync(0.5).size(), 8u);
  // In the windows: servo 3 answers with the alert, 5 not at all, 8's packet is refused (CRC).
  const std::uint64_t bad_crc = e.dec.stats().bad_crc;
  const auto during = sync(1.2);
  ASSERT_EQ(during.size(), 6u);
  EXPECT_TRUE(during[2].error.alert());
  EXPECT_EQ(during[2].id, 3);
  EXPECT_EQ(during[4].id, 6);  // 5 silent
  EXPECT_EQ(e.dec.stats().bad_crc, bad_crc + 1);
  EXPECT_TRUE(e.Ping(5).empty());
  EXPECT_EQ(e.bus.sync_reads(), 2u);
  EXPECT_EQ(e.bus.largest_sync_read(), 8u);
  // After the windows: 5 is back, rebooted (torque off), 8 valid again; 3's error stays.
  const auto after = sync(1.7);
  ASSERT_EQ(after.size(), 8u);
  EXPECT_TRUE(after[2].error.alert());
  EXPECT_FALSE(after[7].error.alert());
  EXPECT_EQ(e.Read(5, addr::kTorqueEnable, 1, false), 0);
  EXPECT_EQ(e.Read(3, addr::kHardwareErrorStatus, 1, false), hw::kOverload);
  // A fault of a servo not on the bus is refused.
  o.faults.push_back({9, ServoFault::Kind::kPowerOff, 1.0, 0});
  EXPECT_THROW(o.Validate(), std::invalid_argument);
}

// A fault from its text, and one added to a running bus: it starts at its time on the bus's clock.
TEST(Emulator, AFaultParsedFromItsTextAndAddedWhileTheBusRuns) {
  const ServoFault p = ParseServoFault("--fault", "6:power-off:2.5:0.75");
  EXPECT_EQ(p.id, 6);
  EXPECT_EQ(p.kind, ServoFault::Kind::kPowerOff);
  EXPECT_DOUBLE_EQ(p.at_s, 2.5);
  EXPECT_DOUBLE_EQ(p.for_s, 0.75);
  const ServoFault h = ParseServoFault("--fault", "2:overheat:1");
  EXPECT_EQ(h.kind, ServoFault::Kind::kHardware);
  EXPECT_EQ(h.bits, hw::kOverheating);
  EXPECT_DOUBLE_EQ(h.for_s, 0.0);
  for (const char* bad : {"6:power-off", "6:melt:1", "300:corrupt:1", "6:corrupt:x", "1:2:3:4:5"}) {
    EXPECT_THROW(ParseServoFault("--fault", bad), std::invalid_argument) << bad;
  }
  EmulatorOptions o;
  o.ids = {5, 6};
  Emu e(o);
  EXPECT_EQ(e.Write(6, addr::kTorqueEnable, 1, 1).error.raw, 0);
  EXPECT_EQ(e.Write(6, addr::kGoalCurrent, 2, 100).error.raw, 0);
  EXPECT_GT(e.bus.DriveCurrent(6), 0.0);
  e.bus.AddFault({6, ServoFault::Kind::kPowerOff, 1.0, 0.5});
  EXPECT_THROW(e.bus.AddFault({7, ServoFault::Kind::kPowerOff, 1.0, 0.5}), std::invalid_argument);
  e.now = 0.9;
  EXPECT_EQ(e.Ping(6).size(), 1u);
  e.now = 1.2;
  EXPECT_TRUE(e.Ping(6).empty());
  EXPECT_EQ(e.bus.DriveCurrent(6), 0.0);  // no power, no current
  EXPECT_EQ(e.Ping(5).size(), 1u);        // only servo 6
  e.now = 1.6;
  EXPECT_EQ(e.Ping(6).size(), 1u);  // back, rebooted
}

}  // namespace
}  // namespace palm::bridge::dxl
