// palm_replay: publishes an MCAP recording of palm_record into a domain (either DDS vendor): the
// messages of the chosen topics, decoded from their CDR bytes and written on palm's topics with
// the writer profiles palm's nodes use, at the recorded pace (log times), faster, or as fast as
// possible.
//
//   palm_replay --in FILE [--dds fastdds|cyclone] [--domain ID] [--network loopback|default|udp]
//               [--topics palm/object/state,palm/finger/joint_state,...] [--speed X]
//               [--deadline S] [--strength N] [--wait-readers N] [--wait-timeout S]
//
// --speed 1 (default) keeps the recorded pace, 2 twice as fast, 0 as fast as possible.
// --deadline S is the DEADLINE offered on per-cycle topics (default 0.01 s: at most a live
// reader's, which DDS requires to match). --strength N is the ownership strength on the hot-standby
// topics (wrench, finger commands; default 1). --wait-readers N waits (up to --wait-timeout,
// default 10 s) until every replayed topic has N matched readers. A message whose bytes do not
// decode is refused and counted. Prints one JSON line at the end:
// {"palm_replay":{"messages":N,"refused":N,"seconds":S,"per_topic":{...}}}.

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "palm/cdr.h"
#include "palm/core/flags.h"
#include "palm/core/json.h"
#include "palm/messages.h"
#include "palm/record/mcap_reader.h"
#include "palm/record/summary.h"
#include "palm/transport/topics.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

volatile std::sig_atomic_t g_stop = 0;
void OnSignal(int) { g_stop = 1; }

struct Item {
  std::uint64_t log_time;
  std::string topic;
  std::vector<std::uint8_t> data;
};

// A writer of one topic that takes CDR bytes: decodes them into the topic's type and writes.
struct ByteWriter {
  std::function<bool(const std::vector<std::uint8_t>&)> write;  // false: the bytes do not decode
  std::function<int()> matched;
  std::shared_ptr<void> keep;
};

const char* WriterProfile(const std::string& topic) {
  if (topic == topics::kFingerDescriptor) return topics::kDescriptorProfile;
  if (topic == topics::kDiagnostics) return topics::kDiagnosticsProfile;
  if (topic == topics::kWrench || topic == topics::kFingerCommand) return topics::kCycleReliableExclusive;
  return topics::kCycleReliable;
}

constexpr const char* kSummary =
    "Publishes a palm_record MCAP recording into a domain at its recorded pace, faster, or as "
    "fast as possible, with topic selection.";

int Main(int argc, char** argv) {
  transport::ParticipantOptions o;
  o.backend = transport::Backend::kCyclone;
  o.name = "palm_replay";
  o.security.identity = "replay";
  std::string in;
  std::set<std::string> only;
  double speed = 1.0, deadline = 0.01, wait_timeout = 10.0;
  long strength = 1, wait_readers = 0;
  core::Flags flags("palm_replay", kSummary);
  flags.Add("--in", "FILE", "the MCAP recording (required)", [&](const std::string& v) { in = v; });
  transport::AddParticipantFlags(flags, &o);
  flags.Add("--topics", "T,T,...", "replay only these topics (default every topic recorded)",
            [&](const std::string& v) {
              std::stringstream ss(v);
              for (std::string t; std::getline(ss, t, ',');) {
                if (!t.empty()) only.insert(t);
              }
            });
  flags.Add("--speed", "X", "pace: 1 recorded (default), 2 twice as fast, 0 as fast as possible",
            [&](const std::string& v) { speed = core::ParseDoubleIn("--speed", v, 0, 1000); });
  flags.Add("--deadline", "S", "DEADLINE offered on per-cycle topics, 0.001..10 s (default 0.01)",
            [&](const std::string& v) { deadline = core::ParseDoubleIn("--deadline", v, 0.001, 10); });
  flags.Add("--strength", "N", "ownership strength on the hot-standby topics, 0..1000 (default 1)",
            [&](const std::string& v) { strength = core::ParseCount("--strength", v, 0, 1000); });
  flags.Add("--wait-readers", "N", "wait for N matched readers on every replayed topic (default 0)",
            [&](const std::string& v) { wait_readers = core::ParseCount("--wait-readers", v, 0, 1000); });
  flags.Add("--wait-timeout", "S", "bound of that wait, 0..600 s (default 10)", [&](const std::string& v) {
    wait_timeout = core::ParseDoubleIn("--wait-timeout", v, 0, 600);
  });
  if (!flags.Parse(argc, argv)) return 0;
  if (in.empty()) throw std::invalid_argument("--in FILE is required");
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);

  std::vector<Item> items;
  const record::McapReadResult read =
      record::ReadMcap(in, [&](const record::McapMessage& m, const record::McapChannel& c,
                               const record::McapSchema&) {
        if (only.empty() || only.count(c.topic) != 0) items.push_back({m.log_time, c.topic, m.data});
      });
  if (!read.error.empty()) {
    std::fprintf(stderr, "palm_replay: %s: %s (replaying the %zu messages before it)\n", in.c_str(),
                 read.error.c_str(), items.size());
  } else if (!read.complete) {
    std::fprintf(stderr, "palm_replay: %s was cut short (a killed recorder): replaying its %zu "
                 "complete messages\n", in.c_str(), items.size());
  }

  auto p = transport::Participant::Create(o);
  std::map<std::string, ByteWriter> writers;
  std::set<std::string> used;
  for (const auto& it : items) used.insert(it.topic);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char*) {
    using M = decltype(type);
    if (used.count(topic) == 0) return;
    const std::string profile = WriterProfile(topic);
    transport::EndpointOptions eo;
    if (profile != topics::kDescriptorProfile && profile != topics::kDiagnosticsProfile) {
      eo.deadline_s = deadline;
    }
    if (profile == topics::kCycleReliableExclusive) eo.ownership_strength = static_cast<int>(strength);
    if constexpr (requires { M{}.finger_id; }) {
      if (topics::IsPerFingerTopic(topic)) {
        // A per-finger stream: a writer per finger, each in its finger's partition (made for every
        // finger the recording holds, before the replay, so that --wait-readers waits for them).
        auto per_finger = std::make_shared<std::map<std::uint32_t, std::unique_ptr<transport::Writer<M>>>>();
        for (const auto& it : items) {
          M m;
          if (it.topic != topic || !msg::DecodeCdr(it.data.data(), it.data.size(), &m)) continue;
          auto& w = (*per_finger)[m.finger_id];
          if (w) continue;
          transport::EndpointOptions fo = eo;
          fo.partition = topics::FingerPartition(m.finger_id);
          w = p->CreateWriter<M>(topic, profile, {}, fo);
        }
        writers[topic] = ByteWriter{[per_finger](const std::vector<std::uint8_t>& b) {
                                      M m;
                                      if (!msg::DecodeCdr(b.data(), b.size(), &m)) return false;
                                      auto w = per_finger->find(m.finger_id);
                                      if (w != per_finger->end()) w->second->Write(m);
                                      return true;
                                    },
                                    [per_finger] {  // the fewest readers of any finger's writer
                                      int fewest = per_finger->empty() ? 0 : 1 << 30;
                                      for (auto& [id, w] : *per_finger) fewest = std::min(fewest, w->matched());
                                      return fewest;
                                    },
                                    per_finger};
        return;
      }
    }
    std::shared_ptr<transport::Writer<M>> w(p->CreateWriter<M>(topic, profile, {}, eo));
    writers[topic] = ByteWriter{[w](const std::vector<std::uint8_t>& b) {
                                  M m;
                                  if (!msg::DecodeCdr(b.data(), b.size(), &m)) return false;
                                  w->Write(m);
                                  return true;
                                },
                                [w] { return w->matched(); }, w};
  });
  for (const auto& t : used) {
    if (writers.count(t) == 0) std::fprintf(stderr, "palm_replay: topic %s is not palm's: skipped\n", t.c_str());
  }
  if (wait_readers > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_timeout);
    auto all = [&] {
      for (auto& [t, w] : writers) {
        if (w.matched() < wait_readers) return false;
      }
      return true;
    };
    while (!all() && !g_stop && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!all()) {
      std::fprintf(stderr, "palm_replay: fewer than %ld readers on some topic after %.1f s\n",
                   wait_readers, wait_timeout);
      return 1;
    }
  }

  std::map<std::string, std::uint64_t> counts;
  std::uint64_t sent = 0, refused = 0;
  const auto start = std::chrono::steady_clock::now();
  const std::uint64_t t0 = items.empty() ? 0 : items.front().log_time;
  for (const auto& it : items) {
    if (g_stop) break;
    auto w = writers.find(it.topic);
    if (w == writers.end()) continue;
    if (speed > 0 && it.log_time > t0) {
      const double at = static_cast<double>(it.log_time - t0) * 1e-9 / speed;
      std::this_thread::sleep_until(start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                std::chrono::duration<double>(at)));
    }
    if (w->second.write(it.data)) {
      ++sent;
      ++counts[it.topic];
    } else {
      ++refused;
      if (refused <= 3) {
        std::fprintf(stderr, "palm_replay: refused a message of %s: its bytes do not decode\n",
                     it.topic.c_str());
      }
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  core::JsonWriter j;
  j.BeginObject().Key("palm_replay").BeginObject();
  j.Field("messages", sent).Field("refused", refused).Field("seconds", seconds);
  record::PerTopicCounts(j, counts);
  j.EndObject().EndObject();
  std::printf("%s\n", j.str().c_str());
  std::fflush(stdout);
  // A linger for the last samples' repairs before the writers go (the transport seam has no wait
  // for acknowledgments yet).
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  return 0;
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  try {
    return palm::Main(argc, argv);
  } catch (const palm::transport::SecurityError& e) {
    std::fprintf(stderr, "palm_replay: error: %s\n", e.what());
    return palm::transport::kSecurityExitCode;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "palm_replay: %s\n", e.what());
    return 2;
  }
}
