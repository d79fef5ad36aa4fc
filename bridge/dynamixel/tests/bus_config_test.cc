// The bus config: the sample file loads, a bad config is refused with the file and the key (servo
// ids on two fingers, a finger twice, unknown models, unknown keys, ...), and each finger's mapping
// is the bus's fields plus its own.

#include "palm/bridge/dynamixel/bus_config.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>

#include "config_file.h"
#include "palm/bridge/dynamixel/hand_bus.h"

namespace palm::bridge::dxl {
namespace {

std::string Write(const std::string& text) {
  return testing::WriteConfig(text);
}

std::string LoadError(const std::string& text) {
  return testing::LoadError(text, [](const std::string& path) { LoadBusConfig(path); });
}

const std::string kTwo =
    "port: /dev/null\n"
    "fingers:\n"
    "  - {finger: 0, ids: [1, 2]}\n"
    "  - {finger: 1, ids: [3, 4]}\n";

TEST(BusConfig, TheSampleFileLoads) {
  const BusConfig c = LoadBusConfig(PALM_DXL_BUS_EXAMPLE_CONFIG);
  EXPECT_EQ(c.port, "/dev/ttyUSB0");
  EXPECT_EQ(c.baud, 3000000);
  EXPECT_EQ(c.period_us, 1000);
  ASSERT_EQ(c.fingers.size(), 4u);
  EXPECT_EQ(c.ServoIds(), (std::vector<std::uint8_t>{1, 2, 3, 4, 5, 6, 7, 8}));
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(c.fingers[i].finger_id, i);
    const FingerConfig f = c.Finger(i);
    EXPECT_EQ(f.port, "/dev/ttyUSB0");  // the bus's
    EXPECT_EQ(f.baud, 3000000);
    EXPECT_EQ(f.watchdog_ms, 100);
    EXPECT_EQ(f.direction[1], -1);  // the finger's own
    EXPECT_DOUBLE_EQ(f.current_limit_a, 1.5);
  }
}

TEST(BusConfig, AMinimalConfigTakesTheDefaults) {
  const std::string path = Write(kTwo);
  const BusConfig c = LoadBusConfig(path);
  std::remove(path.c_str());
  ASSERT_EQ(c.fingers.size(), 2u);
  EXPECT_EQ(c.baud, 1000000);
  EXPECT_EQ(c.Finger(1).ids[0], 3);
  EXPECT_EQ(c.Finger(1).model, "XM430-W350");
}

TEST(BusConfig, BadConfigsAreRefusedWithFileAndKey) {
  const std::string head = "port: /dev/null\nfingers:\n";
  auto has = [](const std::string& err, const std::string& part) {
    return err.find(part) != std::string::npos;
  };
  std::string e = LoadError(head + "  - {finger: 0, ids: [1, 2]}\n  - {finger: 1, ids: [2, 3]}\n");
  EXPECT_TRUE(has(e, "fingers[1].ids: servo 2 is also on fingers[0]")) << e;
  EXPECT_EQ(e.rfind("/tmp/palm_dxl_config_", 0), 0u) << e;  // the file is named first
  e = LoadError(head + "  - {finger: 0, ids: [1, 2]}\n  - {finger: 0, ids: [3, 4]}\n");
  EXPECT_TRUE(has(e, "fingers[1].finger: finger 0 is also fingers[0]")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 1]}\n");
  EXPECT_TRUE(has(e, "fingers[0].ids: the two servo ids must differ")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 2], model: AX-12}\n");
  EXPECT_TRUE(has(e, "fingers[0].model: unknown DYNAMIXEL model 'AX-12'")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 2], model: XL430-W250}\n");
  EXPECT_TRUE(has(e, "fingers[0].model: XL430-W250 has no current control mode")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 2], colour: red}\n");
  EXPECT_TRUE(has(e, "fingers[0].colour: unknown key")) << e;
  e = LoadError(head + "  - {finger: 0}\n");
  EXPECT_TRUE(has(e, "fingers[0].ids: required")) << e;
  e = LoadError(head + "  - {ids: [1, 2]}\n");
  EXPECT_TRUE(has(e, "fingers[0].finger: required")) << e;
  e = LoadError(head + "  - {finger: 70000, ids: [1, 2]}\n");
  EXPECT_TRUE(has(e, "fingers[0].finger: must be 0..65535")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 300]}\n");
  EXPECT_TRUE(has(e, "fingers[0].ids: each id must be 0..252")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 2], direction: [1, 0]}\n");
  EXPECT_TRUE(has(e, "fingers[0].direction: each must be 1 or -1")) << e;
  e = LoadError(head + "  - {finger: 0, ids: [1, 2], gear_ratio: fast}\n");
  EXPECT_TRUE(has(e, "fingers[0].gear_ratio: wrong type")) << e;
  e = LoadError(head + "  - {finger: 0, finger: 1, ids: [1, 2]}\n");
  EXPECT_TRUE(has(e, "fingers[0].finger: duplicate key")) << e;
  e = LoadError(head + "  - [1, 2]\n");
  EXPECT_TRUE(has(e, "fingers[0]: must be a mapping")) << e;
  e = LoadError("port: /dev/null\nfingers: 4\n");
  EXPECT_TRUE(has(e, "fingers: must be a list of fingers")) << e;
  e = LoadError("port: /dev/null\n");
  EXPECT_TRUE(has(e, "fingers: required: at least one finger")) << e;
  e = LoadError("fingers:\n  - {finger: 0, ids: [1, 2]}\n");
  EXPECT_TRUE(has(e, "port: required")) << e;
  e = LoadError(kTwo + "watchdog_ms: 30\n");
  EXPECT_TRUE(has(e, "watchdog_ms: must be a multiple of 20")) << e;
  e = LoadError(kTwo + "period_us: 50\n");
  EXPECT_TRUE(has(e, "period_us: must be in 100..100000")) << e;
  e = LoadError(kTwo + "speed: 3\n");
  EXPECT_TRUE(has(e, ": speed: unknown key")) << e;
  // Under `dynamixel_bus:` the keys are named with it.
  e = LoadError(
      "dynamixel_bus:\n  port: /dev/null\n  fingers:\n"
      "    - {finger: 0, ids: [1, 2]}\n    - {finger: 1, ids: [1, 3]}\n");
  EXPECT_TRUE(has(e, "dynamixel_bus.fingers[1].ids: servo 1 is also on fingers[0]")) << e;
  std::string many = head;
  for (int i = 0; i < 33; ++i) {
    many += "  - {finger: " + std::to_string(i) + ", ids: [" + std::to_string(2 * i) + ", " +
            std::to_string(2 * i + 1) + "]}\n";
  }
  e = LoadError(many);
  EXPECT_TRUE(has(e, "fingers: 66 servos; one bus takes at most 64")) << e;
}

TEST(BusConfig, WhatIsNotARegularFileIsRefusedUnread) {
  std::string what;
  try {
    LoadBusConfig("/dev/zero");  // would never end if it were read
  } catch (const std::invalid_argument& e) {
    what = e.what();
  }
  EXPECT_EQ(what.rfind("/dev/zero: ", 0), 0u) << what;
  EXPECT_NE(what.find("not a regular file"), std::string::npos) << what;
}

TEST(HandBus, TorqueToGoalCurrentPerFingerAndTheCycleWireTime) {
  BusConfig c;
  c.port = "/dev/null";
  c.baud = 3000000;
  c.fingers.resize(2);
  c.fingers[0].finger_id = 0;
  c.fingers[0].servos.ids = {1, 2};
  c.fingers[0].servos.gear_ratio = 2.0;
  c.fingers[0].servos.current_limit_a = 1.0;
  c.fingers[1].finger_id = 1;
  c.fingers[1].servos.ids = {3, 4};
  c.fingers[1].servos.direction = {-1, 1};
  HandBus bus(c, SerialLink(SerialOptions{"/dev/null", 1000000}));  // no servo needed
  const ModelInfo& m = ModelNamed("XM430-W350");
  const double counts = 1.0 / 2.0 / m.torque_per_amp / m.current_unit_a;
  EXPECT_EQ(bus.GoalCounts(0, 0, 1.0), static_cast<std::int16_t>(std::lround(counts)));
  EXPECT_EQ(bus.GoalCounts(0, 0, 100.0), 371);  // floor(1.0 A / 2.69 mA)
  EXPECT_EQ(bus.GoalCounts(1, 0, 1.0), -static_cast<std::int16_t>(std::lround(2 * counts)));
  EXPECT_EQ(bus.GoalCounts(1, 1, 100.0), m.current_limit);  // the model's limit
  EXPECT_EQ(bus.GoalCounts(1, 1, std::nan("")), 0);
  EXPECT_FALSE(bus.health(0).ok);  // not set up
  EXPECT_EQ(bus.state(1), HandBus::State::kIdle);
  // The budget for 8 servos: sync write 38 bytes, sync read 22, answers 8 x 21: 228 bytes,
  // 760 us at 3 Mbaud (return delay 0).
  EXPECT_EQ(bus.CycleWireTime(8), std::chrono::microseconds(760));
  EXPECT_EQ(bus.CycleWireTime(2), std::chrono::microseconds(260));  // 20 + 16 + 42 bytes
}

}  // namespace
}  // namespace palm::bridge::dxl
