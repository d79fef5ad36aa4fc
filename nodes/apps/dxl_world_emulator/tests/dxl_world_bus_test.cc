// palm_dxl_world_emulator --bus-config: the eight servos of four fingers on one pty, each finger
// coupled to the world's finger of its id. The test stands in for palm_world (it writes each
// finger's JointState, in that finger's partition) and drives the bus through DynamixelBus: each
// finger's plant reads its own world joint angles back through its servos, and the goal currents
// each plant writes come out as that finger's FingerActuation. Every process is ended by PID.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "palm/plant/dynamixel_bus.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"
#include "support/process.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(DxlWorldBus, EveryFingerOfTheBusIsCoupledToItsWorldFinger) {
  const std::string dir = MakeTempDir("palm_dxl_world_bus");
  const std::string config = dir + "/bus.yaml";
  std::ofstream(config) << "port: /dev/null\nbaud: 3000000\nfingers:\n"
                        << "  - {finger: 0, ids: [1, 2], direction: [1, -1]}\n"
                        << "  - {finger: 1, ids: [3, 4], direction: [1, -1]}\n"
                        << "  - {finger: 2, ids: [5, 6], direction: [1, -1]}\n"
                        << "  - {finger: 3, ids: [7, 8], direction: [1, -1]}\n";
  const int domain = TestDomainId();
  Process emu = Process::Start(PALM_DXL_WORLD_EMULATOR_EXE,
                               {"--bus-config", config, "--config",
                                std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/hold_4f.yaml",
                                "--domain", std::to_string(domain), "--dds", "fastdds"},
                               dir + "/emulator.log");
  std::string pty;
  ASSERT_TRUE(WaitUntil(
      [&] {
        const std::string log = ReadFile(dir + "/emulator.log");
        const auto p = log.find("PTY "), e = log.find('\n', p == std::string::npos ? 0 : p);
        if (p == std::string::npos || e == std::string::npos) return false;
        pty = log.substr(p + 4, e - p - 4);
        return true;
      },
      10000ms))
      << ReadFile(dir + "/emulator.log");

  // The world's side: joint states in, actuations out.
  transport::ParticipantOptions po;
  po.backend = transport::Backend::kFastDds;
  po.domain_id = domain;
  po.name = "palm_test_world";
  auto participant = transport::Participant::Create(po);
  std::mutex m;
  std::map<std::uint32_t, msg::FingerActuation> actuation;
  auto reader = participant->CreateReader<msg::FingerActuation>(
      topics::kFingerActuation, topics::kMonitorProfile,
      {.on_data =
           [&](const msg::FingerActuation& a, const transport::SampleInfo&) {
             std::lock_guard lock(m);
             actuation[a.finger_id] = a;
           }},
      {.partition = topics::kEveryFingerPartition});
  std::vector<std::unique_ptr<transport::Writer<msg::JointState>>> joints;
  for (std::uint32_t k = 0; k < 4; ++k) {
    joints.push_back(participant->CreateWriter<msg::JointState>(
        topics::kJointState, topics::kCycleReliable, {},
        {.deadline_s = 0.001, .partition = topics::FingerPartition(k)}));
  }
  auto world_q = [](std::uint32_t k) {
    return std::array<double, 2>{0.1 * (k + 1), -0.05 * (k + 1)};
  };

  bridge::dxl::BusConfig bc = bridge::dxl::LoadBusConfig(config);
  bc.port = pty;
  bc.timeout_margin_us = 20000;  // a shared host: stalls are not missing servos
  bc.watchdog_ms = 500;
  bc.miss_limit = 50;
  const auto bus = plant::DynamixelBus::Open(bc, 1000000);  // a pty: the link's rate is moot
  std::vector<std::unique_ptr<plant::Plant>> plants;
  std::vector<msg::JointState> last(4);
  std::vector<int> states(4, 0);
  for (std::uint32_t k = 0; k < 4; ++k) {
    plants.push_back(bus->MakePlant(k));
    ASSERT_EQ(plants[k]->Configure(nullptr), plant::Status::kOk) << plants[k]->health().why;
    plant::Callbacks cb;
    cb.on_joints = [&, k](const msg::JointState& js) {
      std::lock_guard lock(m);
      last[k] = js;
      ++states[k];
    };
    ASSERT_EQ(plants[k]->Activate(cb), plant::Status::kOk) << plants[k]->health().why;
  }
  // The world writes each finger's joints; each plant writes torques of its own.
  std::uint64_t step = 0;
  const bool coupled = WaitUntil(
      [&] {
        ++step;
        for (std::uint32_t k = 0; k < 4; ++k) {
          msg::JointState js;
          js.finger_id = k;
          js.step = step;
          const auto q = world_q(k);
          js.position = {q[0], q[1]};
          (void)joints[k]->Write(js);  // a lost sample is sent again next round
          msg::FingerActuation a;
          a.finger_id = k;
          a.torque = {0.05 * (k + 1), -0.02 * (k + 1)};
          (void)plants[k]->Write(a);
        }
        std::lock_guard lock(m);
        for (std::uint32_t k = 0; k < 4; ++k) {
          const auto q = world_q(k);
          if (states[k] < 50 || std::abs(last[k].position[0] - q[0]) > 0.002 ||
              std::abs(last[k].position[1] - q[1]) > 0.002) {
            return false;
          }
          const auto it = actuation.find(k);
          if (it == actuation.end() || std::abs(it->second.torque[0] - 0.05 * (k + 1)) > 0.01 ||
              std::abs(it->second.torque[1] + 0.02 * (k + 1)) > 0.01) {
            return false;
          }
        }
        return true;
      },
      20000ms);
  {
    std::lock_guard lock(m);
    for (std::uint32_t k = 0; k < 4; ++k) {
      EXPECT_NEAR(last[k].position[0], world_q(k)[0], 0.002) << "finger " << k;
      EXPECT_NEAR(last[k].position[1], world_q(k)[1], 0.002) << "finger " << k;
      ASSERT_TRUE(actuation.count(k)) << "no actuation of finger " << k;
      EXPECT_NEAR(actuation[k].torque[0], 0.05 * (k + 1), 0.01) << "finger " << k;
      EXPECT_NEAR(actuation[k].torque[1], -0.02 * (k + 1), 0.01) << "finger " << k;
    }
  }
  EXPECT_TRUE(coupled) << ReadFile(dir + "/emulator.log");
  const plant::DynamixelBusStats st = bus->stats();  // all four cycling
  EXPECT_EQ(st.sync_writes, st.cycles);
  EXPECT_EQ(st.servos_last, 8u);
  for (auto& p : plants) EXPECT_EQ(p->Deactivate(), plant::Status::kOk);
  EXPECT_EQ(emu.Stop(5000ms), 0) << ReadFile(dir + "/emulator.log");
}

}  // namespace
}  // namespace palm::testing
