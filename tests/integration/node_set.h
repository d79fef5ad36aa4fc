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
#include "support/json.h"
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
  /// A finger host running `ids` (palm_finger --id 0,1,...), or the fingers listed in `file` when
  /// `ids` is empty (palm_finger --fingers FILE; SIGHUP re-reads it).
  Process& StartFingerHost(const std::string& name, const std::vector<std::uint32_t>& ids,
                           const std::string& dds, const std::vector<std::string>& extra = {},
                           const std::string& file = "");
  Process& Get(const std::string& name) { return *nodes_.at(name); }
  /// The end-of-run report (JSON, `--report`) of node `name`: a node still running is stopped
  /// first (SIGTERM, then SIGKILL after 10 s), by PID. Throws std::runtime_error when the node
  /// wrote none (it crashed, or it was killed) and std::out_of_range for an unknown name. A node
  /// started as a finger host writes one report per finger, `Report(name, id)`.
  Json Report(const std::string& name);
  Json Report(const std::string& name, std::uint32_t finger);
  /// Flags every node started from now on gets too (e.g. {"--security", DIR}).
  void AddCommonFlags(const std::vector<std::string>& flags) {
    common_.insert(common_.end(), flags.begin(), flags.end());
  }
  /// Every node's log, for failure messages.
  std::string Logs() const;
  const std::string& dir() const { return dir_; }

 private:
  Process& Start(const std::string& name, const std::string& exe, std::vector<std::string> args);
  std::string scenario_, clock_, dir_;
  int domain_;
  std::vector<std::string> common_;
  std::map<std::string, std::unique_ptr<Process>> nodes_;
};

/// Watches the node set from the test process (Cyclone, monitor QoS; the hot-standby streams
/// with EXCLUSIVE ownership, so it sees the owner's samples).
class Observer {
 public:
  /// `exclusive_deadline_s` > 0: the command and wrench readers request that DEADLINE (at most the
  /// writers' offer), so that ownership passes at the observer when the fingers' and the
  /// coordinators' readers pass it, not only at the owner's liveliness lease.
  /// `security`: the observer's DDS-Security identity (e.g. a deployment's "monitor"), and
  /// `backend` its vendor (a secured node set talks to its own vendor only).
  explicit Observer(int domain, double exclusive_deadline_s = 0.0,
                    transport::SecurityOptions security = {},
                    transport::Backend backend = transport::Backend::kCyclone);

  /// A change of the replica whose samples arrive on a hot-standby stream.
  struct OwnerChange {
    std::uint32_t from = 0, to = 0;
    Clock::time_point last_from, first_to;  // the old owner's last sample, the new one's first
  };
  /// Owner changes of finger `id`'s commands, and of the wrench.
  std::vector<OwnerChange> CommandOwners(std::uint32_t id) const;
  std::vector<OwnerChange> WrenchOwners() const;
  /// The replica of the newest wrench (0 before the first).
  std::uint32_t WrenchReplica() const;
  /// Every command of finger `id` received, with its arrival.
  std::vector<std::pair<Clock::time_point, msg::FingerCommand>> Commands(std::uint32_t id) const;

  struct FingerLog {
    std::optional<Clock::time_point> first_command, last_command;
    msg::FingerCommand command;  // newest
    msg::FingerState state;      // newest
    std::optional<Clock::time_point> last_state;
  };
  FingerLog Finger(std::uint32_t id) const;
  msg::ObjectState Object() const;
  /// The newest health report (palm/diagnostics) of node `node` (e.g. "palm_coordinator"), if any.
  std::optional<msg::NodeDiagnostics> Diagnostics(const std::string& node) const;
  std::uint64_t object_samples() const;
  /// Forgets what was seen of one finger (e.g. before a restart).
  void Reset(std::uint32_t id);

 private:
  struct Owners {
    std::uint32_t owner = 0;
    bool any = false;
    Clock::time_point last;
    std::vector<OwnerChange> changes;
    void Note(std::uint32_t replica, Clock::time_point now);
  };
  mutable std::mutex mutex_;
  std::map<std::uint32_t, FingerLog> fingers_;
  std::map<std::uint32_t, Owners> command_owners_;
  std::map<std::uint32_t, std::vector<std::pair<Clock::time_point, msg::FingerCommand>>>
      commands_of_;
  std::map<std::string, msg::NodeDiagnostics> diagnostics_;
  Owners wrench_owners_;
  msg::ObjectState object_;
  std::uint64_t object_samples_ = 0;
  std::unique_ptr<transport::Participant> participant_;
  std::shared_ptr<void> commands_, states_, objects_, wrenches_, health_;
};

/// The first change of owner of a finger's command stream from replica `from` to `to` whose first
/// sample arrived after `since`, measured by the commands' steps (the observer's arrival times
/// carry its own scheduling; the steps do not): the commanded force's jump across the change, and
/// what the state explains, the owner's own largest force change over as many steps, in the 200
/// steps (1 s at 200 Hz) before the change.
struct Takeover {
  std::uint64_t gap_steps = 0;  // the new owner's first step minus the old one's last
  double jump = 0.0;            // |force of the first new sample - force of the last old one| [N]
  double explained = 0.0;       // the old owner's largest change over gap_steps [N]
};
std::optional<Takeover> MeasureTakeover(
    const std::vector<std::pair<Clock::time_point, msg::FingerCommand>>& commands,
    std::uint32_t from, std::uint32_t to, Clock::time_point since);

/// The object-state columns (x, y, theta, vx, vy, omega) of a recording, one row per step.
std::vector<std::vector<double>> ReadObjectTrajectory(const std::string& csv);

/// The last line of a node's output that starts with '{' (the world's JSON summary), or "".
std::string LastJsonLine(const std::string& text);

/// Runs `scenario` in one process (palm_run), recorded to DIR/inprocess.csv; a failed run is a
/// fatal gtest failure.
void RecordInProcess(const std::string& scenario, const std::string& dir);
/// The largest difference of the object's state between two recordings over every step (both
/// must have the same steps: a gtest failure and infinity otherwise, or when they are empty).
double LargestStateDifference(const std::string& expected_csv, const std::string& actual_csv);

/// True once the observer saw `seconds` of the object held at 200 Hz (60 s bound).
bool HeldFor(const Observer& o, double seconds);
/// The world ran to its end (90 s bound) and did not drop the object (gtest assertions).
void ExpectWorldNotDropped(NodeSet& nodes);

}  // namespace palm::testing
