// palm_monitor: watches a running palm system over DDS (either vendor) and prints, once a second,
// per finger and per stream the rate, the latency (the writer's publish stamp to receipt on the
// monitor's clock), the age of the newest sample, deadline misses on the monitor's readers and the
// owner of the hot-standby streams (the wrench, each finger's commands: the `replica` field of the
// samples it receives, whose ownership strength that is); the fingers announced and each node's
// diagnostics, with each stream at every node that reads it (its rate, latency and misses as the
// node reports them in its diagnostics, either vendor) and, on Fast DDS, the history-to-history
// latency of Fast DDS's statistics where the nodes run with --statistics; fingers and nodes that
// left marked gone, then dropped; a sender whose stamps run ahead of receipt flagged (its host's
// clock is ahead). The bookkeeping is palm::monitor::Book.
//
//   palm_monitor [--dds fastdds|cyclone] [--domain ID] [--network loopback|shm|default|udp]
//                [--duration SECONDS] [--count N] [--json] [--gone-after S] [--drop-after S]
//                [--deadline S] [--clock-tolerance S]
//
// --count N exits 0 as soon as every per-cycle topic has carried N samples (a scripted check),
// or 1 when --duration passes first. --json prints one JSON object a line, once a second (the
// schema: docs/recording.md); otherwise a terminal gets the view redrawn in place, a pipe plain
// lines.

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <vector>

#include "palm/common/flags.h"
#include "palm/messages.h"
#include "palm/monitor/book.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const char* KindName(msg::FingerKind k) {
  return k == msg::FingerKind::kModBot      ? "modbot"
         : k == msg::FingerKind::kDynamixel ? "dynamixel"
                                            : "sim";
}

class Monitor {
 public:
  Monitor(transport::Participant& p, monitor::BookOptions options, double deadline_s)
      : p_(p), book_(options, WallNs), deadline_s_(deadline_s) {}

  template <class M>
  void Watch(const char* topic, const char* profile) {
    constexpr bool kPerFinger = requires(const M& m) {
      m.finger_id;
    };
    transport::ReaderCallbacks<M> cb;
    cb.on_data = [this, topic](const M& m, const transport::SampleInfo& info) {
      // The publish stamp: the writer's source timestamp, or the sample's own stamp.
      const std::int64_t published = info.source_stamp_ns > 0 ? info.source_stamp_ns : m.stamp_ns;
      std::lock_guard lock(mutex_);
      if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        book_.OnDescriptor(topic, m.finger_id, m.host, KindName(m.kind), m.step, published,
                           m.process);
      } else if constexpr (std::is_same_v<M, msg::NodeDiagnostics>) {
        std::vector<monitor::ReportedStream> streams;
        for (std::size_t i = 0; i < std::min<std::size_t>(m.streams, msg::kMaxStreams); ++i) {
          const char* name = topics::StreamTopicName(m.stream_topic[i]);
          if (name == nullptr) continue;  // a topic this monitor does not know
          monitor::ReportedStream r{.topic = name,
                                    .samples = m.stream_samples[i],
                                    .rate_hz = m.stream_rate_hz[i],
                                    .p50_s = m.stream_latency_p50_s[i],
                                    .p99_s = m.stream_latency_p99_s[i],
                                    .max_s = m.stream_latency_max_s[i],
                                    .deadline_missed = m.stream_deadline_missed[i]};
          if (m.stream_finger[i] >= 0) r.finger = static_cast<std::uint32_t>(m.stream_finger[i]);
          streams.push_back(std::move(r));
        }
        book_.OnNode(m.node,
                     {.cycles = m.cycles,
                      .deadline_missed = m.deadline_missed,
                      .offered_deadline_missed = m.offered_deadline_missed,
                      .rejected_samples = m.rejected_samples,
                      .listener_errors = m.listener_errors,
                      .incompatible_qos = m.incompatible_qos,
                      .live_fingers = m.live_fingers,
                      .loop_p50_s = m.loop_time_p50_s,
                      .loop_p99_s = m.loop_time_p99_s,
                      .loop_max_s = m.loop_time_max_s,
                      .streams = std::move(streams)},
                     published);
      } else {
        std::optional<std::uint32_t> finger, replica;
        if constexpr (kPerFinger) finger = m.finger_id;
        if constexpr (requires { m.replica; }) replica = m.replica;
        book_.OnSample(topic, finger, m.step, published, replica);
        if constexpr (std::is_same_v<M, msg::ObjectState>) object_ = m;
      }
    };
    cb.on_instance_end = [this, topic](const M& key, transport::InstanceEnd e) {
      const auto end = e == transport::InstanceEnd::kDisposed ? monitor::End::kDisposed
                                                              : monitor::End::kLeaseLost;
      std::lock_guard lock(mutex_);
      if constexpr (std::is_same_v<M, msg::NodeDiagnostics>) {
        book_.OnNodeEnd(key.node, end);
      } else if constexpr (kPerFinger) {
        book_.OnFingerEnd(topic, key.finger_id, end, std::is_same_v<M, msg::FingerDescriptor>);
      }
    };
    cb.on_deadline_missed = [this, topic](const M* key, const transport::StatusCount& c) {
      std::optional<std::uint32_t> finger;
      if constexpr (kPerFinger) {
        if (key != nullptr) finger = key->finger_id;
      }
      std::lock_guard lock(mutex_);
      book_.OnDeadlineMissed(topic, finger, static_cast<std::uint32_t>(std::max(c.change, 1)));
    };
    // The per-cycle streams' readers ask for a deadline of `deadline_s_` (longer than palm's nodes
    // offer by default, so that they match every writer) and count the misses. A writer that
    // offers a longer one (a long period, --deadline-periods) does not match: that topic's reader
    // is then made again without a deadline (FallBack), so that the topic is still watched.
    // The grasp's feasibility is written without a deadline (its writer offers none).
    const bool per_cycle = (std::string_view(profile) == topics::kMonitorProfile ||
                            std::string_view(profile) == topics::kMonitorExclusiveProfile) &&
                           std::string_view(topic) != topics::kGraspFeasibility;
    const bool deadline = per_cycle && deadline_s_ > 0;
    cb.on_incompatible_qos = [this, topic, deadline](const transport::IncompatibleQos& q) {
      if (deadline && q.last_policy == "DEADLINE") {
        std::lock_guard lock(fallback_mutex_);
        fallback_due_.push_back(topic);  // FallBack says so, once
        return;
      }
      std::fprintf(stderr,
                   "palm_monitor: a writer of %s does not match this reader: %s (%d so far)\n",
                   topic, q.last_policy.c_str(), q.total);
    };
    // A hot-standby stream's reader (EXCLUSIVE) sees a frozen owner replaced at the owner's
    // liveliness lease.
    auto slot = std::make_shared<std::unique_ptr<transport::Reader<M>>>();
    auto create = [this, topic, profile, cb, slot](double deadline_s) {
      *slot = p_.CreateReader<M>(topic, profile, cb,
                                 {.deadline_s = deadline_s,
                                  .partition = topics::WatchPartition(topic)});  // every finger's
    };
    {
      std::lock_guard lock(mutex_);
      book_.SetDeadlineWatched(topic, deadline);
    }
    create(deadline ? deadline_s_ : -1.0);
    if (deadline) fallbacks_[topic] = [create] { create(-1.0); };
    readers_.push_back(slot);
  }

  /// Fast DDS: reads the statistics latencies of the nodes that run with --statistics (false on
  /// Cyclone, which cannot read them).
  bool WatchStatistics() {
    return p_.WatchStatistics([this](const transport::StatisticsLatency& l) {
      std::lock_guard lock(mutex_);
      if (l.topic.empty() || l.reader.empty()) {
        book_.OnStatisticsUnnamed();
        return;
      }
      std::optional<std::uint32_t> finger;
      if (topics::IsPerFingerTopic(l.topic)) {
        finger = topics::FingerOfPartition(l.partition);
        if (!finger) {
          book_.OnStatisticsUnnamed();
          return;
        }
      }
      book_.OnStatisticsLatency(l.topic, finger, l.reader, l.latency_s);
    });
  }

  /// Makes again, without a deadline, the readers whose deadline a writer did not match.
  void FallBack() {
    std::vector<std::string> due;
    {
      std::lock_guard lock(fallback_mutex_);
      due.swap(fallback_due_);
    }
    for (const auto& topic : due) {
      auto it = fallbacks_.find(topic);
      if (it == fallbacks_.end()) continue;  // made again already
      std::fprintf(stderr,
                   "palm_monitor: %s read without a deadline from now on (a writer offers a "
                   "longer one than --deadline)\n",
                   topic.c_str());
      {
        std::lock_guard lock(mutex_);
        book_.SetDeadlineWatched(topic, false);
      }
      auto again = std::move(it->second);
      fallbacks_.erase(it);
      again();  // not under mutex_: the old reader's listeners may be waiting for it
    }
  }

  // The world's counters of the run (ObjectState's unsigned long fields, idl/palm.idl): a line of
  // the text view, or a "world_counters" member of the JSON object.
  static void AppendWorldCounters(const msg::ObjectState& o, bool json, std::string* out) {
    std::string fields;
    msg::ForEachField(o, [&](const char* name, const auto& v) {
      if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::uint32_t>) {
        if (json) {
          fields += (fields.empty() ? "\"" : ",\"") + std::string(name) + "\":" + std::to_string(v);
        } else {
          fields += " " + std::string(name) + " " + std::to_string(v);
        }
      }
    });
    if (json && !out->empty() && out->back() == '}') {
      out->pop_back();
      *out += ",\"world_counters\":{\"step\":" + std::to_string(o.step) +
              (fields.empty() ? "" : ",") + fields + "}}";
    } else if (!json) {
      *out += "  world counters at step " + std::to_string(o.step) + ":" + fields + "\n";
    }
  }

  void Print(bool json, bool redraw) {
    std::string out;
    {
      std::lock_guard lock(mutex_);
      const monitor::View v = book_.Snapshot();
      const std::string vendor(transport::ToString(p_.backend()));
      out = json ? monitor::ToJson(v, vendor, p_.options().domain_id)
                 : monitor::ToText(v, vendor, p_.options().domain_id);
      if (object_) AppendWorldCounters(*object_, json, &out);
      if (json) out += "\n";
    }
    if (redraw) std::fputs("\x1b[H\x1b[2J", stdout);  // home, clear: the view redraws in place
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
  }

  /// True when every topic in `topics` has carried at least `n` samples.
  bool Reached(std::uint64_t n, std::initializer_list<const char*> topics) {
    std::lock_guard lock(mutex_);
    for (const char* t : topics) {
      if (book_.Total(t) < n) return false;
    }
    return true;
  }

 private:
  transport::Participant& p_;
  std::mutex mutex_;
  monitor::Book book_;
  double deadline_s_;
  std::optional<msg::ObjectState> object_;  // the newest, for the world's counters
  std::vector<std::shared_ptr<void>> readers_;
  std::map<std::string, std::function<void()>> fallbacks_;  // topic -> make its reader again
  std::mutex fallback_mutex_;
  std::vector<std::string> fallback_due_;  // under fallback_mutex_
};

constexpr const char* kSummary =
    "Prints, once a second, per finger and stream the rate, latency (publish stamp to receipt), "
    "age of the newest sample, deadline misses and owner; the fingers announced, each node's "
    "diagnostics, each stream at the nodes that read it (their own reports, and Fast DDS's "
    "statistics latency where they run with --statistics), what left (gone) and senders whose "
    "clock runs ahead. --json: one JSON object a "
    "line. --count N exits 0 once the object state, wrench, finger command, state, actuation and "
    "joint state topics have each carried N samples.";

int Main(int argc, char** argv) {
  transport::Tool tool("palm_monitor", "monitor", kSummary);
  long count = 0;
  bool json = false;
  double deadline = 0.25;
  monitor::BookOptions book;
  core::Flags& flags = tool.flags;
  tool.AddParticipantFlags();
  tool.AddDuration();
  flags.Add("--count", "N", "exit 0 once every per-cycle topic carried N samples",
            [&](const std::string& v) { count = core::ParseCount("--count", v, 1, 1L << 40); });
  flags.AddSwitch("--json", "print one JSON object a line, once a second (docs/recording.md)",
                  [&] { json = true; });
  flags.Add("--gone-after", "SECONDS",
            "mark a finger, node or stream gone after this long without a sample (default 3)",
            [&](const std::string& v) {
              book.gone_after_s = core::ParseDoubleIn("--gone-after", v, 0.01, 1e6);
            });
  flags.Add("--drop-after", "SECONDS",
            "drop what is gone from the view this long later (default 30)",
            [&](const std::string& v) {
              book.drop_after_s = core::ParseDoubleIn("--drop-after", v, 0, 1e6);
            });
  flags.Add(
      "--deadline", "SECONDS",
      "the deadline the per-cycle streams' readers ask for, whose misses are counted; 0: none "
      "(default 0.25; a writer offering a longer one would not match)",
      [&](const std::string& v) { deadline = core::ParseDoubleIn("--deadline", v, 0, 1e6); });
  flags.Add("--clock-tolerance", "SECONDS",
            "flag a sender whose stamps are further ahead of receipt (default 0.002)",
            [&](const std::string& v) {
              book.clock_tolerance_s = core::ParseDoubleIn("--clock-tolerance", v, 0, 1e6);
            });
  if (!tool.Parse(argc, argv)) return 0;
  const bool redraw = !json && isatty(STDOUT_FILENO) == 1;
  auto p = transport::Participant::Create(tool.options);
  Monitor m(*p, book, deadline);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    m.Watch<decltype(type)>(topic, profile);
  });
  try {
    m.WatchStatistics();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "palm_monitor: no Fast DDS statistics: %s\n", e.what());
  }
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  while (!transport::Tool::Stopping()) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    if (count > 0 &&
        m.Reached(static_cast<std::uint64_t>(count),
                  {topics::kObjectState, topics::kWrench, topics::kFingerCommand,
                   topics::kFingerState, topics::kFingerActuation, topics::kJointState})) {
      m.Print(json, redraw);
      return 0;
    }
    if (now - last >= std::chrono::seconds(1)) {
      m.Print(json, redraw);
      last = now;
    }
    if (tool.DurationPassed(start)) break;
    m.FallBack();
    p->RethrowListenerError();
  }
  return count > 0 ? 1 : 0;
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::transport::RunTool("palm_monitor", [&] { return palm::Main(argc, argv); });
}
