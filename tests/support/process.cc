#include "support/process.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

extern char** environ;

namespace palm::testing {
namespace {

// The children started and not yet reaped, for the terminate handler (lock-free: it may run
// while any lock is held). A test process that dies of an uncaught exception skips the Process
// destructors; its nodes (SCHED_FIFO in palm_faults) would run on as orphans, loading the machine
// for every later test: the handler kills them first.
constexpr std::size_t kMaxLive = 512;
std::array<std::atomic<pid_t>, kMaxLive> g_live{};
std::terminate_handler g_previous = nullptr;

void Register(pid_t pid) {
  for (auto& slot : g_live) {
    pid_t empty = 0;
    if (slot.compare_exchange_strong(empty, pid)) return;
  }
}

void Unregister(pid_t pid) {
  for (auto& slot : g_live) {
    pid_t expected = pid;
    if (slot.compare_exchange_strong(expected, 0)) return;
  }
}

void KillChildrenThenTerminate() {
  for (auto& slot : g_live) {
    if (const pid_t pid = slot.load(); pid > 0) ::kill(pid, SIGKILL);
  }
  if (g_previous != nullptr) g_previous();
  std::abort();
}

void InstallTerminateHandler() {
  static std::once_flag once;
  std::call_once(once, [] { g_previous = std::set_terminate(KillChildrenThenTerminate); });
}

}  // namespace

Process Process::Start(const std::string& exe, const std::vector<std::string>& args,
                       const std::string& log_file) {
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(exe.c_str()));
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);

  // The test process that watches the nodes is not realtime: a node set at SCHED_FIFO starved its
  // observer for seconds on a loaded machine. Nodes a test starts run on the normal scheduler
  // unless the environment says otherwise (palm_faults measures with the nodes' default, -1).
  setenv("PALM_RT_PRIORITY", "0", /*overwrite=*/0);
  // The child reports a failed exec through this pipe (closed by a successful one).
  int report[2];
  if (::pipe2(report, O_CLOEXEC) != 0) {
    throw std::runtime_error("cannot start " + exe + ": pipe: " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(report[0]);
    ::close(report[1]);
    throw std::runtime_error("cannot start " + exe + ": fork: " + std::strerror(e));
  }
  if (pid == 0) {
    // The child of a multithreaded process: async-signal-safe calls only, no allocation. It dies
    // with its parent, whatever ends the parent (a heap corruption's abort, SIGKILL): a crashed
    // harness never leaves a node set running.
    int error = 0;
    if (::prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || ::getppid() != parent) {
      error = errno != 0 ? errno : ESRCH;
    } else {
      const int out = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
      const int in = ::open("/dev/null", O_RDONLY | O_CLOEXEC);
      if (out < 0 || in < 0 || ::dup2(out, STDOUT_FILENO) < 0 || ::dup2(out, STDERR_FILENO) < 0 ||
          ::dup2(in, STDIN_FILENO) < 0) {
        error = errno;
      } else {
        ::execve(exe.c_str(), argv.data(), environ);
        error = errno;
      }
    }
    [[maybe_unused]] const ssize_t n = ::write(report[1], &error, sizeof error);
    ::_exit(127);
  }
  ::close(report[1]);
  int error = 0;
  ssize_t got = -1;
  do {
    got = ::read(report[0], &error, sizeof error);
  } while (got < 0 && errno == EINTR);
  ::close(report[0]);
  if (got == static_cast<ssize_t>(sizeof error)) {
    ::waitpid(pid, nullptr, 0);
    throw std::runtime_error("cannot start " + exe + ": " + std::strerror(error));
  }
  InstallTerminateHandler();
  Register(pid);
  return Process(pid, log_file);
}

Process::Process(Process&& other) noexcept
    : pid_(std::exchange(other.pid_, -1)),
      exit_code_(other.exit_code_),
      log_file_(std::move(other.log_file_)) {}

Process& Process::operator=(Process&& other) noexcept {
  if (this != &other) {
    if (pid_ > 0 && Running()) {
      ::kill(pid_, SIGKILL);
      WaitFor(std::chrono::milliseconds(5000));
    }
    pid_ = std::exchange(other.pid_, -1);
    exit_code_ = other.exit_code_;
    log_file_ = std::move(other.log_file_);
  }
  return *this;
}

Process::~Process() {
  if (pid_ > 0 && Running()) {
    ::kill(pid_, SIGKILL);
    WaitFor(std::chrono::milliseconds(5000));
  }
}

std::string Process::Log() const {
  std::ifstream in(log_file_);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool Process::Running() {
  if (exit_code_ || pid_ <= 0) return false;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == 0) return true;
  if (r == pid_) {
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  } else {
    exit_code_ = -1;  // not our child any more
  }
  Unregister(pid_);
  return false;
}

std::optional<int> Process::WaitFor(std::chrono::milliseconds timeout) {
  WaitUntil([this] { return !Running(); }, timeout, std::chrono::milliseconds(2));
  return exit_code_;
}

void Process::Signal(int signal) {
  if (Running()) ::kill(pid_, signal);
}

int Process::Stop(std::chrono::milliseconds grace) {
  Signal(SIGTERM);
  if (auto code = WaitFor(grace)) return *code;
  Signal(SIGKILL);
  return WaitFor(std::chrono::milliseconds(5000)).value_or(-1);
}

int TestDomainId() {
  if (const char* d = std::getenv("PALM_TEST_DOMAIN"); d != nullptr && *d != '\0') {
    return std::atoi(d);
  }
  // A new id at each call too, for test binaries that run several cases in one process. Test
  // processes that run at once (ctest -j2) must not share an id: each id is claimed with a lock
  // file held until this process ends (the kernel releases it on any exit, SIGKILL included).
  static std::atomic<int> calls{0};
  const int start = static_cast<int>((::getpid() * 7 + calls++) % 200);
  for (int k = 0; k < 200; ++k) {
    const int id = 1 + (start + k) % 200;
    const std::string lock = (std::filesystem::temp_directory_path() /
                              ("palm_test_domain_" + std::to_string(id) + ".lock"))
                                 .string();
    const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0666);
    if (fd < 0) return id;
    if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return id;  // kept open: held until exit
    ::close(fd);
  }
  return 1 + start;
}

namespace {
// Every directory MakeTempDir made in this process, removed when the process ends (after its
// tests, failed ones too: their logs are in the test's output), unless PALM_KEEP_TEST_DIRS is set.
class TempDirs {
 public:
  void Add(const std::string& dir) {
    std::lock_guard lock(mutex_);
    dirs_.push_back(dir);
  }
  ~TempDirs() {
    if (std::getenv("PALM_KEEP_TEST_DIRS") != nullptr) return;
    for (const auto& d : dirs_) {
      std::error_code ec;
      std::filesystem::remove_all(d, ec);
    }
  }

 private:
  std::mutex mutex_;
  std::vector<std::string> dirs_;
};
TempDirs& MadeDirs() {
  static TempDirs dirs;
  return dirs;
}
}  // namespace

std::string MakeTempDir(const std::string& prefix) {
  std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "XXXXXX")).string();
  if (::mkdtemp(pattern.data()) == nullptr) {
    throw std::runtime_error("cannot create a temporary directory from " + pattern);
  }
  MadeDirs().Add(pattern);
  return pattern;
}

namespace {
std::vector<std::string> FastShmFiles() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind("fastrtps_", 0) == 0 || name.rfind("fast_datasharing", 0) == 0 ||
        name.rfind("sem.fastrtps_", 0) == 0) {
      out.push_back(e.path().string());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

ShmWatch::ShmWatch() : before_(FastShmFiles()) {}

std::vector<std::string> ShmWatch::NewSegments() const {
  std::vector<std::string> now = FastShmFiles(), added;
  std::set_difference(now.begin(), now.end(), before_.begin(), before_.end(),
                      std::back_inserter(added));
  return added;
}

void ShmWatch::Remove() const {
  for (const auto& f : NewSegments()) std::filesystem::remove(f);
}

}  // namespace palm::testing
