// The test-process helpers themselves: a test process that dies of an uncaught exception (which
// skips every destructor) still ends the processes it started.
#include "support/process.h"

#include <gtest/gtest.h>
#include <signal.h>

#include <cerrno>
#include <chrono>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

namespace palm::testing {
namespace {

using namespace std::chrono_literals;

// True when `pid` runs no more: gone, or a zombie waiting for its reaper.
bool Ended(pid_t pid) {
  if (::kill(pid, 0) != 0 && errno == ESRCH) return true;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string pid_field, comm, state;
  if (!(stat >> pid_field >> comm >> state)) return true;
  return state == "Z" || state == "X";
}

// Starts a 60 s sleep in a death test whose process then dies by `die`, and expects the sleep to
// end with it. The sleep holds the death test's pipe: if it outlives its parent, the death test
// itself returns only when the sleep ends.
void ExpectTheChildEndsWhenItsParentDies(void (*die)()) {
  const std::string dir = MakeTempDir("palm_process_test");
  const std::string pid_file = dir + "/pid";
  const auto start = std::chrono::steady_clock::now();
  EXPECT_DEATH(
      {
        Process sleeper = Process::Start("/bin/sleep", {"60"}, dir + "/sleep.log");
        std::ofstream(pid_file) << sleeper.pid() << std::endl;
        die();
      },
      "");
  const auto died_after = std::chrono::steady_clock::now() - start;
  pid_t pid = 0;
  std::ifstream(pid_file) >> pid;
  ASSERT_GT(pid, 0);
  EXPECT_LT(died_after, 30s) << "the child outlived the test process that died";
  const bool ended = WaitUntil([&] { return Ended(pid); }, 5000ms);
  if (!ended) ::kill(pid, SIGKILL);  // ends it either way
  EXPECT_TRUE(ended) << "the child outlived the test process that died";
  std::filesystem::remove_all(dir);
}

TEST(ProcessDeathTest, AnUncaughtExceptionStillEndsTheChildren) {
  ExpectTheChildEndsWhenItsParentDies([] { std::terminate(); });  // an exception escaping a test
}

// A harness that dies of a signal (palm_faults died once of a heap corruption: glibc's abort,
// which no terminate handler sees) ends its children too. Failed before the parent-death signal:
// the sleep outlived its parent (the death test then waited the sleep's 60 s for its pipe).
TEST(ProcessDeathTest, AChildDiesWithAParentThatAborts) {
  ExpectTheChildEndsWhenItsParentDies([] { std::abort(); });  // glibc on a corrupted heap
}

TEST(Process, AnExecutableThatCannotRunIsAClearError) {
  const std::string dir = MakeTempDir("palm_process_test");
  try {
    Process::Start(dir + "/no_such_program", {}, dir + "/log");
    FAIL() << "started";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("No such file"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace palm::testing
