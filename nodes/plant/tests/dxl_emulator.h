#pragma once

// palm_dxl_emulator as a child process of a test: started with `args`, its pty read from the
// "PTY <path>" line of its log, stopped by PID when the object goes.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "support/process.h"

namespace palm::plant::testing {

inline std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

struct Emulator {
  explicit Emulator(std::vector<std::string> args) {
    using namespace std::chrono_literals;
    dir = palm::testing::MakeTempDir("palm_dxl_plant");
    proc.emplace(palm::testing::Process::Start(PALM_DXL_EMULATOR, args, dir + "/emulator.log"));
    EXPECT_TRUE(palm::testing::WaitUntil(
        [&] {
          const std::string log = ReadFile(dir + "/emulator.log");
          const auto p = log.find("PTY "), e = log.find('\n', p == std::string::npos ? 0 : p);
          if (p == std::string::npos || e == std::string::npos) return false;
          path = log.substr(p + 4, e - p - 4);
          return true;
        },
        5000ms));
  }
  ~Emulator() { Stop(); }
  /// SIGTERM (then SIGKILL after 2 s); the log then holds the emulator's counts.
  void Stop() {
    if (proc && proc->Running()) proc->Stop(std::chrono::milliseconds(2000));
  }
  std::string log() const { return ReadFile(dir + "/emulator.log"); }
  std::string dir, path;
  std::optional<palm::testing::Process> proc;
};

}  // namespace palm::plant::testing
