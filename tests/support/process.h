#pragma once

// Multi-process test helpers. Every process a test starts is ended by PID before the test returns
// (the destructor kills and reaps whatever is still running; a test process that dies of an
// uncaught exception kills them from its terminate handler), every wait has a bound, and every
// run picks a DDS domain id of its own.

#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace palm::testing {

class Process {
 public:
  /// Starts `exe` with `args`, its stdout and stderr appended to `log_file`. Throws
  /// std::runtime_error when the process cannot be started. The process dies (SIGKILL) when the
  /// thread that started it ends (PR_SET_PDEATHSIG): a test process that crashes, of anything,
  /// takes its children with it. Start processes from the test's main thread.
  static Process Start(const std::string& exe, const std::vector<std::string>& args,
                       const std::string& log_file);

  Process(Process&& other) noexcept;
  Process& operator=(Process&& other) noexcept;
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;
  /// Kills (SIGKILL) and reaps the process if it still runs.
  ~Process();

  pid_t pid() const { return pid_; }
  const std::string& log_file() const { return log_file_; }
  /// The log written so far.
  std::string Log() const;

  /// Waits at most `timeout` for the process to exit. Returns its exit code (128 + signal number
  /// when a signal ended it), or nullopt if it still runs.
  std::optional<int> WaitFor(std::chrono::milliseconds timeout);
  /// True while the process runs (reaps it if it has exited).
  bool Running();
  /// Sends a signal to the process (by PID).
  void Signal(int signal);
  /// SIGTERM, then SIGKILL after `grace`; returns the exit code.
  int Stop(std::chrono::milliseconds grace = std::chrono::milliseconds(3000));

 private:
  Process(pid_t pid, std::string log_file) : pid_(pid), log_file_(std::move(log_file)) {}
  pid_t pid_ = -1;
  std::optional<int> exit_code_;
  std::string log_file_;
};

/// A DDS domain id for this test: $PALM_TEST_DOMAIN when set, else one derived from the process id
/// and a per-process call count, in 1..200 (both vendors accept up to 230), so that parallel test
/// processes and successive tests of one process stay apart.
int TestDomainId();

/// A fresh directory under the system temporary directory, for a test's logs; removed with
/// everything in it when the process ends (PALM_KEEP_TEST_DIRS=1 keeps them).
std::string MakeTempDir(const std::string& prefix);

/// Lists Fast DDS shared-memory files (/dev/shm/fastrtps_*, fast_datasharing_*) that appear
/// between construction and NewSegments(); Remove() deletes exactly those.
class ShmWatch {
 public:
  ShmWatch();
  std::vector<std::string> NewSegments() const;
  void Remove() const;

 private:
  std::vector<std::string> before_;
};

/// Waits until `condition()` holds or `timeout` passes; returns the last value of condition().
template <class F>
bool WaitUntil(F&& condition, std::chrono::milliseconds timeout,
               std::chrono::milliseconds poll = std::chrono::milliseconds(5));

}  // namespace palm::testing

#include <thread>

template <class F>
bool palm::testing::WaitUntil(F&& condition, std::chrono::milliseconds timeout,
                              std::chrono::milliseconds poll) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (!condition()) {
    if (std::chrono::steady_clock::now() >= end) return condition();
    std::this_thread::sleep_for(poll);
  }
  return true;
}
