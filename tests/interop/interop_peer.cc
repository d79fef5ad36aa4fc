// One side of a cross-vendor interop check, run as its own process by interop_test.
//
//   palm_interop_peer --backend fastdds|cyclone --domain D --role writer|reader
//                     --type ObjectState|... --scenario fields|deadline|qos
//                     --peer fastdds|cyclone (the other side's backend) [--timeout-ms T]
//
// fields   : the writer sends kSamples samples of each of two instances (keyed types; one stream
// for
//            unkeyed ones), every field from samples.h, then disposes instance 2; the reader
//            checks every sample bit for bit, in order per instance, and that the instances stay
//            apart.
// deadline : the writer sends every 5 ms, then stops writing but stays; both sides must report a
//            missed deadline (20 ms, palm.cycle.reliable) after the stop.
// qos      : the writer offers no deadline, the reader asks for one: both must report DEADLINE as
//            the incompatible policy and no sample may flow.
// ownership: (WrenchCommand, the hot-standby profile palm.cycle.reliable.exclusive) a writer of
//            ownership strength --strength S writes every 5 ms, replica = S, stamp_ns = the steady
//            clock (one clock for every process of the host), until SIGTERM; SIGUSR1 destroys its
//            DDS writer (the participant stays), SIGUSR2 stops its writing (the writer stays and
//            misses its deadline). The reader prints a line "owner S at T ..." at every change of
//            the writer whose samples it gets, until SIGTERM. --deadline-ms sets both sides'
//            DEADLINE (default 50, the realtime node set's).
// Exit code 0 when the side saw what it must; 1 on a wrong sample or event; 2 on timeout.

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "interop/samples.h"
#include "palm/common/run_main.h"
#include "palm/transport/transport.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;
using transport::Participant;

constexpr int kSamples = 25;
constexpr const char* kFieldsProfile = "palm.test.keep_all";

struct Args {
  std::string backend, role, type, scenario;
  std::string peer;  // the other side's backend
  int domain = 0;
  int timeout_ms = 15000;
  int strength = 0;      // ownership: the writer's strength
  int deadline_ms = 50;  // ownership: both sides' DEADLINE
};

std::atomic<bool> g_failed{false};
std::mutex g_print;

void Fail(const std::string& why) {
  std::lock_guard lock(g_print);
  std::fprintf(stderr, "FAIL: %s\n", why.c_str());
  g_failed = true;
}

template <class F>
bool WaitFor(F&& condition, int timeout_ms) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  while (!condition()) {
    if (g_failed || std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(1ms);
  }
  return true;
}

std::string Topic(const Args& a) {
  return "palm/test/" + a.type + "/" + a.scenario;
}

std::uint32_t InstanceCount(bool keyed) {
  return keyed ? 2 : 1;
}

// After its own checks passed, each side says so on a handshake topic, so that neither leaves
// while the other may still need it on the wire: the reader says "reader" and stays until it hears
// "writer"; the writer waits for "reader", answers, and stays until the reader has gone.
bool Handshake(Participant& p, const Args& a) {
  std::atomic<bool> heard{false};
  const bool is_reader = a.role == "reader";
  auto reader = p.CreateReader<msg::NodeDiagnostics>(
      "palm/test/handshake", "palm.diagnostics",
      {.on_data = [&](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
        if (d.node == (is_reader ? "writer" : "reader")) heard = true;
      }});
  auto writer = p.CreateWriter<msg::NodeDiagnostics>("palm/test/handshake", "palm.diagnostics");
  msg::NodeDiagnostics done;
  done.node = a.role;
  if (is_reader) (void)writer->Write(done);
  if (!WaitFor([&] { return heard.load(); }, a.timeout_ms)) return false;
  if (!is_reader) {
    (void)writer->Write(done);
    // Our own handshake writer stays matched; the reader side is gone when only it remains.
    WaitFor([&] { return reader->matched() <= 1; }, 3000);
  }
  return true;
}

template <class M>
int RunWriter(Participant& p, const Args& a) {
  constexpr bool keyed = msg::KeyTraits<M>::kKeyed;
  std::atomic<int> offered_missed{0};
  std::atomic<bool> incompatible{false};
  const std::string profile = a.scenario == "fields" ? kFieldsProfile
                              : a.scenario == "qos"  ? "palm.test.no_deadline"
                                                     : "palm.cycle.reliable";
  auto writer = p.CreateWriter<M>(
      Topic(a), profile,
      {.on_deadline_missed = [&](const transport::StatusCount& c) { offered_missed = c.total; },
       .on_matched =
           [&](const transport::MatchStatus& m) {
             std::lock_guard lock(g_print);
             std::fprintf(stderr, "writer: %d reader(s) matched\n", m.current);
           },
       .on_incompatible_qos =
           [&](const transport::IncompatibleQos& q) {
             if (q.last_policy == "DEADLINE") incompatible = true;
           }});
  if (a.scenario == "qos") {
    if (!WaitFor([&] { return incompatible.load(); }, a.timeout_ms)) return 2;
    std::printf("writer: incompatible DEADLINE reported\n");
    return Handshake(p, a) ? 0 : 2;
  }
  if (!WaitFor([&] { return writer->matched() > 0; }, a.timeout_ms)) return 2;
  if (a.scenario == "fields") {
    for (int i = 0; i < kSamples; ++i) {
      for (std::uint32_t k = 1; k <= InstanceCount(keyed); ++k) {
        if (!writer->Write(MakeSample<M>(i, k))) Fail("write failed");
      }
    }
    if constexpr (keyed) (void)writer->Dispose(MakeSample<M>(0, 2));
  } else {  // deadline
    for (int i = 0; i < 60; ++i) {
      (void)writer->Write(MakeSample<M>(i, 1));
      std::this_thread::sleep_for(5ms);
    }
    if (!WaitFor([&] { return offered_missed > 0; }, a.timeout_ms)) return 2;
    std::printf("writer: offered deadline missed %d\n", offered_missed.load());
  }
  // The writer (and its history) must live until the reader has everything.
  if (g_failed) return 1;
  return Handshake(p, a) ? 0 : 2;
}

template <class M>
int RunReader(Participant& p, const Args& a) {
  constexpr bool keyed = msg::KeyTraits<M>::kKeyed;
  std::mutex mutex;
  std::map<std::uint32_t, int> next;  // next expected index per instance
  std::atomic<int> received{0};
  std::atomic<bool> disposed{false};
  std::atomic<bool> incompatible{false};
  std::atomic<int> missed_after_stop{0};
  std::atomic<std::int64_t> last_sample_ns{0};
  auto now_ns = [] {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
  transport::ReaderCallbacks<M> cb;
  cb.on_data = [&](const M& m, const transport::SampleInfo&) {
    last_sample_ns = now_ns();
    if (a.scenario == "qos") {
      Fail("a sample arrived over an incompatible QoS");
      return;
    }
    if (a.scenario == "fields") {
      std::lock_guard lock(mutex);
      const std::uint32_t key = KeyNumber(m);
      if (key > InstanceCount(keyed) || (keyed && key == 0)) {
        Fail("sample of unknown instance " + std::to_string(key));
        return;
      }
      const int index = next[key]++;
      const M expected = MakeSample<M>(index, keyed ? key : 0);
      if (const std::string f = FirstDifference(expected, m); !f.empty()) {
        Fail("instance " + std::to_string(key) + " sample " + std::to_string(index) + ": field '" +
             f + "' differs");
      }
    }
    ++received;
  };
  cb.on_instance_end = [&](const M& key, transport::InstanceEnd end) {
    if (end == transport::InstanceEnd::kDisposed && KeyNumber(key) == 2) disposed = true;
  };
  cb.on_deadline_missed = [&](const M* key, const transport::StatusCount& c) {
    if constexpr (keyed) {
      if (key == nullptr || KeyNumber(*key) != 1) Fail("deadline missed by an unknown instance");
    }
    // Count only misses that come after the writer stopped (no sample for 15 ms).
    if (received >= 10 && now_ns() - last_sample_ns > 15'000'000) missed_after_stop = c.total;
  };
  cb.on_incompatible_qos = [&](const transport::IncompatibleQos& q) {
    if (q.last_policy == "DEADLINE") incompatible = true;
  };
  cb.on_matched = [&](const transport::MatchStatus& m) {
    std::lock_guard lock(g_print);
    std::fprintf(stderr, "reader: %d writer(s) matched\n", m.current);
  };
  const std::string profile = a.scenario == "fields" ? kFieldsProfile : "palm.cycle.reliable";
  auto reader = p.CreateReader<M>(Topic(a), profile, std::move(cb));

  if (a.scenario == "qos") {
    if (!WaitFor([&] { return incompatible.load(); }, a.timeout_ms)) return 2;
    std::this_thread::sleep_for(300ms);  // a sample that flows anyway would fail the run
    std::printf("reader: incompatible DEADLINE reported, %d samples\n", received.load());
    if (g_failed) return 1;
    return Handshake(p, a) ? 0 : 2;
  }
  if (a.scenario == "fields") {
    const int expected = kSamples * static_cast<int>(InstanceCount(keyed));
    if (!WaitFor([&] { return received >= expected; }, a.timeout_ms)) {
      std::fprintf(stderr, "reader: %d of %d samples\n", received.load(), expected);
      return g_failed ? 1 : 2;
    }
    // Disposal crosses vendors only in part (measured; see docs/interop.md): Fast DDS 2.9
    // drops Cyclone's key-only dispose, and Cyclone cannot map Fast DDS's dispose of a key longer
    // than the 16-byte key hash (NodeDiagnostics' string key) to an instance. Check it where it
    // works.
    bool string_key = false;
    if constexpr (keyed) {
      string_key = std::is_same_v<std::decay_t<decltype(msg::KeyTraits<M>::Key(M{}))>, std::string>;
    }
    const bool cross = a.backend != a.peer;
    const bool dispose_visible = keyed && !(cross && a.backend == "fastdds") &&
                                 !(cross && a.backend == "cyclone" && string_key);
    if (dispose_visible && !WaitFor([&] { return disposed.load(); }, 3000)) {
      Fail("instance 2 was not seen disposed");
    }
    std::printf("reader: %d samples identical%s\n", received.load(),
                disposed ? ", instance 2 disposed" : "");
    if (g_failed) return 1;
    return Handshake(p, a) ? 0 : 2;
  }
  // deadline
  if (!WaitFor([&] { return missed_after_stop > 0; }, a.timeout_ms)) return 2;
  std::printf("reader: %d samples, then requested deadline missed\n", received.load());
  if (g_failed) return 1;
  return Handshake(p, a) ? 0 : 2;
}

// ---- ownership -------------------------------------------------------------------------------

std::atomic<bool> g_end{false}, g_destroy{false}, g_stop_writing{false};
void OnSignal(int signal) {
  if (signal == SIGUSR1)
    g_destroy = true;
  else if (signal == SIGUSR2)
    g_stop_writing = true;
  else
    g_end = true;
}
void InstallOwnershipSignals() {
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGTERM, SIGINT, SIGUSR1, SIGUSR2}) sigaction(s, &sa, nullptr);
}

std::int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

constexpr const char* kOwnershipTopic = "palm/test/ownership";
constexpr const char* kOwnershipProfile = "palm.cycle.reliable.exclusive";

int RunOwnershipWriter(Participant& p, const Args& a) {
  auto writer = p.CreateWriter<msg::WrenchCommand>(
      kOwnershipTopic, kOwnershipProfile, {},
      {.deadline_s = a.deadline_ms * 1e-3, .ownership_strength = a.strength});
  if (writer->ownership_strength() != a.strength) {
    Fail("the writer offers strength " + std::to_string(writer->ownership_strength()));
    return 1;
  }
  bool announced = false;
  msg::WrenchCommand w;
  w.replica = static_cast<std::uint32_t>(a.strength);
  w.fx = a.strength;
  auto next = std::chrono::steady_clock::now();
  while (!g_end) {
    if (g_destroy && writer) {
      writer.reset();
      std::printf("writer %d: destroyed at %lld\n", a.strength, static_cast<long long>(SteadyNs()));
      std::fflush(stdout);
    }
    if (writer && !announced && writer->matched() > 0) {
      announced = true;
      std::printf("{\"writer\": {\"strength\": %d, \"writing\": true}}\n", a.strength);
      std::fflush(stdout);
    }
    if (writer && !g_stop_writing) {
      ++w.step;
      w.stamp_ns = SteadyNs();
      (void)writer->Write(w);
    }
    next += 5ms;
    std::this_thread::sleep_until(next);
  }
  return 0;
}

int RunOwnershipReader(Participant& p, const Args& a) {
  std::mutex mutex;
  std::uint32_t owner = 0;
  std::int64_t last_ns = 0;
  std::uint64_t count = 0;
  std::map<std::uint32_t, std::uint64_t> samples;
  transport::ReaderCallbacks<msg::WrenchCommand> cb;
  cb.on_data = [&](const msg::WrenchCommand& w, const transport::SampleInfo&) {
    const std::int64_t now = SteadyNs();
    std::lock_guard lock(mutex);
    ++samples[w.replica];
    if (w.replica != owner || count == 0) {
      std::lock_guard print(g_print);
      std::printf("owner %u at %lld after %u (its last sample at %lld, %llu samples)\n", w.replica,
                  static_cast<long long>(now), owner, static_cast<long long>(last_ns),
                  static_cast<unsigned long long>(count));
      std::fflush(stdout);
      owner = w.replica;
      count = 0;
    }
    ++count;
    last_ns = now;
  };
  cb.on_incompatible_qos = [&](const transport::IncompatibleQos& q) {
    Fail("incompatible QoS: " + q.last_policy);
  };
  auto reader = p.CreateReader<msg::WrenchCommand>(
      kOwnershipTopic, kOwnershipProfile, std::move(cb), {.deadline_s = a.deadline_ms * 1e-3});
  while (!g_end && !g_failed) std::this_thread::sleep_for(5ms);
  std::lock_guard lock(mutex);
  for (const auto& [replica, n] : samples) {
    std::printf("samples of %u: %llu\n", replica, static_cast<unsigned long long>(n));
  }
  return g_failed ? 1 : 0;
}

template <class M>
int Run(const Args& a) {
  transport::ParticipantOptions o;
  o.backend = transport::ParseBackend(a.backend);
  o.domain_id = a.domain;
  o.name = "palm_interop_" + a.role;
  auto p = Participant::Create(o);
  int rc = 0;
  if (a.scenario == "ownership") {
    if constexpr (std::is_same_v<M, msg::WrenchCommand>) {
      rc = a.role == "writer" ? RunOwnershipWriter(*p, a) : RunOwnershipReader(*p, a);
    } else {
      throw std::invalid_argument("--scenario ownership needs --type WrenchCommand");
    }
  } else {
    rc = a.role == "writer" ? RunWriter<M>(*p, a) : RunReader<M>(*p, a);
  }
  p->RethrowListenerError();
  return rc;
}

constexpr const char* kUsage =
    "usage: palm_interop_peer --backend fastdds|cyclone --domain D --role writer|reader --type T\n"
    "                         --scenario fields|deadline|qos|ownership --peer fastdds|cyclone\n"
    "One side of a cross-vendor interop check, run as its own process by interop_test.\n"
    "  --backend fastdds|cyclone   this side's DDS vendor\n"
    "  --domain D                  DDS domain id\n"
    "  --role writer|reader        which side this process is\n"
    "  --type T                    the message type (ObjectState, FingerState, ...)\n"
    "  --scenario NAME             fields, deadline, qos or ownership (see the source's header)\n"
    "  --peer fastdds|cyclone      the other side's DDS vendor\n"
    "  --timeout-ms T              bound of the whole check (default 15000)\n"
    "  --strength S                ownership: the writer's ownership strength\n"
    "  --deadline-ms D             ownership: both sides' DEADLINE (default 50)\n"
    "  --help                      this text\n"
    "Exit 0 when the side saw what it must; 1 on a wrong sample or event; 2 on timeout.\n";

int Main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0) {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--backend")
      a.backend = v;
    else if (k == "--role")
      a.role = v;
    else if (k == "--peer")
      a.peer = v;
    else if (k == "--type")
      a.type = v;
    else if (k == "--scenario")
      a.scenario = v;
    else if (k == "--domain")
      a.domain = std::stoi(v);
    else if (k == "--timeout-ms")
      a.timeout_ms = std::stoi(v);
    else if (k == "--strength")
      a.strength = std::stoi(v);
    else if (k == "--deadline-ms")
      a.deadline_ms = std::stoi(v);
    else
      throw std::invalid_argument("unknown option " + k);
  }
  if (a.role != "writer" && a.role != "reader") throw std::invalid_argument("--role writer|reader");
  if (a.scenario != "fields" && a.scenario != "deadline" && a.scenario != "qos" &&
      a.scenario != "ownership") {
    throw std::invalid_argument("--scenario fields|deadline|qos|ownership");
  }
  if (a.scenario == "ownership") InstallOwnershipSignals();
#define PALM_RUN_TYPE(T) \
  if (a.type == #T) return Run<msg::T>(a);
  PALM_ALL_MESSAGES(PALM_RUN_TYPE)
#undef PALM_RUN_TYPE
  throw std::invalid_argument("unknown --type " + a.type);
}

}  // namespace
}  // namespace palm::testing

int main(int argc, char** argv) {
  return palm::core::RunMain(
      "palm_interop_peer", [&] { return palm::testing::Main(argc, argv); }, 3);
}
