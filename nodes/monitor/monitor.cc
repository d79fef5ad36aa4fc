// palm_monitor: watches a running palm system over DDS (either vendor) and prints, once a second,
// the rate and last step of every topic, the fingers announced, which replica owns each
// hot-standby stream (the wrench, each finger's commands: the `replica` field of the samples it
// receives, whose ownership strength that is), and each node's diagnostics.
//
//   palm_monitor [--dds fastdds|cyclone] [--domain ID] [--network loopback|shm|default|udp]
//                [--duration SECONDS] [--count N]
//
// --count N exits 0 as soon as every per-cycle topic has carried N samples (a scripted check),
// or 1 when --duration passes first.

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>

#include "palm/core/flags.h"
#include "palm/messages.h"
#include "palm/transport/topics.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop = true;
}

struct TopicStats {
  std::uint64_t total = 0;
  std::uint64_t window = 0;
  std::uint64_t last_step = 0;
};

class Monitor {
 public:
  explicit Monitor(transport::Participant& p) : p_(p) {}

  template <class M>
  void Watch(const char* topic, const char* profile) {
    transport::ReaderCallbacks<M> cb;
    cb.on_data = [this, topic](const M& m, const transport::SampleInfo&) {
      std::lock_guard lock(mutex_);
      auto& s = stats_[topic];
      ++s.total;
      ++s.window;
      s.last_step = m.step;
      if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        fingers_[m.finger_id] = m.host + (m.kind == msg::FingerKind::kModBot      ? " modbot"
                                          : m.kind == msg::FingerKind::kDynamixel ? " dynamixel"
                                                                                  : " sim");
      }
      if constexpr (std::is_same_v<M, msg::NodeDiagnostics>) diagnostics_[m.node] = m;
      if constexpr (std::is_same_v<M, msg::ObjectState>) object_ = m;
      if constexpr (std::is_same_v<M, msg::WrenchCommand>) Own("wrench", m.replica);
      if constexpr (std::is_same_v<M, msg::FingerCommand>) {
        Own("command " + std::to_string(m.finger_id), m.replica);
      }
    };
    cb.on_instance_end = [this](const M& key, transport::InstanceEnd) {
      if constexpr (std::is_same_v<M, msg::FingerDescriptor>) {
        std::lock_guard lock(mutex_);
        fingers_.erase(key.finger_id);
      }
    };
    // A hot-standby stream's reader (EXCLUSIVE, no DEADLINE asked, so it matches any node's
    // offer) sees a frozen owner replaced at the owner's liveliness lease.
    readers_.push_back(std::make_shared<std::unique_ptr<transport::Reader<M>>>(
        p_.CreateReader<M>(topic, profile, std::move(cb),
                           {.partition = topics::WatchPartition(topic)})));  // every finger's
  }

  void Print(double seconds) {
    std::lock_guard lock(mutex_);
    std::printf("--- palm_monitor (%s, domain %d), rates over the last %.2f s\n",
                std::string(transport::ToString(p_.backend())).c_str(), p_.options().domain_id,
                seconds);
    for (auto& [topic, s] : stats_) {
      std::printf("  %-26s %8.1f Hz  step %-10llu total %llu\n", topic.c_str(),
                  static_cast<double>(s.window) / seconds,
                  static_cast<unsigned long long>(s.last_step),
                  static_cast<unsigned long long>(s.total));
      s.window = 0;
    }
    if (!owners_.empty()) {
      std::printf("  owners (replica = ownership strength):");
      for (const auto& [stream, o] : owners_) {
        std::printf("  %s: %u", stream.c_str(), o.replica);
        if (o.changes > 0) std::printf(" (%llu changes)", static_cast<unsigned long long>(o.changes));
      }
      std::printf("\n");
    }
    if (object_) {
      // The world's counters of the run (ObjectState's unsigned long fields, idl/palm.idl).
      std::printf("  world counters at step %llu:", static_cast<unsigned long long>(object_->step));
      msg::ForEachField(*object_, [](const char* name, const auto& v) {
        if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::uint32_t>) {
          std::printf(" %s %u", name, static_cast<unsigned>(v));
        }
      });
      std::printf("\n");
    }
    std::printf("  fingers: %zu\n", fingers_.size());
    for (const auto& [id, what] : fingers_) std::printf("    finger %u on %s\n", id, what.c_str());
    for (const auto& [node, d] : diagnostics_) {
      std::printf("  %-18s cycles %llu  deadline misses %llu  rejected %llu  loop p99 %.3f ms\n",
                  node.c_str(), static_cast<unsigned long long>(d.cycles),
                  static_cast<unsigned long long>(d.deadline_missed),
                  static_cast<unsigned long long>(d.rejected_samples), d.loop_time_p99_s * 1e3);
    }
    std::fflush(stdout);
  }

  /// True when every topic in `topics` has carried at least `n` samples.
  bool Reached(std::uint64_t n, std::initializer_list<const char*> topics) {
    std::lock_guard lock(mutex_);
    for (const char* t : topics) {
      auto it = stats_.find(t);
      if (it == stats_.end() || it->second.total < n) return false;
    }
    return true;
  }

 private:
  struct Owner {
    std::uint32_t replica = 0;
    std::uint64_t changes = 0;
  };
  // Under mutex_.
  void Own(const std::string& stream, std::uint32_t replica) {
    auto [it, first] = owners_.try_emplace(stream, Owner{replica, 0});
    if (!first && it->second.replica != replica) {
      it->second.replica = replica;
      ++it->second.changes;
    }
  }

  transport::Participant& p_;
  std::mutex mutex_;
  std::map<std::string, Owner> owners_;
  std::map<std::string, TopicStats> stats_;
  std::map<std::uint32_t, std::string> fingers_;
  std::map<std::string, msg::NodeDiagnostics> diagnostics_;
  std::optional<msg::ObjectState> object_;  // the last one
  std::vector<std::shared_ptr<void>> readers_;
};

constexpr const char* kSummary =
    "Prints the rate and last step of every palm topic, the fingers announced and each node's "
    "diagnostics, once a second. --count N exits 0 once the object state, wrench, finger command, "
    "state, actuation and joint state topics have each carried N samples.";

int Main(int argc, char** argv) {
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.name = "palm_monitor";
  o.security.identity = "monitor";
  double duration = 0.0;
  long count = 0;
  core::Flags flags("palm_monitor", kSummary);
  transport::AddParticipantFlags(flags, &o);
  flags.Add("--duration", "SECONDS", "exit after this long (default: until SIGINT)",
            [&](const std::string& v) { duration = core::ParseDoubleIn("--duration", v, 0, 1e6); });
  flags.Add("--count", "N", "exit 0 once every per-cycle topic carried N samples",
            [&](const std::string& v) { count = core::ParseCount("--count", v, 1, 1L << 40); });
  if (!flags.Parse(argc, argv)) return 0;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  auto p = transport::Participant::Create(o);
  Monitor m(*p);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char* profile) {
    m.Watch<decltype(type)>(topic, profile);
  });
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    if (count > 0 &&
        m.Reached(static_cast<std::uint64_t>(count),
                  {topics::kObjectState, topics::kWrench, topics::kFingerCommand,
                   topics::kFingerState, topics::kFingerActuation, topics::kJointState})) {
      m.Print(std::chrono::duration<double>(now - last).count());
      return 0;
    }
    if (now - last >= std::chrono::seconds(1)) {
      m.Print(std::chrono::duration<double>(now - last).count());
      last = now;
    }
    if (duration > 0 && now - start >= std::chrono::duration<double>(duration)) break;
    p->RethrowListenerError();
  }
  return count > 0 ? 1 : 0;
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::transport::RunTool("palm_monitor", [&] { return palm::Main(argc, argv); });
}
