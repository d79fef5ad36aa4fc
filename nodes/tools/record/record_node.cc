// palm_record: records every palm topic of a domain (either DDS vendor) into an MCAP file: one
// schema per type (encoding omgidl: the text of idl/palm.idl, named palm::Type), one channel per
// topic (message encoding cdr: the bytes as a DDS writer sends them, encapsulation header
// included), each message with its log time (when the recorder received it) and publish time (the
// sample's stamp_ns, the writer's clock). Keyed topics carry every finger's instances on one
// channel, so a finger that joins is recorded from its first sample.
//
//   palm_record --out FILE [--dds fastdds|cyclone] [--domain ID] [--network
//   loopback|shm|default|udp]
//               [--duration SECONDS] [--flush-seconds S] [--chunk-kib N] [--no-compression]
//               [--scenario FILE] [--metadata NAME:KEY=VALUE ...]
//
// The file states its origin in MCAP metadata records (docs/recording.md, "What a recording
// says of its origin"): "palm" at the start (palm's version and commit, the recorder's host,
// vendor, domain and command line, the time it started; with --scenario the scenario's name and
// file, whose text is attached whole as an attachment named by its file name, media type
// application/yaml), one record per --metadata NAME (the launcher gives each node's flags, host
// and vendor as "palm.node.<name>"), and "palm.seen" at the end (the fingers seen with their hosts
// and kinds, from their descriptors, and the nodes seen on palm/diagnostics).
//
// Chunks (zstd) are written when full and every --flush-seconds (default 0.5), so a recorder
// killed (SIGKILL, power loss) leaves a file readable up to its last complete chunk; SIGINT or
// SIGTERM close the file with its summary and index. Prints one JSON line at the end:
// {"palm_record":{"out":..., "messages":N, "chunks":N, "seconds":S, "cpu_seconds":S,
// "per_topic":{...}}} (seconds: wall time recording; cpu_seconds: the process's CPU time).

#include <sys/resource.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>
#include <thread>
#include <tuple>

#include "palm/cdr.h"
#include "palm/common/flags.h"
#include "palm/common/json.h"
#include "palm/hand/scenario.h"
#include "palm/messages.h"
#include "palm/record/idl_text.h"
#include "palm/record/mcap_writer.h"
#include "palm/record/summary.h"
#include "palm/record/version.h"
#include "palm/runtime/realtime.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::uint64_t NowNs() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

class Recorder {
 public:
  Recorder(transport::Participant& p, record::McapWriter& out) : p_(p), out_(out) {}

  template <class M>
  void Record(const char* topic, const char* profile) {
    std::uint16_t channel = 0;
    {
      std::lock_guard lock(mutex_);
      const std::uint16_t schema = out_.AddSchema(msg::TypeName<M>(), "omgidl", record::kPalmIdl);
      channel = out_.AddChannel(schema, topic, "cdr", {{"dds_type", msg::TypeName<M>()}});
      counts_[topic] = 0;
    }
    transport::ReaderCallbacks<M> cb;
    cb.on_data = [this, topic, channel](const M& m, const transport::SampleInfo&) {
      const std::uint64_t now = NowNs();
      const auto bytes = msg::EncodeCdr(m);
      const auto published = m.stamp_ns > 0 ? static_cast<std::uint64_t>(m.stamp_ns) : now;
      std::lock_guard lock(mutex_);
      if (closed_) return;
      if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        fingers_[m.finger_id] = {m.host, m.kind};
      } else if constexpr (std::is_same_v<M, msg::NodeDiagnostics>) {
        nodes_.insert(m.node);
      }
      try {
        out_.Write(channel, now, published, bytes);
        ++counts_[topic];
      } catch (const std::exception& e) {
        error_ = e.what();
        transport::Tool::Stop();
      }
    };
    readers_.push_back(std::shared_ptr<void>(p_.CreateReader<M>(
        topic, profile, std::move(cb), {.partition = topics::WatchPartition(topic)})));
  }

  /// Writes the open chunk, then asks for it on disk. Only taking the chunk and appending it run
  /// under the listeners' lock: its compression (tens of ms of a loaded host's CPU) does not, so
  /// the listeners go on draining the middleware's sockets meanwhile (a listener held up for the
  /// compression lost the best-effort samples that overflowed them).
  void Flush() {
    record::McapWriter::SealedChunk sealed;
    {
      std::lock_guard lock(mutex_);
      if (closed_) return;
      sealed = out_.Seal();
    }
    try {
      auto chunk = out_.Compress(std::move(sealed));
      std::lock_guard lock(mutex_);
      if (closed_) return;
      out_.Append(std::move(chunk));
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      error_ = e.what();
      transport::Tool::Stop();
      return;
    }
    out_.Sync();
  }
  /// Writes "palm.seen" (the fingers and nodes seen), then closes the file (summary, index,
  /// footer); no sample is written after.
  void Close() {
    std::lock_guard lock(mutex_);
    std::map<std::string, std::string> seen;
    std::string ids, nodes;
    for (const auto& [id, f] : fingers_) {
      ids += (ids.empty() ? "" : ",") + std::to_string(id);
      seen["finger." + std::to_string(id) + ".host"] = f.first;
      seen["finger." + std::to_string(id) + ".kind"] =
          f.second == msg::FingerKind::kModBot      ? "modbot"
          : f.second == msg::FingerKind::kDynamixel ? "dynamixel"
                                                    : "simulated";
    }
    for (const auto& n : nodes_) nodes += (nodes.empty() ? "" : ",") + n;
    seen["fingers"] = ids;
    seen["nodes"] = nodes;
    try {
      out_.AddMetadata("palm.seen", seen);
    } catch (const std::exception& e) {
      if (error_.empty()) error_ = e.what();
    }
    closed_ = true;
    out_.Close();
  }
  std::string error() {
    std::lock_guard lock(mutex_);
    return error_;
  }
  std::map<std::string, std::uint64_t> counts() {
    std::lock_guard lock(mutex_);
    return counts_;
  }

 private:
  transport::Participant& p_;
  record::McapWriter& out_;
  std::mutex mutex_;
  bool closed_ = false;
  std::string error_;
  std::map<std::string, std::uint64_t> counts_;
  std::map<std::uint32_t, std::pair<std::string, msg::FingerKind>> fingers_;  // host, kind
  std::set<std::string> nodes_;
  std::vector<std::shared_ptr<void>> readers_;
};

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof name - 1) != 0) return "unknown";
  return name;
}

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::invalid_argument("--scenario: cannot read '" + path + "'");
  return {std::istreambuf_iterator<char>(in), {}};
}

/// "NAME:KEY=VALUE" -> (NAME, KEY, VALUE); throws std::invalid_argument naming the flag.
std::tuple<std::string, std::string, std::string> ParseMetadataFlag(const std::string& v) {
  const auto colon = v.find(':');
  const auto eq = colon == std::string::npos ? std::string::npos : v.find('=', colon + 1);
  if (colon == 0 || colon == std::string::npos || eq == std::string::npos || eq == colon + 1) {
    throw std::invalid_argument("--metadata: expected NAME:KEY=VALUE, got '" + v + "'");
  }
  return {v.substr(0, colon), v.substr(colon + 1, eq - colon - 1), v.substr(eq + 1)};
}

constexpr const char* kSummary =
    "Records every palm topic of a domain into an MCAP file (omgidl schemas, cdr messages, zstd "
    "chunks with a summary and message index), readable by the MCAP tools and Foxglove.";

int Main(int argc, char** argv) {
  transport::Tool tool("palm_record", "recorder", kSummary);
  const transport::ParticipantOptions& o = tool.options;
  core::Flags& flags = tool.flags;
  std::string out;
  double flush_s = 0.5;
  record::McapOptions mcap;
  flags.Add("--out", "FILE", "the MCAP file to write (required)",
            [&](const std::string& v) { out = v; });
  tool.AddParticipantFlags();
  tool.AddDuration();
  flags.Add(
      "--flush-seconds", "S", "write the open chunk at least this often, 0.01..60 (default 0.5)",
      [&](const std::string& v) { flush_s = core::ParseDoubleIn("--flush-seconds", v, 0.01, 60); });
  flags.Add("--chunk-kib", "N", "close a chunk at this many KiB, 1..65536 (default 1024)",
            [&](const std::string& v) {
              mcap.chunk_size =
                  static_cast<std::size_t>(core::ParseCount("--chunk-kib", v, 1, 65536)) * 1024;
            });
  flags.AddSwitch("--no-compression", "chunks uncompressed (default zstd)",
                  [&] { mcap.compression = record::Compression::kNone; });
  std::string scenario_path;
  std::map<std::string, std::map<std::string, std::string>> extra;
  flags.Add("--scenario", "FILE",
            "the run's scenario: its name in the metadata, its text attached (default: none)",
            [&](const std::string& v) { scenario_path = v; });
  flags.Add(
      "--metadata", "NAME:KEY=VALUE",
      "an entry of metadata record NAME (repeatable; palm_launch.py gives each node's as "
      "palm.node.<name>:flags=..., host=..., vendor=...)",
      [&](const std::string& v) {
        auto [name, key, value] = ParseMetadataFlag(v);
        if (name == "palm" || name == "palm.seen") {
          throw std::invalid_argument("--metadata: record '" + name + "' is palm_record's own");
        }
        extra[name][key] = value;
      });
  int rt_priority = 0;
  flags.Add("--rt-priority", "N",
            "SCHED_FIFO priority, 0..98 (default 0: the normal scheduler; palm_launch.py gives a "
            "realtime run's recorder " +
                std::to_string(node::kRecorderRealtimePriority) +
                ", below the nodes': a loaded host then delays the recorder less, never the nodes)",
            [&](const std::string& v) {
              rt_priority = static_cast<int>(core::ParseCount("--rt-priority", v, 0, 98));
            });
  if (!tool.Parse(argc, argv)) return 0;
  if (out.empty()) throw std::invalid_argument("--out FILE is required");
  // Before the participant: the middleware's threads (its listeners) inherit the policy.
  const node::RealtimeResult rt = node::ApplyRealtime(rt_priority);
  std::fprintf(stderr, "palm_record: %s\n", rt.message.c_str());
  mcap.library = std::string("palm_record ") + record::PalmVersion();
  std::string scenario_text, scenario_name;
  if (!scenario_path.empty()) {
    scenario_text = ReadText(scenario_path);
    scenario_name = hand::LoadScenario(scenario_path).name;  // a scenario palm reads, or an error
  }
  record::McapWriter writer(out, mcap);
  {
    std::string command;
    for (int i = 0; i < argc; ++i) {
      if (std::string_view(argv[i]) == "--metadata") {  // in records of their own
        ++i;
        continue;
      }
      command += (command.empty() ? "" : " ") + std::string(argv[i]);
    }
    std::map<std::string, std::string> origin{
        {"palm_version", record::PalmVersion()},
        {"palm_commit", record::PalmCommit()},
        {"recorder_host", HostName()},
        {"recorder_vendor", std::string(transport::ToString(o.backend))},
        {"domain", std::to_string(o.domain_id)},
        {"recorder_command", command},
        {"started_utc", UtcNow()}};
    if (!scenario_path.empty()) {
      const auto slash = scenario_path.find_last_of('/');
      const std::string file =
          slash == std::string::npos ? scenario_path : scenario_path.substr(slash + 1);
      origin["scenario"] = scenario_name;
      origin["scenario_file"] = file;
      const std::uint64_t now = NowNs();
      writer.AddAttachment(file, "application/yaml", scenario_text, now, now);
    }
    writer.AddMetadata("palm", origin);
    for (const auto& [name, entries] : extra) writer.AddMetadata(name, entries);
  }
  auto p = transport::Participant::Create(o);
  Recorder r(*p, writer);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    // The monitors' profiles keep the newest sample only: the recorder keeps a history.
    const std::string_view p(profile);
    r.Record<decltype(type)>(topic, p == topics::kMonitorProfile ? "palm.record"
                                    : p == topics::kMonitorExclusiveProfile
                                        ? "palm.record.exclusive"
                                        : profile);
  });
  std::fprintf(stderr, "palm_record: recording domain %d (%s) into %s\n", o.domain_id,
               std::string(transport::ToString(o.backend)).c_str(), out.c_str());
  const auto start = std::chrono::steady_clock::now();
  auto last_flush = start;
  while (!transport::Tool::Stopping()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto now = std::chrono::steady_clock::now();
    if (now - last_flush >= std::chrono::duration<double>(flush_s)) {
      r.Flush();
      last_flush = now;
    }
    if (tool.DurationPassed(start)) break;
    p->RethrowListenerError();
  }
  r.Close();
  const std::string error = r.error();
  core::JsonWriter j;
  j.BeginObject().Key("palm_record").BeginObject();
  j.Field("out", out).Field("messages", writer.messages()).Field("chunks", writer.chunks());
  // Its cost: CPU time of the whole process (every thread: the middleware's and the listeners')
  // over the wall time it recorded.
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  const double cpu = static_cast<double>(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) +
                     1e-6 * static_cast<double>(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  j.Field("seconds",
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
  j.Field("cpu_seconds", cpu);
  record::PerTopicCounts(j, r.counts());
  j.EndObject().EndObject();
  std::printf("%s\n", j.str().c_str());
  if (!error.empty()) {
    std::fprintf(stderr, "palm_record: error: %s\n", error.c_str());
    return 1;
  }
  return 0;
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::transport::RunTool("palm_record", [&] { return palm::Main(argc, argv); });
}
