#pragma once

// What every palm node executable shares: its command line, logging with the node's name, stop on
// SIGINT/SIGTERM, loop timing statistics, the deadline derived from the control period, the check
// of incoming samples, and the diagnostics it publishes.

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "palm/common/flags.h"
#include "palm/messages.h"
#include "palm/transport/transport.h"

namespace palm::node {

enum class Clock { kLockstep, kRealtime };

/// The options every node takes. Node-specific ones are added with Flags::Add.
struct NodeOptions {
  std::string name;    // node name: log prefix, participant name, diagnostics key
  std::string config;  // scenario file (required)
  transport::Backend backend = transport::Backend::kFastDds;
  int domain_id = 0;                 // DDS domain id
  std::string network = "loopback";  // network profile (transport::ParticipantOptions::network)
  std::vector<std::string> peers;    // unicast: discovery peers (IPv4); empty: 127.0.0.1
  std::string qos_file;              // QoS profiles; empty: <share dir>/dds/palm_qos.xml
  std::string share_dir;             // palm's shared files; empty: transport::FindShareDir()
  Clock clock = Clock::kLockstep;
  double period_s = 0.0;  // control period; 0: the scenario's time step
  double deadline_periods =
      10;                    // DEADLINE = max(deadline_periods * period, 50 ms); see DeadlineFor
  bool best_effort = false;  // per-cycle streams best-effort (realtime only) instead of reliable
  int rt_priority = -1;      // SCHED_FIFO priority; -1: the node's default (realtime.h), 0: off
  std::string cpus;          // --cpus: CPU list or "auto" (realtime.h ParseCpus); "": unbound
  int replica =
      -1;  // hot standby: ownership strength of the node's exclusive streams; -1: profile's
  std::string security_dir;  // DDS-Security: a directory of deploy/security/make_pki.sh; "": off
  bool statistics = false;   // Fast DDS: the statistics writers on (Fast DDS Monitor)
  std::string report;        // --report: the end-of-run report (JSON) goes to this file; "": none
};

/// The node's DDS-Security identity in its --security directory: its name without "palm_" and
/// without a replica's "_r<N>" ("palm_finger_2" -> "finger_2", "palm_coordinator_r2" ->
/// "coordinator"): every replica of a role shares the role's identity.
std::string SecurityIdentity(const std::string& node_name);

/// palm's command-line parser (palm/common/flags.h) with the options every node takes.
class Flags : public core::Flags {
 public:
  using core::Flags::Flags;
  /// Adds the flags of NodeOptions (--config is required).
  void AddNodeOptions(NodeOptions* options);
  /// Adds --replica N (hot standby; the planner's and the coordinator's).
  void AddReplicaOption(NodeOptions* options);
};
using core::ParseCount;
using core::ParseDouble;
using core::ParseDoubleIn;
using core::ParseInt;

/// Log lines "<seconds> [node] message" on stderr.
void SetLogName(const std::string& name);
/// The name of the log lines of the calling thread only, in place of the process's (a finger
/// host's fingers: each finger's cycle thread logs as that finger); "" gives the process's back.
void SetThreadLogName(const std::string& name);
void Log(const char* format, ...) __attribute__((format(printf, 1, 2)));

/// True once SIGINT or SIGTERM arrived (after InstallStopHandlers()). Nodes wait with bounded
/// timeouts and check it between waits.
void InstallStopHandlers();
bool StopRequested();

/// A finger host re-reads its finger list on SIGHUP: after InstallReloadHandler(), true once per
/// SIGHUP that arrived since the last call.
void InstallReloadHandler();
bool TakeReloadRequest();

/// The shortest DEADLINE of per-cycle streams. Calibrated on this project's 2-vCPU VMs: a thread
/// sleeping for 5 ms wakes up more than 25 ms late in 1% of cycles (49 ms at worst, measured with
/// an idle machine), and a cycle crosses four processes; a shorter deadline raises false misses in
/// a healthy run (Fast DDS 2.9 also fires up to ~1 ms early).
inline constexpr double kMinDeadline = 0.05;
/// In lockstep the deadline only counts misses (diagnostics, monitoring tools): no lockstep node
/// decides anything on it (kLockstepStallLimit).
inline constexpr double kLockstepMinDeadline = 0.2;

/// How long a lockstep node waits for the inputs of a step from a finger (or a planner) that is
/// still a member before it steps on without them. Lockstep is deterministic: no wall-clock bound
/// shorter than a node's liveliness decides what a step uses. A finger that dies leaves at its
/// lease (DDS ends its instances, 0.5-1 s) and is not waited for from then on; this bound is only
/// for a member that is heard (its participant alive) but does not answer.
inline constexpr double kLockstepStallLimit = 5.0;

/// The DEADLINE of per-cycle streams for a control period.
inline double DeadlineFor(const NodeOptions& o, double period_s) {
  const double d = std::max({o.deadline_periods * period_s, period_s + 0.003, kMinDeadline});
  return o.clock == Clock::kLockstep ? std::max(d, kLockstepMinDeadline) : d;
}

/// True when every floating-point field of a message is finite.
template <class M>
bool AllFinite(const M& m) {
  bool ok = true;
  msg::ForEachField(m, [&](const char*, const auto& v) {
    using V = std::decay_t<decltype(v)>;
    if constexpr (std::is_floating_point_v<V>) {
      ok = ok && std::isfinite(v);
    } else if constexpr (std::is_same_v<V, msg::Vec2> || std::is_same_v<V, msg::Array5> ||
                         std::is_same_v<V, msg::Polygon32> || std::is_same_v<V, msg::Array16>) {
      for (double x : v) ok = ok && std::isfinite(x);
    }
  });
  return ok;
}

/// Durations of the node's cycles; Percentiles() over the last kWindow cycles.
class LoopStats {
 public:
  static constexpr std::size_t kWindow = 4096;
  LoopStats();
  void Add(double seconds);
  std::uint64_t count() const { return count_; }
  /// p50, p99 and max of the window (zeros before the first cycle). Not for the hot path.
  void Percentiles(double* p50, double* p99, double* max) const;

 private:
  std::vector<double> ring_;
  mutable std::vector<double> scratch_;
  std::uint64_t count_ = 0;
};

/// Why an input was refused: a name that stays when a log line is reworded (the end-of-run
/// report's `refused_by` counts refusals per topic and reason).
enum class Refusal : std::uint8_t {
  kNonFinite,         // a value NaN or infinite
  kOutOfRange,        // a value outside its field's physical range
  kNoSuchFinger,      // a finger id the node does not know
  kOtherPartition,    // another finger's sample in a finger's own partition
  kBadDescriptor,     // a descriptor its validation refuses
  kNoIncarnation,     // a descriptor without an incarnation
  kIdHeld,            // a finger id another live incarnation holds
  kOtherIncarnation,  // a state or actuation of an incarnation that does not hold the id
};
const char* ToString(Refusal r);  // "non_finite", "out_of_range", ...

/// Counters a node reports; safe to bump from listener threads.
struct Counters {
  std::atomic<std::uint64_t> deadline_missed{0};
  std::atomic<std::uint64_t> offered_deadline_missed{0};
  std::atomic<std::uint64_t> rejected{0};        // samples the node's listeners refused
  std::atomic<std::uint64_t> stage_rejected{0};  // inputs the node's stage refused (its own count)
  std::atomic<std::uint64_t> incompatible_qos{0};
  std::atomic<std::uint64_t> received{
      0};  // samples delivered to the node's readers (Runtime::Reader)
  std::atomic<std::uint64_t> write_failures{0};  // writes and disposals the middleware failed
  std::atomic<std::uint32_t> live_fingers{0};

  /// Every refusal, the listeners' and the stage's: they refuse different samples, so the sum.
  std::uint64_t rejected_total() const { return rejected + stage_rejected; }

  /// Adds the change of a requested / offered deadline-missed status.
  void AddMissed(const transport::StatusCount& c) { deadline_missed += Increase(c); }
  void AddOfferedMissed(const transport::StatusCount& c) { offered_deadline_missed += Increase(c); }

  /// Counts one refusal of a sample of `topic` (a string that outlives the counters: a topic
  /// constant) for `why` in `rejected` and per topic and reason; returns how many of that topic and
  /// reason so far. Safe from any thread (Refuse calls it).
  std::uint64_t CountRefusal(const char* topic, Refusal why);
  /// Counts one refusal message of `format` (a string constant, Refuse's): how many so far, for
  /// the log's throttle.
  std::uint64_t CountMessage(const char* format);
  /// Counts one event of the node's own (`name` a string constant, e.g. "reannouncements"):
  /// what a test or a benchmark reads from the end-of-run report's `events`. Safe from any thread;
  /// not for the cycle of every step (it takes a lock).
  void CountEvent(const char* name);
  /// The counts so far, by topic then reason's name / by event name.
  std::map<std::string, std::map<std::string, std::uint64_t>> refusals() const;
  std::map<std::string, std::uint64_t> events() const;

 private:
  static std::uint64_t Increase(const transport::StatusCount& c) {
    return static_cast<std::uint64_t>(std::max(0, c.change));
  }
  mutable std::mutex tally_mutex_;
  std::map<std::pair<std::string, Refusal>, std::uint64_t> refusals_;  // under tally_mutex_
  std::map<std::string, std::uint64_t> events_;                        // under tally_mutex_
  std::map<const char*, std::uint64_t> messages_;                      // under tally_mutex_
};

/// Counts a refused sample of `topic` for `why` (Counters::CountRefusal) and says why on the log:
/// the first 10 of each message (its format) for these counters, then every 1000th (a flood of bad
/// samples must not flood the log, nor hide another kind of refusal of the same topic and reason,
/// another node's or another finger's in a finger host). Safe from listener threads.
void Refuse(Counters& counters, const char* topic, Refusal why, const char* format, ...)
    __attribute__((format(printf, 4, 5)));

/// The finger set's changes as the discovery callbacks see them (descriptors announced, fingers
/// leaving, dying or refused), kept until the node's own thread applies them between cycles with
/// Take(). A finger is a member from its first announcement until its removal; removing a member
/// logs "finger N out: why" once, and an announcement after a removal makes it a member again.
/// Safe from listener threads.
class FingerInbox {
 public:
  struct Changes {
    std::map<std::uint32_t, msg::FingerDescriptor> announced;  // newest descriptor of each id
    std::set<std::uint32_t> removed;
  };
  void Announce(const msg::FingerDescriptor& d);
  /// Returns true when `id` was a member (and is no longer).
  bool Remove(std::uint32_t id, const char* why);
  /// Forgets a member without a removal to apply (its descriptor was refused).
  void Forget(std::uint32_t id);
  /// The changes since the last call, in the order: removals first, then announcements.
  Changes Take();
  bool IsMember(std::uint32_t id) const;

 private:
  mutable std::mutex mutex_;
  std::set<std::uint32_t> members_;
  Changes pending_;
};

/// A node's input streams, for its diagnostics (NodeDiagnostics.stream_*): per stream (a topic,
/// and a finger on a per-finger topic) the samples of the current report window, their latency
/// (the writer's stamp to receipt) and the requested deadlines missed since the start. At most
/// msg::kMaxStreams streams, the first heard (a stream silent for kSilentReports reports makes
/// room), and the newest kLatencies latencies of each per window: recording a sample allocates
/// nothing. Safe from listener threads.
class StreamStats {
 public:
  static constexpr std::size_t kLatencies = 256;
  static constexpr int kSilentReports = 10;

  /// A sample of `topic` (a string that outlives this object: a topic constant) of `finger` (-1:
  /// not a per-finger topic), received `latency_s` after its writer stamped it (NaN: no stamp).
  void OnSample(const char* topic, std::int32_t finger, double latency_s);
  /// `change` requested deadlines missed on the reader of `topic` (for `finger` when known).
  void OnDeadlineMissed(const char* topic, std::int32_t finger, std::uint32_t change);
  /// Fills d's stream fields with the window since the previous call, `window_s` long, and starts
  /// the next window.
  void Report(double window_s, msg::NodeDiagnostics* d);

 private:
  struct Stream {
    const char* topic = nullptr;
    std::int32_t finger = -1;
    std::uint32_t samples = 0;  // this window's
    std::uint32_t deadline_missed = 0;
    int silent_reports = 0;
    double max_s = 0.0;                        // this window's
    std::array<double, kLatencies> latency{};  // this window's newest (ring)
    std::uint32_t stamped = 0;                 // this window's samples with a latency
  };
  // Under mutex_: the stream, made when there is room; null when the table is full.
  Stream* Find(const char* topic, std::int32_t finger);

  std::mutex mutex_;
  std::array<Stream, msg::kMaxStreams> streams_;
  std::size_t used_ = 0;
  std::array<double, kLatencies> scratch_{};
};

/// Publishes the node's NodeDiagnostics once a second (call Tick() from the node's loop).
class Diagnostics {
 public:
  /// `write_failures`: where its own writer's failures are counted (the node's counters);
  /// `streams`: the node's input streams, reported with each publication (null: none).
  Diagnostics(transport::Participant& participant, std::string node,
              std::atomic<std::uint64_t>* write_failures = nullptr, StreamStats* streams = nullptr);
  void Tick(std::uint64_t step, const LoopStats& loop, const Counters& counters);
  /// Publishes now, whatever the time since the last report.
  void Publish(std::uint64_t step, const LoopStats& loop, const Counters& counters);

 private:
  transport::Participant& participant_;
  std::string node_;
  std::unique_ptr<transport::Writer<msg::NodeDiagnostics>> writer_;
  StreamStats* streams_;
  msg::NodeDiagnostics report_;
  std::chrono::steady_clock::time_point last_;
};

/// Nanoseconds since the Unix epoch (the stamp of every sample).
std::int64_t NowNs();

/// The profile of per-cycle streams for these options.
inline const char* CycleProfile(const NodeOptions& o) {
  return o.best_effort && o.clock == Clock::kRealtime ? "palm.cycle.best_effort"
                                                      : "palm.cycle.reliable";
}

/// Creates the node's participant from its options (`bus`: the in-memory bus for kInMemory).
std::unique_ptr<transport::Participant> MakeParticipant(
    const NodeOptions& o, std::shared_ptr<transport::InMemoryBus> bus = nullptr);

/// Runs `body` and turns an exception into a clear message and exit code 2 (1 is left to the
/// node for "ran but failed"); a refusal of its DDS-Security files (transport::SecurityError)
/// into exit code 3 (transport::kSecurityExitCode).
int RunMain(const std::string& name, const std::function<int()>& body);
/// RunMain's exception handling without setting the process's log name (one finger of a host).
int RunGuarded(const std::function<int()>& body);

/// The main of a node that runs as a hot-standby replica (the planner, the coordinator): its node
/// flags and --replica, the replica's name ("NAME_rK": log prefix, participant, diagnostics key),
/// the stop handlers, then `run(options)` (the node made and run), all inside RunMain().
int RunReplicatedNode(int argc, char** argv, const std::string& name, const std::string& summary,
                      const std::function<int(const NodeOptions&)>& run);

}  // namespace palm::node
