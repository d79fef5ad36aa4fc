// Start-up of every node executable: config files read with a size limit and without blocking
// (/dev/zero, a FIFO, a 1 GB file refused at once), numeric flags refused outside their range
// (no wrap), and SIGTERM at any moment of start-up ends the node promptly. Every process is
// ended by PID; nodes that reach DDS use a domain id of this test process and 127.0.0.1 only.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <thread>

#include "palm/messages.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"
#include "support/process.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

const std::string kHold = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/hold_4f.yaml";

struct Exe {
  const char* name;
  const char* path;
  std::vector<std::string> args;  // before --config
  const char* config_flag;
  bool dds = true;  // takes the node options (--domain, ...)
};

const std::vector<Exe>& Executables() {
  static const std::vector<Exe> exes = {
      {"world", PALM_WORLD_EXE, {}, "--config"},
      {"planner", PALM_PLANNER_EXE, {}, "--config"},
      {"coordinator", PALM_COORDINATOR_EXE, {}, "--config"},
      {"finger", PALM_FINGER_EXE, {"--id", "0"}, "--config"},
      {"run", PALM_RUN_EXE, {"--quiet"}, "--scenario", false},
  };
  return exes;
}

class Startup : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("palm_startup_");
    domain_ = TestDomainId();
  }
  void TearDown() override {
    EXPECT_TRUE(shm_.NewSegments().empty()) << "shared-memory segments were left behind";
    shm_.Remove();
    if (!HasFailure()) std::filesystem::remove_all(dir_);
  }
  // Runs `exe` with `args` and returns its exit code, which must come within `bound`.
  int RunBounded(const Exe& exe, std::vector<std::string> args, std::string* log,
                 std::chrono::milliseconds bound = 5000ms) {
    static int n = 0;
    args.insert(args.begin(), exe.args.begin(), exe.args.end());
    Process p =
        Process::Start(exe.path, args, dir_ + "/" + exe.name + std::to_string(n++) + ".log");
    const auto code = p.WaitFor(bound);
    *log = p.Log();
    EXPECT_TRUE(code.has_value()) << exe.name << " did not end within " << bound.count() << " ms:\n"
                                  << *log;
    return code.value_or(-1);
  }
  std::string dir_;
  int domain_ = 0;
  ShmWatch shm_;
};

TEST_F(Startup, ConfigsThatAreNotRegularFilesOrTooLargeAreRefusedAtOnce) {
  const std::string fifo = dir_ + "/fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  const std::string huge = dir_ + "/huge.yaml";  // 1 GB, sparse
  { std::ofstream(huge) << "duration: 1\n"; }
  std::filesystem::resize_file(huge, 1ull << 30);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"/dev/zero", "/dev/zero: is a character device, not a regular file"},
      {fifo, fifo + ": is a FIFO, not a regular file"},
      {huge, huge + ": 1073741824 bytes, more than the limit of 1048576 bytes"},
  };
  for (const Exe& exe : Executables()) {
    for (const auto& [path, message] : cases) {
      std::string log;
      const auto start = Clock::now();
      std::vector<std::string> args = {exe.config_flag, path};
      if (exe.dds) args.insert(args.end(), {"--domain", std::to_string(domain_)});
      EXPECT_EQ(RunBounded(exe, args, &log), 2) << exe.name << " " << path << "\n" << log;
      EXPECT_NE(log.find(message), std::string::npos) << exe.name << "\n" << log;
      EXPECT_LT(Clock::now() - start, 2s) << exe.name << " " << path;
    }
  }
  // A QoS file is read by the vendor: checked the same way before.
  std::string log;
  EXPECT_EQ(RunBounded(Executables()[0], {"--config", kHold, "--qos", "/dev/zero"}, &log), 2);
  EXPECT_NE(log.find("/dev/zero: is a character device"), std::string::npos) << log;
}

TEST_F(Startup, NumericFlagsOutsideTheirRangeAreRefusedWithoutWrapping) {
  const Exe& world = Executables()[0];
  const Exe finger{"finger", PALM_FINGER_EXE, {}, "--config"};
  const struct {
    const Exe* exe;
    std::vector<std::string> args;
    const char* message;
  } cases[] = {
      {&finger, {"--id", "4294967296"}, "--id: 4294967296 is outside [0, 65535]"},
      {&finger,
       {"--id", "0", "--safe-after", "99999999999"},
       "--safe-after: 99999999999 is outside [1, 100]"},
      {&world, {"--domain", "99999999999"}, "--domain: 99999999999 is outside [0, 230]"},
      {&world, {"--start-timeout", "-1"}, "--start-timeout: -1 is outside [0.1, 3600]"},
      {&world, {"--steps", "-5"}, "--steps: -5 is outside [1, "},
      {&world, {"--period", "10"}, "--period: 10 is outside [0.0001, 1]"},
      {&world, {"--deadline-periods", "1e300"}, "--deadline-periods: 1e300 is outside [1, 1000]"},
  };
  for (const auto& c : cases) {
    std::vector<std::string> args = c.args;
    args.insert(args.end(), {"--config", kHold});
    std::string log;
    EXPECT_EQ(RunBounded(*c.exe, args, &log, 3000ms), 2) << log;
    EXPECT_NE(log.find(c.message), std::string::npos) << log;
  }
}

// palm_run's own limits: --fingers takes what its help says (1..16, the world's most fingers) and
// a recording that cannot be written (a full disk: /dev/full) fails the run with status 1.
TEST_F(Startup, PalmRunTakesTheFingersItsHelpSaysAndFailsOnARecordItCannotWrite) {
  const Exe& run = Executables()[4];
  ASSERT_STREQ(run.name, "run");
  std::string log;
  EXPECT_EQ(RunBounded(run, {"--help"}, &log), 0) << log;
  EXPECT_NE(log.find("evenly spaced fingers, 1..16"), std::string::npos) << log;
  EXPECT_EQ(RunBounded(run, {"--scenario", kHold, "--fingers", "16"}, &log, 60000ms), 0) << log;
  EXPECT_EQ(RunBounded(run, {"--scenario", kHold, "--fingers", "17"}, &log), 2) << log;
  EXPECT_EQ(RunBounded(run, {"--scenario", kHold, "--record", "/dev/full"}, &log, 60000ms), 1)
      << log;
  EXPECT_NE(log.find("/dev/full: writing the recording failed"), std::string::npos) << log;
  const std::string csv = dir_ + "/run.csv";
  EXPECT_EQ(RunBounded(run, {"--scenario", kHold, "--record", csv}, &log, 60000ms), 0) << log;
  EXPECT_GT(std::filesystem::file_size(csv), 0u);
}

// Each node alone (its peers never come): SIGTERM once it is up ends it with status 0; SIGTERM
// at any moment of its start-up ends it within the stop bound (0, or 143 before its handler).
TEST_F(Startup, SigtermDuringStartUpEndsEveryNodePromptly) {
  // A node is up once a reader of this test matched its first output stream's writer (made as the
  // node waits for its peers): the world's object state, the planner's wrench, the coordinator's
  // grasp feasibility, the finger's descriptor.
  transport::ParticipantOptions po;
  po.backend = transport::Backend::kCyclone;
  po.domain_id = domain_;
  po.name = "palm_test_startup";
  auto participant = transport::Participant::Create(po);
  const transport::EndpointOptions every_finger{.partition = topics::kEveryFingerPartition};
  std::unique_ptr<transport::Reader<msg::ObjectState>> objects =
      participant->CreateReader<msg::ObjectState>(topics::kObjectState, topics::kMonitorProfile,
                                                  {});
  std::unique_ptr<transport::Reader<msg::WrenchCommand>> wrenches =
      participant->CreateReader<msg::WrenchCommand>(topics::kWrench,
                                                    topics::kMonitorExclusiveProfile, {});
  std::unique_ptr<transport::Reader<msg::GraspFeasibility>> feasibility =
      participant->CreateReader<msg::GraspFeasibility>(topics::kGraspFeasibility,
                                                       topics::kMonitorExclusiveProfile, {});
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptors =
      participant->CreateReader<msg::FingerDescriptor>(
          topics::kFingerDescriptor, topics::kDescriptorProfile, {}, every_finger);
  const struct {
    const Exe* exe;
    std::function<int()> matched;  // writers of its first output stream that the test matched
  } nodes[] = {{&Executables()[0], [&] { return objects->matched(); }},
               {&Executables()[1], [&] { return wrenches->matched(); }},
               {&Executables()[2], [&] { return feasibility->matched(); }},
               {&Executables()[3], [&] { return descriptors->matched(); }}};
  int n = 0;
  for (const auto& node : nodes) {
    for (int delay_ms : {-1, 0, 30, 120, 300}) {
      std::vector<std::string> args = node.exe->args;
      args.insert(args.end(), {"--config", kHold, "--domain", std::to_string(domain_), "--clock",
                               "realtime", "--dds", n % 2 == 0 ? "fastdds" : "cyclone"});
      Process p = Process::Start(node.exe->path, args,
                                 dir_ + "/" + node.exe->name + std::to_string(n++) + ".log");
      if (delay_ms < 0) {
        ASSERT_TRUE(WaitUntil([&] { return node.matched() >= 1; }, 20s)) << p.Log();
      } else {
        std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
      }
      const auto signalled = Clock::now();
      p.Signal(SIGTERM);
      const auto code = p.WaitFor(7s);
      ASSERT_TRUE(code.has_value()) << node.exe->name << " ignored SIGTERM\n" << p.Log();
      const double took = std::chrono::duration<double>(Clock::now() - signalled).count();
      if (delay_ms < 0) {
        EXPECT_EQ(*code, 0) << node.exe->name << "\n" << p.Log();
        EXPECT_LT(took, 3.0) << node.exe->name;
      } else {
        EXPECT_TRUE(*code == 0 || *code == 128 + SIGTERM)
            << node.exe->name << " after " << delay_ms << " ms: " << *code << "\n"
            << p.Log();
      }
      std::printf("[ measure  ] %s, SIGTERM %s: ended after %.3f s with %d\n", node.exe->name,
                  delay_ms < 0 ? "once up" : (std::to_string(delay_ms) + " ms after start").c_str(),
                  took, *code);
    }
  }
}

}  // namespace
}  // namespace palm::testing
