#pragma once

// A benchmark's own child process: this executable again (/proc/self/exe) with other arguments,
// killed with the parent (PR_SET_PDEATHSIG), ended by PID when the Child goes out of scope
// (SIGTERM, then SIGKILL after 3 s).

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace palm::bench {

class Child {
 public:
  /// `parent_death_signal`: what the child gets if the parent dies first.
  explicit Child(std::vector<std::string> args, int parent_death_signal = SIGKILL) {
    std::vector<char*> argv;
    std::string self = "/proc/self/exe";
    argv.push_back(self.data());
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      prctl(PR_SET_PDEATHSIG, parent_death_signal);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  /// Sends SIGTERM (the destructor then waits for the exit): ending many children at once.
  void Terminate() {
    if (pid_ > 0) kill(pid_, SIGTERM);
  }
  ~Child() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    for (int i = 0; i < 300; ++i) {  // 3 s
      if (waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  pid_t pid() const { return pid_; }

 private:
  pid_t pid_ = -1;
};

}  // namespace palm::bench
