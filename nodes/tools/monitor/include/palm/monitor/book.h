#pragma once

// palm_monitor's bookkeeping, without DDS: per topic and finger the rate, the latency (publish
// stamp to receipt on the monitor's clock), the age of the newest sample, deadline misses and the
// owner of exclusive-ownership streams, and the same stream at each node that reads it (its rate
// and latency as the node's diagnostics report them, and Fast DDS's statistics latencies);
// fingers and nodes marked gone when they leave (instance ended or silent for a while) and dropped
// from the view a while later; senders whose stamps run ahead of receipt (their host's clock is
// ahead of the monitor's). The clock is injected, so that tests drive it.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace palm::monitor {

struct BookOptions {
  double gone_after_s = 3.0;         // a finger, node or stream silent this long is marked gone
  double drop_after_s = 30.0;        // and dropped from the view this long after it went
  double clock_tolerance_s = 0.002;  // a stamp further ahead of receipt flags its sender's clock
};

/// The monitor's clock: nanoseconds since the epoch (the clock DDS source stamps use).
using Clock = std::function<std::int64_t()>;

/// One input stream of a node as the node reports it (NodeDiagnostics.stream_*, over its last
/// report's window).
struct ReportedStream {
  std::string topic;
  std::optional<std::uint32_t> finger;  // per-finger topics
  std::uint32_t samples = 0;
  double rate_hz = 0.0;
  double p50_s = 0.0, p99_s = 0.0, max_s = 0.0;  // latency: the writer's stamp to receipt
  std::uint64_t deadline_missed = 0;             // since the node started
};

/// A node's health, as its NodeDiagnostics carry it.
struct NodeHealth {
  std::uint64_t cycles = 0;
  std::uint64_t deadline_missed = 0;
  std::uint64_t offered_deadline_missed = 0;
  std::uint64_t rejected_samples = 0;
  std::uint64_t listener_errors = 0;
  std::uint64_t incompatible_qos = 0;
  std::uint32_t live_fingers = 0;
  double loop_p50_s = 0.0;
  double loop_p99_s = 0.0;
  double loop_max_s = 0.0;
  std::vector<ReportedStream> streams;  // its input streams
};

/// What a node's "loop" time measures: palm_world's loop holds the wait for its next tick (the
/// figure is its period); every other node's loop is its compute time.
const char* LoopMeasures(const std::string& node);

/// The node that writes `topic` (for `finger`, when the topic is per finger).
std::string SenderOf(const std::string& topic, std::optional<std::uint32_t> finger);

struct Latency {
  std::uint64_t samples = 0;  // in the window
  double p50_s = 0.0, p99_s = 0.0, max_s = 0.0, min_s = 0.0;
};

/// A stream at a node that reads it, as that node reports it in its diagnostics.
struct ReceiverView {
  std::string node;
  ReportedStream stream;
};

/// A stream's Fast DDS statistics at one of its readers: history-to-history latencies over the
/// window (the _fastdds_statistics_history2history_latency samples of a reader with statistics on).
struct StatisticsView {
  std::string reader;  // the reading participant's name
  std::uint64_t samples = 0;
  double mean_s = 0.0, max_s = 0.0;
};

struct StreamView {
  std::string topic;
  std::optional<std::uint32_t> finger;  // per-finger topics
  std::string sender;
  double rate_hz = 0.0;         // over the window
  Latency latency;              // publish stamp -> receipt, over the window
  std::optional<double> age_s;  // of the newest sample (none: no sample yet)
  std::uint64_t samples = 0;    // since the monitor started
  std::uint64_t last_step = 0;
  std::uint64_t deadline_missed = 0;   // requested deadline missed on the monitor's reader
  bool deadline_watched = false;       // the monitor's reader asks for a deadline
  std::optional<std::uint32_t> owner;  // the writer's replica (EXCLUSIVE streams)
  std::uint64_t owner_changes = 0;
  bool clock_ahead = false;  // a stamp ahead of receipt beyond the tolerance
  double ahead_s = 0.0;      // the most ahead, over the window
  bool gone = false;
  std::string gone_reason;                 // "disposed", "lease lost", "silent"
  std::vector<ReceiverView> receivers;     // the nodes that read it, as they report it
  std::vector<StatisticsView> statistics;  // Fast DDS statistics, per reader
};

struct FingerView {
  std::uint32_t id = 0;
  std::string host, kind;
  std::string process;  // the process running it: its own (palm_finger_N) or its finger host's
  bool gone = false;
  std::string gone_reason;
  double gone_for_s = 0.0;
  std::optional<std::uint32_t> owner;  // of its command stream; none once the finger is gone
  bool clock_ahead = false;            // a stream its node writes runs ahead of receipt
  std::vector<StreamView> streams;     // its per-finger streams, by topic
};

struct NodeView {
  std::string node;
  NodeHealth health;
  const char* loop_measures = "compute";
  std::optional<double> age_s;  // of its newest diagnostics
  double latency_s = 0.0;       // of its newest diagnostics
  bool clock_ahead = false;     // its diagnostics' stamps run ahead of receipt
  double ahead_s = 0.0;
  bool gone = false;
  std::string gone_reason;
  double gone_for_s = 0.0;
};

struct View {
  std::int64_t time_ns = 0;
  double window_s = 0.0;
  std::vector<FingerView> fingers;
  std::vector<NodeView> nodes;
  std::vector<StreamView> streams;       // every topic and finger, gone ones included until dropped
  std::uint64_t statistics_samples = 0;  // Fast DDS statistics latencies since the start
  std::uint64_t statistics_unnamed = 0;  // of those, whose ends were not discovered
};

enum class End { kDisposed, kLeaseLost };

class Book {
 public:
  Book(BookOptions options, Clock clock);

  /// A sample of `topic` (for `finger` on a per-finger topic) stamped `publish_ns` by its writer;
  /// `replica` is the writer's ownership strength on an EXCLUSIVE stream.
  void OnSample(const std::string& topic, std::optional<std::uint32_t> finger, std::uint64_t step,
                std::int64_t publish_ns, std::optional<std::uint32_t> replica = std::nullopt);
  /// A finger's descriptor (also counted as a sample of `topic`): latched (TRANSIENT_LOCAL, written
  /// once), so it has no latency and does not go silent; only its stamp ahead of receipt counts.
  /// `process`: the descriptor's process (a finger host's name, or the finger's own).
  void OnDescriptor(const std::string& topic, std::uint32_t finger, const std::string& host,
                    const std::string& kind, std::uint64_t step, std::int64_t publish_ns,
                    const std::string& process = "");
  /// An instance of a per-finger topic ended; the descriptor's end is the finger's.
  void OnFingerEnd(const std::string& topic, std::uint32_t finger, End end, bool descriptor);
  /// Requested deadline missed on the monitor's reader of `topic` (`finger` when the vendor names
  /// the instance).
  void OnDeadlineMissed(const std::string& topic, std::optional<std::uint32_t> finger,
                        std::uint32_t change);
  /// Whether the monitor's reader of `topic` asks for a deadline (whose misses it counts).
  void SetDeadlineWatched(const std::string& topic, bool watched);
  void OnNode(const std::string& node, const NodeHealth& health, std::int64_t publish_ns);
  void OnNodeEnd(const std::string& node, End end);
  /// A Fast DDS statistics latency of `topic`'s samples (of `finger` on a per-finger topic) into
  /// the reader of the participant `reader`.
  void OnStatisticsLatency(const std::string& topic, std::optional<std::uint32_t> finger,
                           const std::string& reader, double latency_s);
  /// Fast DDS statistics samples whose writer or reader this monitor has not discovered (yet).
  void OnStatisticsUnnamed() { ++statistics_unnamed_; }
  std::uint64_t statistics_samples() const { return statistics_samples_; }

  /// Samples of `topic` since the start, summed over fingers.
  std::uint64_t Total(const std::string& topic) const;
  /// The view now; closes the rate window (the next one starts now) and drops what went long ago.
  View Snapshot();

  const BookOptions& options() const { return options_; }

 private:
  struct Entry {
    std::uint64_t samples = 0, window = 0, last_step = 0, deadline_missed = 0;
    std::int64_t last_receipt_ns = 0;  // 0: none yet
    std::vector<double> latencies;     // this window's
    double most_ahead_s = 0.0;         // this window's
    std::optional<std::uint32_t> owner;
    std::uint64_t owner_changes = 0;
    std::optional<End> ended;
    std::int64_t ended_ns = 0;
    bool latched = false;  // a descriptor: written once, never silent, no latency
    struct Statistics {
      std::uint64_t samples = 0;
      double sum_s = 0.0, max_s = 0.0;
    };
    std::map<std::string, Statistics> statistics;  // this window's, by reader
  };
  struct Finger {
    std::string host = "?", kind = "?", process;
    std::optional<End> ended;
    std::int64_t ended_ns = 0;
    std::int64_t last_ns = 0;  // newest sample of any of its streams
  };
  struct Node {
    NodeHealth health;
    std::int64_t last_receipt_ns = 0;
    double latency_s = 0.0, most_ahead_s = 0.0;
    std::optional<End> ended;
    std::int64_t ended_ns = 0;
  };
  using Key = std::pair<std::string, std::int64_t>;  // topic, finger (-1: not per finger)

  Entry& At(const std::string& topic, std::optional<std::uint32_t> finger);
  void Receive(Entry& e, std::uint64_t step, std::int64_t publish_ns, std::int64_t now);
  StreamView ViewOf(const Key& key, Entry& e, std::int64_t now, double window_s) const;
  // When a thing went (its end or its silence), or nullopt while it is there.
  std::optional<std::int64_t> WentAt(std::int64_t last_ns, const std::optional<End>& ended,
                                     std::int64_t ended_ns, std::int64_t now,
                                     std::string* reason) const;

  BookOptions options_;
  Clock clock_;
  std::int64_t window_start_ns_;
  std::map<Key, Entry> entries_;
  std::map<std::uint32_t, Finger> fingers_;
  std::map<std::string, Node> nodes_;
  std::map<std::string, std::uint64_t> totals_;
  std::map<std::string, bool> deadline_watched_;
  std::uint64_t statistics_samples_ = 0, statistics_unnamed_ = 0;
};

/// The view as one line of JSON (the schema is in docs/recording.md, "palm_monitor").
std::string ToJson(const View& v, const std::string& vendor, int domain);
/// The view as text lines for a terminal.
std::string ToText(const View& v, const std::string& vendor, int domain);

}  // namespace palm::monitor
