#pragma once

// The transport seam every palm node uses: a participant, typed writers and readers, and the DDS
// status events as callbacks. The backend (Fast DDS, Cyclone DDS, or an in-memory bus for tests
// without DDS) is chosen at run time; QoS comes from the XML profiles under deploy/dds/, never from
// code.
//
// Threading: callbacks run on middleware threads (the in-memory backend calls them on the writer's
// thread). An exception thrown by a callback never escapes into the middleware: it is caught,
// counted, and the first one is kept so the owner can rethrow it on its own thread with
// Participant::RethrowListenerError().
//
// Inside the control cycle nothing here throws: Write() and Dispose() return false on failure
// ([[nodiscard]]: the caller decides what a failure means) and count it (Writer::failures()).
// Construction errors (a bad profile name, an unreadable QoS file, a DDS entity that could not be
// created) throw std::runtime_error or std::invalid_argument with a precise message.

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "palm/messages.h"
#include "palm/transport/security.h"

namespace palm::transport {

enum class Backend { kFastDds, kCyclone, kInMemory };

/// "fastdds", "cyclone" or "inmemory".
std::string_view ToString(Backend backend);
/// Parses a backend name as above; throws std::invalid_argument naming the accepted values.
Backend ParseBackend(std::string_view name);

class InMemoryBus;

/// Creates a bus for the in-memory backend: participants that share one bus see each other.
std::shared_ptr<InMemoryBus> MakeInMemoryBus();
/// Tests of a node's failure paths: the next `count` writes on `topic` (any writer of the bus)
/// fail (Write returns false, nothing is delivered), as a middleware error would.
void FailInMemoryWrites(InMemoryBus& bus, const std::string& topic, int count);

struct ParticipantOptions {
  Backend backend = Backend::kFastDds;
  int domain_id = 0;                 // DDS domain id, 0..230
  std::string name = "palm";         // participant name shown by monitoring tools
  std::string qos_file;              // QoS profiles (Fast DDS XML); empty: DefaultQosFile()
  std::string share_dir;             // palm's shared files; empty: FindShareDir()'s default
  std::string network = "loopback";  // network profile: loopback | shm | default | udp | unicast
  /// unicast: the IPv4 addresses discovery is sent to (every host of the set, this one too);
  /// empty: 127.0.0.1. Other profiles take none. See ParsePeers.
  std::vector<std::string> peers;
  std::shared_ptr<InMemoryBus> bus;  // kInMemory only: the bus to join (required)
  /// DDS-Security (Fast DDS and Cyclone): the identity's files are checked (CheckSecurityFiles)
  /// before the participant is made; a refusal throws SecurityError. Disabled: unauthenticated.
  SecurityOptions security;
  /// Fast DDS: its statistics writers on (the _fastdds_statistics_* topics Fast DDS Monitor reads:
  /// latencies, throughput, RTPS traffic, discovery, physical data: all 17 of Fast DDS 2.9).
  /// Cyclone and in-memory participants have none.
  bool statistics = false;
};

/// One history-to-history latency of Fast DDS's statistics: a sample's time from its writer's
/// source stamp to its reader's history (the topic _fastdds_statistics_history2history_latency,
/// written by the reading participant when it has statistics on), with both ends named from the
/// watching participant's discovery data.
struct StatisticsLatency {
  std::string topic;      // the writer's topic; "" when its endpoint is not discovered (yet)
  std::string partition;  // the writer's first partition; "" for none
  std::string writer;     // the writer's participant name ("" when not discovered)
  std::string reader;     // the reader's participant name ("" when not discovered)
  double latency_s = 0.0;
};

/// Where palm's shared files are (dds/ with the QoS and vendor XML, scenarios/, security/,
/// deployments/: the source's deploy/ folder, installed as <prefix>/share/palm).
struct ShareDir {
  std::string path;
  std::string from;  // what chose it: "--share-dir", "$PALM_SHARE_DIR" or "the executable's prefix"
};
/// `flag` when it is not empty (a node's --share-dir), else $PALM_SHARE_DIR, else the share/palm
/// of the running executable's prefix: the nearest of <exe dir>/../share/palm,
/// <exe dir>/../../share/palm and <exe dir>/../../../share/palm that holds dds/palm_qos.xml (an
/// installed <prefix>/bin/palm_world finds <prefix>/share/palm; in a build tree, the build's
/// share/palm, a link to the source's deploy/ made by CMake). When none holds it: the first.
ShareDir FindShareDir(const std::string& flag = "");
/// Where the share directory is set, for error messages.
inline constexpr const char* kShareDirHint =
    "palm's shared files are found in --share-dir DIR, else $PALM_SHARE_DIR, else "
    "<prefix>/share/palm beside the executable's <prefix>/bin";
/// <share dir>/dds/palm_qos.xml (FindShareDir(share_dir)).
std::string DefaultQosFile(const std::string& share_dir = "");
/// The Cyclone DDS network configuration for a network profile name (same lookup as above).
std::string CycloneConfigFile(std::string_view network, const std::string& share_dir = "");

/// A participant discovered in the domain (Participant::DiscoveredParticipants).
struct PeerParticipant {
  std::string name;    // its participant name (a palm node's: the node name); "" if it gave none
  std::string vendor;  // "fastdds", "cyclone", else the RTPS vendor id ("0x0103")
  std::string guid;    // its GUID prefix, 24 hex digits
};
/// The vendor name of an RTPS vendor id (the first two bytes of a GUID prefix, as both vendors
/// make them): 0x010f "fastdds", 0x0110 "cyclone", else "0xHHHH".
std::string VendorName(std::uint8_t high, std::uint8_t low);

/// A peer list, "ADDR[,ADDR...]" (IPv4 addresses; "" for none). Throws std::invalid_argument
/// naming the entry that is not an IPv4 address.
std::vector<std::string> ParsePeers(const std::string& text);

/// Why an instance of a keyed topic ended.
enum class InstanceEnd {
  kDisposed,   // its writer disposed it (a graceful leave)
  kNoWriters,  // no live writer is left for it (the writer's participant died or unregistered)
};

struct SampleInfo {
  std::int64_t source_stamp_ns = 0;  // the writer's source timestamp
};

/// A cumulative count and its change since the previous event of the same kind.
struct StatusCount {
  std::int32_t total = 0;
  std::int32_t change = 0;
};

struct MatchStatus {
  std::int32_t current = 0;  // remote endpoints matched now
  std::int32_t change = 0;   // change since the previous event
};

struct LivelinessStatus {
  std::int32_t alive = 0;      // writers currently alive
  std::int32_t not_alive = 0;  // writers currently not alive
  std::int32_t alive_change = 0;
  std::int32_t not_alive_change = 0;
};

struct IncompatibleQos {
  std::int32_t total = 0;
  std::string last_policy;  // e.g. "DEADLINE", "RELIABILITY", "DURABILITY"
};

template <class M>
struct ReaderCallbacks {
  std::function<void(const M&, const SampleInfo&)> on_data;
  /// Called with a message whose key fields identify the instance; other fields are zero.
  std::function<void(const M& key, InstanceEnd)> on_instance_end;
  /// Requested deadline missed. `key` carries the key fields of the instance that missed it (for a
  /// keyed topic; other fields zero), or is null when the instance is not known.
  std::function<void(const M* key, const StatusCount&)> on_deadline_missed;
  std::function<void(const LivelinessStatus&)> on_liveliness_changed;
  std::function<void(const MatchStatus&)> on_matched;  // subscription matched
  std::function<void(const IncompatibleQos&)> on_incompatible_qos;
};

struct WriterCallbacks {
  std::function<void(const StatusCount&)> on_deadline_missed;  // offered deadline missed
  std::function<void(const MatchStatus&)> on_matched;          // publication matched
  std::function<void(const IncompatibleQos&)> on_incompatible_qos;
};

/// Per-endpoint settings that complement the XML profile.
struct EndpointOptions {
  /// When positive, replaces the profile's DEADLINE period (seconds): per-cycle streams tie their
  /// deadline to the control period chosen at start. Negative: no deadline (infinite period), for a
  /// reader of a per-cycle stream that does not watch its rate (it then matches any writer's offer;
  /// the profile's own period could be shorter than the writer's). Zero: the profile's.
  double deadline_s = 0.0;
  /// Writers of a profile with EXCLUSIVE ownership: when zero or more, replaces the profile's
  /// OWNERSHIP_STRENGTH (hot standby: each replica writes with a strength of its own; readers
  /// deliver, per instance, only the samples of the strongest live writer). Negative: the
  /// profile's. Ignored by readers.
  int ownership_strength = -1;
  /// The DDS PARTITION of the endpoint (its publisher's or subscriber's): empty, the default
  /// partition. A writer names one partition; a reader's may hold wildcards ('*', '?', as
  /// fnmatch), e.g. "palm_finger_*" reads every finger's partition. Endpoints match only within a
  /// partition: palm puts each finger's per-cycle streams in a partition of its own (topics.h,
  /// FingerPartition), so that a finger receives its own samples only and the topic stays one.
  std::string partition;
};

/// Whether a writer in partition `writer` and a reader in partition `reader` match (equal names,
/// or one a wildcard pattern that matches the other, as both vendors do).
bool PartitionsMatch(const std::string& writer, const std::string& reader);

// ---------------------------------------------------------------------------------------------
// Type erasure between the typed front and the backends (an implementation detail of the seam).

/// Operations on a palm message type that the backends need without knowing the type.
struct MessageOps {
  const char* type_name;  // "palm::ObjectState"
  bool keyed;
  void* (*create)();
  void (*destroy)(void*);
  void (*copy)(const void* from, void* to);
  void (*copy_key)(const void* from, void* to);  // copies the key fields only
  bool (*same_key)(const void* a, const void* b);
};

template <class M>
const MessageOps& OpsOf();
#define PALM_DECLARE_OPS(T) \
  template <>               \
  const MessageOps& OpsOf<msg::T>();
PALM_ALL_MESSAGES(PALM_DECLARE_OPS)
#undef PALM_DECLARE_OPS

struct RawReaderCallbacks {
  std::function<void(const void* msg, const SampleInfo&)> on_data;
  std::function<void(const void* key, InstanceEnd)> on_instance_end;
  std::function<void(const void* key, const StatusCount&)> on_deadline_missed;
  std::function<void(const LivelinessStatus&)> on_liveliness_changed;
  std::function<void(const MatchStatus&)> on_matched;
  std::function<void(const IncompatibleQos&)> on_incompatible_qos;
};

class RawWriter {
 public:
  virtual ~RawWriter() = default;
  virtual bool Write(const void* msg) = 0;
  virtual bool Dispose(const void* key) = 0;
  virtual int matched() const = 0;
  virtual int ownership_strength() const = 0;
};

class RawReader {
 public:
  virtual ~RawReader() = default;
  virtual int matched() const = 0;
};

// ---------------------------------------------------------------------------------------------

/// A typed writer. Destroying it unregisters (and, per the profile, disposes) its instances.
template <class M>
class Writer {
 public:
  explicit Writer(std::unique_ptr<RawWriter> raw) : raw_(std::move(raw)) {}
  /// Publishes one sample; false on a middleware error (never throws). A failure is counted in
  /// failures() and in the sink of CountFailuresIn.
  [[nodiscard]] bool Write(const M& msg) { return Counted(raw_->Write(&msg)); }
  /// Disposes the instance whose key fields `key` carries and unregisters it (the writer is done
  /// with it: no offered deadline for it any more; a later Write registers it again); false on
  /// error (counted as Write's).
  [[nodiscard]] bool Dispose(const M& key) { return Counted(raw_->Dispose(&key)); }
  /// Failed writes and disposals so far.
  std::uint64_t failures() const { return failures_.load(std::memory_order_relaxed); }
  /// Counts every later failure in `sink` too (a node's counters: NodeDiagnostics.write_failures).
  void CountFailuresIn(std::atomic<std::uint64_t>* sink) { sink_ = sink; }
  /// Readers matched now.
  int matched() const { return raw_->matched(); }
  /// The OWNERSHIP_STRENGTH this writer offers (its profile's, or EndpointOptions' override).
  int ownership_strength() const { return raw_->ownership_strength(); }

 private:
  bool Counted(bool ok) {
    if (!ok) {
      failures_.fetch_add(1, std::memory_order_relaxed);
      if (sink_ != nullptr) sink_->fetch_add(1, std::memory_order_relaxed);
    }
    return ok;
  }
  std::unique_ptr<RawWriter> raw_;
  std::atomic<std::uint64_t> failures_{0};
  std::atomic<std::uint64_t>* sink_ = nullptr;
};

/// A typed reader; data and events arrive through the callbacks given at creation.
template <class M>
class Reader {
 public:
  explicit Reader(std::unique_ptr<RawReader> raw) : raw_(std::move(raw)) {}
  /// Writers matched now.
  int matched() const { return raw_->matched(); }

 private:
  std::unique_ptr<RawReader> raw_;
};

class Participant {
 public:
  /// Creates a participant on the chosen backend. Throws std::runtime_error when the QoS file or
  /// network profile cannot be loaded or the middleware refuses the participant.
  static std::unique_ptr<Participant> Create(const ParticipantOptions& options);

  virtual ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  /// A writer on `topic` with the QoS of the profile `profile` (a data_writer profile name of the
  /// QoS file). Throws std::invalid_argument for an unknown profile.
  template <class M>
  std::unique_ptr<Writer<M>> CreateWriter(const std::string& topic, const std::string& profile,
                                          WriterCallbacks callbacks = {},
                                          const EndpointOptions& options = {}) {
    return std::make_unique<Writer<M>>(
        CreateRawWriter(OpsOf<M>(), topic, profile, Guard(std::move(callbacks)), options));
  }

  /// A reader on `topic` with the QoS of the data_reader profile `profile`.
  template <class M>
  std::unique_ptr<Reader<M>> CreateReader(const std::string& topic, const std::string& profile,
                                          ReaderCallbacks<M> callbacks,
                                          const EndpointOptions& options = {}) {
    return std::make_unique<Reader<M>>(
        CreateRawReader(OpsOf<M>(), topic, profile, Erase(std::move(callbacks)), options));
  }

  Backend backend() const { return options_.backend; }
  const ParticipantOptions& options() const { return options_; }

  /// Announces every endpoint of this participant to the domain again (an updated endpoint
  /// discovery sample each). For a process that was frozen past its participant lease: the peers
  /// removed it, and a Cyclone peer learns its endpoints again only from new discovery data, which
  /// a Fast DDS participant that never removed the peer does not otherwise send (measured: a Fast
  /// DDS planner frozen 1 s or 5 s was never heard again by a Cyclone coordinator, 19 of 20 runs).
  /// Fast DDS: every writer and reader updates its USER_DATA, now and in ReannounceIfDue's rounds;
  /// Cyclone and the in-memory bus: no-op.
  virtual void Reannounce() {}

  /// For the owner's loop, often (every cycle): announces the endpoints again when this vendor
  /// needs it to meet a peer that takes it in anew (Fast DDS: 50, 150 and 400 ms after a Cyclone
  /// peer was found again after its lease, and after a Reannounce). True when it did.
  virtual bool ReannounceIfDue() { return false; }

  /// The other participants of this domain this one has discovered and not lost (DDS builtin
  /// participant discovery; any vendor, palm's or not), for start-up reports: what a node that
  /// waits does see. Thread-safe; not for the cycle (it allocates). The in-memory bus: none.
  virtual std::vector<PeerParticipant> DiscoveredParticipants() const { return {}; }

  /// Fast DDS: reads the statistics latencies of the domain's Fast DDS participants that have
  /// statistics on (ParticipantOptions::statistics) and calls `on_latency` with each, on a
  /// middleware thread (an exception it throws is kept, as a reader callback's). Returns false,
  /// and never calls it, on the other backends. Call once.
  bool WatchStatistics(std::function<void(const StatisticsLatency&)> on_latency) {
    return WatchRawStatistics(Guard(std::move(on_latency)));
  }

  /// Exceptions caught on listener threads so far.
  std::uint64_t listener_errors() const;
  /// Rethrows, on the caller's thread, the first exception a callback threw (then forgets it).
  void RethrowListenerError();

 protected:
  explicit Participant(ParticipantOptions options);

  virtual std::unique_ptr<RawWriter> CreateRawWriter(const MessageOps& ops,
                                                     const std::string& topic,
                                                     const std::string& profile,
                                                     WriterCallbacks callbacks,
                                                     const EndpointOptions& options) = 0;
  virtual std::unique_ptr<RawReader> CreateRawReader(const MessageOps& ops,
                                                     const std::string& topic,
                                                     const std::string& profile,
                                                     RawReaderCallbacks callbacks,
                                                     const EndpointOptions& options) = 0;
  virtual bool WatchRawStatistics(std::function<void(const StatisticsLatency&)>) { return false; }

 private:
  struct ErrorSink;

  // Wraps every callback so that an exception is kept instead of escaping.
  template <class... A>
  std::function<void(A...)> Guard(std::function<void(A...)> f) {
    if (!f) return {};
    return [this, f = std::move(f)](A... args) {
      try {
        f(args...);
      } catch (...) {
        KeepListenerError(std::current_exception());
      }
    };
  }
  WriterCallbacks Guard(WriterCallbacks c) {
    return {Guard(std::move(c.on_deadline_missed)), Guard(std::move(c.on_matched)),
            Guard(std::move(c.on_incompatible_qos))};
  }
  template <class M>
  RawReaderCallbacks Erase(ReaderCallbacks<M> c) {
    RawReaderCallbacks raw;
    if (c.on_data) {
      raw.on_data = Guard(std::function<void(const void*, const SampleInfo&)>(
          [f = std::move(c.on_data)](const void* m, const SampleInfo& i) {
            f(*static_cast<const M*>(m), i);
          }));
    }
    if (c.on_instance_end) {
      raw.on_instance_end = Guard(std::function<void(const void*, InstanceEnd)>(
          [f = std::move(c.on_instance_end)](const void* m, InstanceEnd e) {
            f(*static_cast<const M*>(m), e);
          }));
    }
    if (c.on_deadline_missed) {
      raw.on_deadline_missed = Guard(std::function<void(const void*, const StatusCount&)>(
          [f = std::move(c.on_deadline_missed)](const void* key, const StatusCount& s) {
            f(static_cast<const M*>(key), s);
          }));
    }
    raw.on_liveliness_changed = Guard(std::move(c.on_liveliness_changed));
    raw.on_matched = Guard(std::move(c.on_matched));
    raw.on_incompatible_qos = Guard(std::move(c.on_incompatible_qos));
    return raw;
  }
  void KeepListenerError(std::exception_ptr error) noexcept;

  ParticipantOptions options_;
  std::unique_ptr<ErrorSink> errors_;
};

}  // namespace palm::transport
