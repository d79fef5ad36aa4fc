// palm_record: records every palm topic of a domain (either DDS vendor) into an MCAP file: one
// schema per type (encoding omgidl: the text of idl/palm.idl, named palm::Type), one channel per
// topic (message encoding cdr: the bytes as a DDS writer sends them, encapsulation header
// included), each message with its log time (when the recorder received it) and publish time (the
// sample's stamp_ns, the writer's clock). Keyed topics carry every finger's instances on one
// channel, so a finger that joins is recorded from its first sample.
//
//   palm_record --out FILE [--dds fastdds|cyclone] [--domain ID] [--network loopback|shm|default|udp]
//               [--duration SECONDS] [--flush-seconds S] [--chunk-kib N] [--no-compression]
//
// Chunks (zstd) are written when full and every --flush-seconds (default 0.5), so a recorder
// killed (SIGKILL, power loss) leaves a file readable up to its last complete chunk; SIGINT or
// SIGTERM close the file with its summary and index. Prints one JSON line at the end:
// {"palm_record":{"out":..., "messages":N, "chunks":N, "seconds":S, "cpu_seconds":S,
// "per_topic":{...}}} (seconds: wall time recording; cpu_seconds: the process's CPU time).

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <sys/resource.h>
#include <string>
#include <string_view>
#include <thread>

#include "palm/cdr.h"
#include "palm/common/flags.h"
#include "palm/common/json.h"
#include "palm/messages.h"
#include "palm/runtime/realtime.h"
#include "palm/record/idl_text.h"
#include "palm/record/mcap_writer.h"
#include "palm/record/summary.h"
#include "palm/transport/topics.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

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
      try {
        out_.Write(channel, now, published, bytes);
        ++counts_[topic];
      } catch (const std::exception& e) {
        error_ = e.what();
        g_stop = true;
      }
    };
    readers_.push_back(std::shared_ptr<void>(p_.CreateReader<M>(
        topic, profile, std::move(cb), {.partition = topics::WatchPartition(topic)})));
  }

  /// Writes the open chunk, then asks for it on disk outside the lock (the listeners go on).
  void Flush() {
    {
      std::lock_guard lock(mutex_);
      if (closed_) return;
      out_.Flush();
    }
    out_.Sync();
  }
  /// Closes the file (summary, index, footer); no sample is written after.
  void Close() {
    std::lock_guard lock(mutex_);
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
  std::vector<std::shared_ptr<void>> readers_;
};

constexpr const char* kSummary =
    "Records every palm topic of a domain into an MCAP file (omgidl schemas, cdr messages, zstd "
    "chunks with a summary and message index), readable by the MCAP tools and Foxglove.";

int Main(int argc, char** argv) {
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.name = "palm_record";
  o.security.identity = "recorder";
  std::string out;
  double duration = 0.0, flush_s = 0.5;
  record::McapOptions mcap;
  core::Flags flags("palm_record", kSummary);
  flags.Add("--out", "FILE", "the MCAP file to write (required)",
            [&](const std::string& v) { out = v; });
  transport::AddParticipantFlags(flags, &o);
  flags.Add("--duration", "SECONDS", "stop after this long (default: until SIGINT or SIGTERM)",
            [&](const std::string& v) { duration = core::ParseDoubleIn("--duration", v, 0, 1e7); });
  flags.Add("--flush-seconds", "S", "write the open chunk at least this often, 0.01..60 (default 0.5)",
            [&](const std::string& v) { flush_s = core::ParseDoubleIn("--flush-seconds", v, 0.01, 60); });
  flags.Add("--chunk-kib", "N", "close a chunk at this many KiB, 1..65536 (default 1024)",
            [&](const std::string& v) {
              mcap.chunk_size = static_cast<std::size_t>(core::ParseCount("--chunk-kib", v, 1, 65536)) * 1024;
            });
  flags.AddSwitch("--no-compression", "chunks uncompressed (default zstd)",
                  [&] { mcap.compression = record::Compression::kNone; });
  int rt_priority = 0;
  flags.Add("--rt-priority", "N",
            "SCHED_FIFO priority, 0..98 (default 0: the normal scheduler; palm_launch.py gives a "
                "realtime run's recorder " + std::to_string(node::kRecorderRealtimePriority) +
                ", below the nodes': a loaded host then delays the recorder less, never the nodes)",
            [&](const std::string& v) {
              rt_priority = static_cast<int>(core::ParseCount("--rt-priority", v, 0, 98));
            });
  if (!flags.Parse(argc, argv)) return 0;
  if (out.empty()) throw std::invalid_argument("--out FILE is required");
  // Before the participant: the middleware's threads (its listeners) inherit the policy.
  const node::RealtimeResult rt = node::ApplyRealtime(rt_priority);
  std::fprintf(stderr, "palm_record: %s\n", rt.message.c_str());
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  mcap.library = "palm_record";
  record::McapWriter writer(out, mcap);
  auto p = transport::Participant::Create(o);
  Recorder r(*p, writer);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    // The monitors' profiles keep the newest sample only: the recorder keeps a history.
    const std::string_view p(profile);
    r.Record<decltype(type)>(topic, p == topics::kMonitorProfile            ? "palm.record"
                                    : p == topics::kMonitorExclusiveProfile ? "palm.record.exclusive"
                                                                            : profile);
  });
  std::fprintf(stderr, "palm_record: recording domain %d (%s) into %s\n", o.domain_id,
               std::string(transport::ToString(o.backend)).c_str(), out.c_str());
  const auto start = std::chrono::steady_clock::now();
  auto last_flush = start;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const auto now = std::chrono::steady_clock::now();
    if (now - last_flush >= std::chrono::duration<double>(flush_s)) {
      r.Flush();
      last_flush = now;
    }
    if (duration > 0 && now - start >= std::chrono::duration<double>(duration)) break;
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
  j.Field("seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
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
