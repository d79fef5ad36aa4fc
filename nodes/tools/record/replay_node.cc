// palm_replay: publishes an MCAP recording of palm_record into a domain (either DDS vendor): the
// messages of the chosen topics, decoded from their CDR bytes and written on palm's topics with
// the writer profiles palm's nodes use, at the recorded pace (log times), faster, or as fast as
// possible.
//
//   palm_replay --in FILE [--dds fastdds|cyclone] [--domain ID] [--network
//   loopback|shm|default|udp]
//               [--topics palm/object/state,palm/finger/joint_state,...] [--speed X]
//               [--lockstep ANSWER_TOPIC [--resend-after S] [--step-timeout S]]
//               [--deadline S] [--strength N] [--wait-readers N] [--wait-timeout S]
//   palm_replay --in FILE --info
//
// --speed 1 (default) keeps the recorded pace, 2 twice as fast, 0 as fast as possible.
// --lockstep T steps the replay against a live node, as palm_world steps the node set: the
// descriptors first, then for each step k (the messages' `step` field, ascending) the replayed
// topics' messages of step k (the first recorded of each instance), then a wait for the live
// node's answers of step k on topic T (one per instance the recording answered at step k), sent
// again every --resend-after (0.05 s) and given up at --step-timeout (2 s). Each answer is
// compared with the recorded one, its stamp_ns aside (the writer's wall clock): their CDR bytes
// equal or not. The JSON line then also holds "lockstep":{"steps":N,"answers_equal":N,
// "answers_differ":N,"answers_missing":N,"resends":N,"first_difference":"..."}.
// --deadline S is the DEADLINE offered on per-cycle topics (default 0.01 s: at most a live
// reader's, which DDS requires to match). --strength N is the ownership strength on the hot-standby
// topics (wrench, finger commands; default 1). --wait-readers N waits (up to --wait-timeout,
// default 10 s) until every replayed topic has N matched readers. A message whose bytes do not
// decode is refused and counted. It says on stderr where the recording comes from (its "palm"
// metadata: palm's version and commit, host, scenario). Prints one JSON line at the end:
// {"palm_replay":{"messages":N,"refused":N,"seconds":S,"per_topic":{...},"metadata":{NAME:{..}},
// "attachments":[{"name","media_type","bytes"}]}}. --info prints the file's origin alone, as
// {"palm_replay":{"in","complete","messages","error","metadata","attachments"}}, without DDS.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <functional>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include "palm/cdr.h"
#include "palm/common/flags.h"
#include "palm/common/json.h"
#include "palm/messages.h"
#include "palm/record/mcap_reader.h"
#include "palm/record/summary.h"
#include "palm/transport/participant_flags.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm {
namespace {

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

// The profile of palm's endpoints on a topic (each has a writer and a reader variant).
const char* ProfileOf(const std::string& topic) {
  if (topic == topics::kFingerDescriptor) return topics::kDescriptorProfile;
  if (topic == topics::kDiagnostics) return topics::kDiagnosticsProfile;
  if (topic == topics::kWrench || topic == topics::kFingerCommand ||
      topic == topics::kGraspFeasibility) {
    return topics::kCycleReliableExclusive;
  }
  return topics::kCycleReliable;
}

// What lockstep needs of a topic's bytes without knowing its type.
struct TopicOps {
  /// The message's instance and step; false when the bytes do not decode.
  std::function<bool(const std::vector<std::uint8_t>&, std::string* key, std::uint64_t* step)> meta;
  /// The message's bytes again with stamp_ns zero (the writer's wall clock, never reproduced).
  std::function<bool(const std::vector<std::uint8_t>&, std::vector<std::uint8_t>*)> unstamped;
};

template <class M>
TopicOps OpsFor() {
  return {[](const std::vector<std::uint8_t>& b, std::string* key, std::uint64_t* step) {
            M m;
            if (!msg::DecodeCdr(b.data(), b.size(), &m)) return false;
            *key = msg::KeyText(m);
            *step = m.step;
            return true;
          },
          [](const std::vector<std::uint8_t>& b, std::vector<std::uint8_t>* out) {
            M m;
            if (!msg::DecodeCdr(b.data(), b.size(), &m)) return false;
            m.stamp_ns = 0;
            *out = msg::EncodeCdr(m);
            return true;
          }};
}

using StepKey = std::pair<std::string, std::uint64_t>;  // (instance, step)

// The live node's answers on the lockstep topic, unstamped, the newest per instance and step.
struct Answers {
  std::mutex mutex;
  std::condition_variable arrived;
  std::map<StepKey, std::vector<std::uint8_t>> got;
  std::uint64_t refused = 0;
};

struct LockstepResult {
  std::uint64_t steps = 0, equal = 0, differ = 0, missing = 0, resends = 0, unanswered_steps = 0;
  std::string first_difference;
};

// Steps `items` against a live node (see the header): descriptors and diagnostics first, then step
// by step, each step's messages (the first recorded of every instance) and a wait for the node's
// answers on `answer_topic`, compared with `recorded` (the recording's answers, unstamped).
LockstepResult Lockstep(transport::Participant& p, const std::vector<Item>& items,
                        const std::vector<Item>& recorded, const std::string& answer_topic,
                        double resend_after, double step_timeout,
                        const std::function<void(const Item&)>& publish, std::uint64_t* refused) {
  std::map<std::string, TopicOps> ops;
  Answers answers;
  std::shared_ptr<void> reader;  // destroyed before `answers`
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char*) {
    using M = decltype(type);
    ops[topic] = OpsFor<M>();
    if (answer_topic != topic) return;
    transport::ReaderCallbacks<M> cb;
    cb.on_data = [&answers](const M& m, const transport::SampleInfo&) {
      M u = m;
      u.stamp_ns = 0;
      auto bytes = msg::EncodeCdr(u);
      std::lock_guard lock(answers.mutex);
      answers.got[{msg::KeyText(m), m.step}] = std::move(bytes);
      answers.arrived.notify_all();
    };
    reader = std::shared_ptr<void>(
        p.CreateReader<M>(topic, ProfileOf(topic), std::move(cb),
                          {.deadline_s = -1, .partition = topics::WatchPartition(topic)}));
  });

  // The recording's answers: the last of each instance and step (a resent step is answered again).
  std::map<std::uint64_t, std::map<std::string, std::vector<std::uint8_t>>> expected;
  for (const auto& it : recorded) {
    std::string key;
    std::uint64_t step = 0;
    std::vector<std::uint8_t> bytes;
    if (!ops[it.topic].meta(it.data, &key, &step) || !ops[it.topic].unstamped(it.data, &bytes)) {
      ++*refused;
      continue;
    }
    expected[step][key] = std::move(bytes);
  }
  // The inputs: static facts once, the rest by step, the first recorded of each instance.
  std::vector<const Item*> once;
  std::map<std::uint64_t, std::vector<const Item*>> steps;
  std::set<std::tuple<std::string, std::string, std::uint64_t>> seen;
  for (const auto& it : items) {
    if (it.topic == topics::kFingerDescriptor || it.topic == topics::kDiagnostics) {
      once.push_back(&it);
      continue;
    }
    std::string key;
    std::uint64_t step = 0;
    if (!ops[it.topic].meta(it.data, &key, &step)) {
      ++*refused;
      continue;
    }
    if (seen.insert({it.topic, key, step}).second) steps[step].push_back(&it);
  }

  LockstepResult r;
  for (const Item* it : once) publish(*it);
  std::set<std::string> wanted;  // the instances a step's answers come from
  for (const auto& [step, inputs] : steps) {
    if (transport::Tool::Stopping()) break;
    ++r.steps;
    auto e = expected.find(step);
    if (e != expected.end()) {
      wanted.clear();
      for (const auto& [key, bytes] : e->second) wanted.insert(key);
    } else {
      ++r.unanswered_steps;  // the recording holds no answer of this step: wait for the last ones
    }
    const auto begin = std::chrono::steady_clock::now();
    const auto give_up = begin + std::chrono::duration<double>(step_timeout);
    auto complete = [&] {
      for (const auto& key : wanted) {
        if (answers.got.count({key, step}) == 0) return false;
      }
      return true;
    };
    for (const Item* it : inputs) publish(*it);
    std::unique_lock lock(answers.mutex);
    for (auto resend = begin + std::chrono::duration<double>(resend_after);;) {
      const auto until = std::min(resend, give_up);
      answers.arrived.wait_until(
          lock, std::chrono::time_point_cast<std::chrono::steady_clock::duration>(until), complete);
      if (complete() || transport::Tool::Stopping() || std::chrono::steady_clock::now() >= give_up)
        break;
      if (std::chrono::steady_clock::now() >= resend) {
        lock.unlock();
        for (const Item* it : inputs) publish(*it);
        ++r.resends;
        lock.lock();
        resend = std::chrono::steady_clock::now() + std::chrono::duration<double>(resend_after);
      }
    }
    for (const auto& key : wanted) {
      auto got = answers.got.find({key, step});
      if (got == answers.got.end()) {
        ++r.missing;
        if (r.first_difference.empty()) {
          r.first_difference = "step " + std::to_string(step) + ", instance " + key + ": no answer";
        }
        continue;
      }
      if (e == expected.end() || e->second.count(key) == 0) continue;  // nothing to compare with
      if (got->second == e->second.at(key)) {
        ++r.equal;
      } else {
        ++r.differ;
        if (r.first_difference.empty()) {
          r.first_difference =
              "step " + std::to_string(step) + ", instance " + key + ": other bytes";
        }
      }
    }
    // Answers of steps done are not needed again.
    std::erase_if(answers.got, [&](const auto& a) { return a.first.second <= step; });
  }
  return r;
}

/// "metadata":{NAME:{KEY:VALUE}},"attachments":[{"name","media_type","bytes"}] of a recording.
void Origin(core::JsonWriter& j, const record::McapReadResult& r) {
  j.Key("metadata").BeginObject();
  for (const auto& m : r.metadata) {
    j.Key(m.name).BeginObject();
    for (const auto& [k, v] : m.entries) j.Field(k, v);
    j.EndObject();
  }
  j.EndObject().Key("attachments").BeginArray();
  for (const auto& a : r.attachments) {
    j.BeginObject().Field("name", a.name).Field("media_type", a.media_type);
    j.Field("bytes", static_cast<std::uint64_t>(a.data.size())).EndObject();
  }
  j.EndArray();
}

/// One line of where a recording comes from: "recorded by palm 0.1.0 (commit ...) on HOST,
/// scenario NAME" (or that it says nothing of it).
std::string OriginLine(const record::McapReadResult& r) {
  for (const auto& m : r.metadata) {
    if (m.name != "palm") continue;
    auto get = [&](const char* k) {
      auto it = m.entries.find(k);
      return it == m.entries.end() ? std::string("?") : it->second;
    };
    std::string line = "recorded by palm " + get("palm_version") + " (commit " +
                       get("palm_commit") + ") on " + get("recorder_host") + " at " +
                       get("started_utc");
    if (m.entries.count("scenario") != 0) line += ", scenario " + get("scenario");
    return line + ", " + std::to_string(r.metadata.size()) + " metadata records, " +
           std::to_string(r.attachments.size()) + " attachments";
  }
  return "the recording states no origin (no \"palm\" metadata)";
}

constexpr const char* kSummary =
    "Publishes a palm_record MCAP recording into a domain at its recorded pace, faster, as fast "
    "as possible, or stepped in lockstep against a live node, with topic selection.";

int Main(int argc, char** argv) {
  transport::Tool tool("palm_replay", "replay", kSummary);
  const transport::ParticipantOptions& o = tool.options;
  core::Flags& flags = tool.flags;
  std::string in;
  std::set<std::string> only;
  double speed = 1.0, deadline = 0.01, wait_timeout = 10.0;
  long strength = 1, wait_readers = 0;
  std::string lockstep;
  double resend_after = 0.05, step_timeout = 2.0;
  flags.Add("--in", "FILE", "the MCAP recording (required)", [&](const std::string& v) { in = v; });
  tool.AddParticipantFlags();
  flags.Add("--topics", "T,T,...", "replay only these topics (default every topic recorded)",
            [&](const std::string& v) {
              std::stringstream ss(v);
              for (std::string t; std::getline(ss, t, ',');) {
                if (!t.empty()) only.insert(t);
              }
            });
  flags.Add("--speed", "X", "pace: 1 recorded (default), 2 twice as fast, 0 as fast as possible",
            [&](const std::string& v) { speed = core::ParseDoubleIn("--speed", v, 0, 1000); });
  flags.Add("--lockstep", "TOPIC",
            "step against a live node: each step's messages, then wait for its answers on TOPIC",
            [&](const std::string& v) { lockstep = v; });
  flags.Add("--resend-after", "S",
            "lockstep: send a step again after S without every answer, "
            "0.001..10 (default 0.05)",
            [&](const std::string& v) {
              resend_after = core::ParseDoubleIn("--resend-after", v, 0.001, 10);
            });
  flags.Add("--step-timeout", "S",
            "lockstep: go on without the missing answers after S, "
            "0.01..600 (default 2)",
            [&](const std::string& v) {
              step_timeout = core::ParseDoubleIn("--step-timeout", v, 0.01, 600);
            });
  flags.Add(
      "--deadline", "S", "DEADLINE offered on per-cycle topics, 0.001..10 s (default 0.01)",
      [&](const std::string& v) { deadline = core::ParseDoubleIn("--deadline", v, 0.001, 10); });
  flags.Add("--strength", "N", "ownership strength on the hot-standby topics, 0..1000 (default 1)",
            [&](const std::string& v) { strength = core::ParseCount("--strength", v, 0, 1000); });
  flags.Add(
      "--wait-readers", "N", "wait for N matched readers on every replayed topic (default 0)",
      [&](const std::string& v) { wait_readers = core::ParseCount("--wait-readers", v, 0, 1000); });
  flags.Add("--wait-timeout", "S", "bound of that wait, 0..600 s (default 10)",
            [&](const std::string& v) {
              wait_timeout = core::ParseDoubleIn("--wait-timeout", v, 0, 600);
            });
  bool info = false;
  flags.AddSwitch("--info",
                  "print the recording's origin (its metadata and attachments) as one JSON "
                  "line and exit, without DDS",
                  [&] { info = true; });
  if (!tool.Parse(argc, argv)) return 0;
  if (in.empty()) throw std::invalid_argument("--in FILE is required");
  if (info) {
    const record::McapReadResult r = record::ReadMcap(
        in,
        [](const record::McapMessage&, const record::McapChannel&, const record::McapSchema&) {});
    core::JsonWriter j;
    j.BeginObject().Key("palm_replay").BeginObject().Field("in", in).Field("complete", r.complete);
    j.Field("messages", r.messages).Field("error", r.error);
    Origin(j, r);
    j.EndObject().EndObject();
    std::printf("%s\n", j.str().c_str());
    return r.error.empty() ? 0 : 1;
  }
  bool palm_topic = lockstep.empty();
  topics::ForEachWatchedTopic(
      [&](auto, const char* topic, const char*) { palm_topic |= lockstep == topic; });
  if (!palm_topic) throw std::invalid_argument("--lockstep " + lockstep + ": not a palm topic");
  if (!lockstep.empty() && only.count(lockstep) != 0) {
    throw std::invalid_argument("--lockstep " + lockstep + ": the answers' topic is not replayed");
  }

  std::vector<Item> items, recorded_answers;
  const record::McapReadResult read = record::ReadMcap(
      in,
      [&](const record::McapMessage& m, const record::McapChannel& c, const record::McapSchema&) {
        if (!lockstep.empty() && c.topic == lockstep) {
          recorded_answers.push_back({m.log_time, c.topic, m.data});
        } else if (only.empty() || only.count(c.topic) != 0) {
          items.push_back({m.log_time, c.topic, m.data});
        }
      });
  if (!read.error.empty()) {
    std::fprintf(stderr, "palm_replay: %s: %s (replaying the %zu messages before it)\n", in.c_str(),
                 read.error.c_str(), items.size());
  } else if (!read.complete) {
    std::fprintf(stderr,
                 "palm_replay: %s was cut short (a killed recorder): replaying its %zu "
                 "complete messages\n",
                 in.c_str(), items.size());
  }
  std::fprintf(stderr, "palm_replay: %s: %s\n", in.c_str(), OriginLine(read).c_str());

  auto p = transport::Participant::Create(o);
  std::map<std::string, ByteWriter> writers;
  std::set<std::string> used;
  for (const auto& it : items) used.insert(it.topic);
  topics::ForEachWatchedTopic([&](auto type, const char* topic, const char*) {
    using M = decltype(type);
    if (used.count(topic) == 0) return;
    const std::string profile = ProfileOf(topic);
    transport::EndpointOptions eo;
    if (profile != topics::kDescriptorProfile && profile != topics::kDiagnosticsProfile) {
      eo.deadline_s = deadline;
    }
    if (profile == topics::kCycleReliableExclusive)
      eo.ownership_strength = static_cast<int>(strength);
    if constexpr (requires { M{}.finger_id; }) {
      if (topics::IsPerFingerTopic(topic)) {
        // A per-finger stream: a writer per finger, each in its finger's partition (made for every
        // finger the recording holds, before the replay, so that --wait-readers waits for them).
        auto per_finger =
            std::make_shared<std::map<std::uint32_t, std::unique_ptr<transport::Writer<M>>>>();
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
                                      if (w != per_finger->end()) (void)w->second->Write(m);
                                      return true;
                                    },
                                    [per_finger] {  // the fewest readers of any finger's writer
                                      int fewest = per_finger->empty() ? 0 : 1 << 30;
                                      for (auto& [id, w] : *per_finger)
                                        fewest = std::min(fewest, w->matched());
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
                                  (void)w->Write(m);  // counted on failure
                                  return true;
                                },
                                [w] { return w->matched(); }, w};
  });
  for (const auto& t : used) {
    if (writers.count(t) == 0)
      std::fprintf(stderr, "palm_replay: topic %s is not palm's: skipped\n", t.c_str());
  }
  if (wait_readers > 0) {
    const auto until =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_timeout);
    auto all = [&] {
      for (auto& [t, w] : writers) {
        if (w.matched() < wait_readers) return false;
      }
      return true;
    };
    while (!all() && !transport::Tool::Stopping() && std::chrono::steady_clock::now() < until) {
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
  auto publish = [&](const Item& it) {
    auto w = writers.find(it.topic);
    if (w == writers.end()) return;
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
  };
  const auto start = std::chrono::steady_clock::now();
  LockstepResult ls;
  if (!lockstep.empty()) {
    ls = Lockstep(*p, items, recorded_answers, lockstep, resend_after, step_timeout, publish,
                  &refused);
  } else {
    const std::uint64_t t0 = items.empty() ? 0 : items.front().log_time;
    for (const auto& it : items) {
      if (transport::Tool::Stopping()) break;
      if (speed > 0 && it.log_time > t0) {
        const double at = static_cast<double>(it.log_time - t0) * 1e-9 / speed;
        std::this_thread::sleep_until(
            start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                        std::chrono::duration<double>(at)));
      }
      publish(it);
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  core::JsonWriter j;
  j.BeginObject().Key("palm_replay").BeginObject();
  j.Field("messages", sent).Field("refused", refused).Field("seconds", seconds);
  record::PerTopicCounts(j, counts);
  Origin(j, read);
  if (!lockstep.empty()) {
    j.Key("lockstep").BeginObject();
    j.Field("answers_topic", lockstep).Field("steps", ls.steps).Field("answers_equal", ls.equal);
    j.Field("answers_differ", ls.differ).Field("answers_missing", ls.missing);
    j.Field("unanswered_recorded_steps", ls.unanswered_steps).Field("resends", ls.resends);
    j.Field("first_difference", ls.first_difference);
    j.EndObject();
  }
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
  return palm::transport::RunTool("palm_replay", [&] { return palm::Main(argc, argv); });
}
