#pragma once

// A palm node set for multi-process tests: each node its own process, started and ended by PID,
// its log in the test's directory; and an observer participant in the test process that records
// what crosses the wire (commands, finger states, object states) with arrival times.

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "palm/messages.h"
#include "palm/transport/transport.h"
#include "support/process.h"

namespace palm::testing {

using Clock = std::chrono::steady_clock;

class NodeSet {
 public:
  /// Nodes of `scenario` on `domain`, with `clock` (lockstep|realtime); logs go to `dir`.
  NodeSet(std::string scenario, int domain, std::string clock, std::string dir);
  ~NodeSet();  // stops every node still running (SIGTERM, then SIGKILL), by PID

  Process& StartWorld(const std::string& dds, const std::vector<std::string>& extra = {});
  /// `extra`: more flags for the node (e.g. a replica's strength); `name` keys Get() and the log.
  Process& StartPlanner(const std::string& dds, const std::string& name = "planner",
                        const std::vector<std::string>& extra = {});
  Process& StartCoordinator(const std::string& dds, const std::string& name = "coordinator",
                            const std::vector<std::string>& extra = {});
  /// `name` empty: "finger<id>".
  Process& StartFinger(std::uint32_t id, const std::string& dds,
                       const std::vector<std::string>& extra = {}, const std::string& name = "");
  Process& Get(const std::string& name) { return *nodes_.at(name); }
  /// Every node's log, for failure messages.
  std::string Logs() const;
  const std::string& dir() const { return dir_; }

 private:
  Process& Start(const std::string& name, const std::string& exe,
                 std::vector<std::string> args);
  std::string scenario_, clock_, dir_;
  int domain_;
  std::map<std::string, std::unique_ptr<Process>> nodes_;
};

/// Watches the node set from the test process (Cyclone, monitor QoS).
class Observer {
 public:
  explicit Observer(int domain);

  struct FingerLog {
    std::optional<Clock::time_point> first_command, last_command;
    msg::FingerCommand command;  // newest
    msg::FingerState state;      // newest
    std::optional<Clock::time_point> last_state;
  };
  FingerLog Finger(std::uint32_t id) const;
  msg::ObjectState Object() const;
  std::uint64_t object_samples() const;
  /// Forgets what was seen of one finger (e.g. before a restart).
  void Reset(std::uint32_t id);

 private:
  mutable std::mutex mutex_;
  std::map<std::uint32_t, FingerLog> fingers_;
  msg::ObjectState object_;
  std::uint64_t object_samples_ = 0;
  std::unique_ptr<transport::Participant> participant_;
  std::shared_ptr<void> commands_, states_, objects_;
};

/// The object-state columns (x, y, theta, vx, vy, omega) of a recording, one row per step.
std::vector<std::vector<double>> ReadObjectTrajectory(const std::string& csv);

/// The last line of a node's output that starts with '{' (the world's JSON summary), or "".
std::string LastJsonLine(const std::string& text);

}  // namespace palm::testing
