#include "palm/runtime/node.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "palm/common/config_file.h"
#include "palm/common/quantile.h"
#include "palm/runtime/realtime.h"
#include "palm/transport/topics.h"

namespace palm::node {

void Flags::AddNodeOptions(NodeOptions* o) {
  Add("--config", "FILE", "scenario file (YAML; see deploy/scenarios/)",
      [o](const std::string& v) { o->config = v; });
  Require("--config");
  Add("--dds", "fastdds|cyclone", "DDS implementation (default fastdds)",
      [o](const std::string& v) {
        o->backend = transport::ParseBackend(v);
        if (o->backend == transport::Backend::kInMemory) {
          throw std::invalid_argument("--dds: inmemory works only inside one process");
        }
      });
  Add("--domain", "ID", "DDS domain id, 0..230 (default 0)", [o](const std::string& v) {
    o->domain_id = static_cast<int>(ParseCount("--domain", v, 0, 230));
  });
  Add("--network", "loopback|shm|default|udp|unicast",
      "network profile: loopback (this host only, default), shm (this host only, Fast DDS "
      "nodes share memory), default (multicast on every interface), udp (UDP only, for network "
      "namespaces), unicast (UDP, discovery by unicast to --peers, no multicast)",
      [o](const std::string& v) { o->network = v; });
  Add("--peers", "ADDR[,ADDR...]",
      "--network unicast: the IPv4 address of every host of the node set, this one's too "
      "(palm_peers writes the list from a deployment file; default and \"\": 127.0.0.1)",
      [o](const std::string& v) { o->peers = transport::ParsePeers(v); });
  Add("--share-dir", "DIR",
      "palm's shared files: dds/ (QoS profiles, Cyclone configurations), scenarios/, security/ "
      "(default: $PALM_SHARE_DIR when set, else <prefix>/share/palm of the executable's "
      "<prefix>/bin; in a build tree, the build's share/palm, the source's deploy/)",
      [o](const std::string& v) {
        if (v.empty()) throw std::invalid_argument("--share-dir: expected a directory");
        o->share_dir = v;
      });
  Add("--qos", "FILE", "QoS profiles (default <share dir>/dds/palm_qos.xml)",
      [o](const std::string& v) {
        core::CheckConfigFile(v);  // the vendor reads it: a device or a FIFO would hang it
        o->qos_file = v;
      });
  Add("--clock", "lockstep|realtime",
      "lockstep: the world waits for every live finger each step (deterministic); realtime: the "
      "world steps on the wall clock (default lockstep)",
      [o](const std::string& v) {
        if (v == "lockstep")
          o->clock = Clock::kLockstep;
        else if (v == "realtime")
          o->clock = Clock::kRealtime;
        else
          throw std::invalid_argument("--clock: expected lockstep or realtime, got '" + v + "'");
      });
  Add("--period", "SECONDS", "control period (default: the scenario's time step, 0.005)",
      [o](const std::string& v) { o->period_s = ParseDoubleIn("--period", v, 1e-4, 1.0); });
  Add("--deadline-periods", "N",
      "DEADLINE of per-cycle streams in periods (default 10; never under 50 ms, 200 ms in "
      "lockstep)",
      [o](const std::string& v) {
        o->deadline_periods = ParseDoubleIn("--deadline-periods", v, 1.0, 1000.0);
      });
  Add("--best-effort", "yes|no", "realtime only: best-effort per-cycle streams (default no)",
      [o](const std::string& v) {
        if (v != "yes" && v != "no") {
          throw std::invalid_argument("--best-effort: expected yes or no, got '" + v + "'");
        }
        o->best_effort = v == "yes";
      });
  Add("--rt-priority", "N",
      "SCHED_FIFO priority with memory locked, 1..98, or 0 for the normal scheduler (default "
      "with --clock realtime: 40 for the world, the fingers, the coordinator and the planner; "
      "lockstep: 0; a host that refuses is reported)",
      [o](const std::string& v) {
        o->rt_priority = static_cast<int>(ParseCount("--rt-priority", v, 0, 98));
      });
  Add("--cpus", "LIST|auto",
      "bind the node to these CPUs (0,2 or 1-3), or auto: world on CPU 0, coordinator and planner "
      "on the last, finger N on N mod the CPU count (default: unbound, the kernel places it; "
      "measured in docs/decisions/0011; a host that refuses is reported)",
      [o](const std::string& v) {
        ParseCpus(v, "", 1);  // the syntax now; "auto" is resolved with the node's name
        o->cpus = v;
      });
  AddSwitch(
      "--statistics",
      "Fast DDS: the node's statistics writers on (the _fastdds_statistics_* topics Fast DDS "
      "Monitor shows: latencies, throughput, RTPS traffic; default off); a Cyclone node has none",
      [o] { o->statistics = true; });
  Add("--report", "FILE",
      "at the end of the run, write the node's report to FILE as one JSON object: cycles, "
      "samples received, refusals, failed writes, deadline misses, loop times, context switches "
      "and allocations (the machine interface of benchmarks and tests; default: none)",
      [o](const std::string& v) {
        if (v.empty()) throw std::invalid_argument("--report: expected a file name");
        o->report = v;
      });
  Add("--security", "DIR",
      "DDS-Security on: authenticate with this node's identity in DIR (made by "
      "deploy/security/make_pki.sh; DIR/<role>/cert.pem, key.pem, permissions.p7s) and talk only "
      "to authenticated nodes, each allowed its role's streams (default: off)",
      [o](const std::string& v) {
        if (v.empty()) throw std::invalid_argument("--security: expected a directory");
        o->security_dir = v;
      });
}

std::string SecurityIdentity(const std::string& node_name) {
  std::string id = node_name;
  if (id.rfind("palm_", 0) == 0) id.erase(0, 5);
  const std::size_t r = id.rfind("_r");
  if (r != std::string::npos && r + 2 < id.size() &&
      id.find_first_not_of("0123456789", r + 2) == std::string::npos) {
    id.erase(r);
  }
  return id;
}

void Flags::AddReplicaOption(NodeOptions* o) {
  Add("--replica", "N",
      "hot standby: run as the replica of ownership strength N, 1..1000 (default: the only one). "
      "Every replica computes; readers take the samples of the live replica of the highest N. A "
      "replica that starts or was stalled writes only after warming up on fresh inputs",
      [o](const std::string& v) {
        o->replica = static_cast<int>(ParseCount("--replica", v, 1, 1000));
      });
}

namespace {
std::string g_log_name = "palm";
thread_local std::string t_log_name;  // "" : g_log_name
std::mutex g_log_mutex;
std::atomic<bool> g_stop{false};
std::atomic<bool> g_reload{false};

// A node ends within kStopGrace of the first stop signal whatever it is doing (start-up, a wait
// in a vendor's library): the signal arms an alarm that ends the process if it is still running.
constexpr unsigned kStopGrace = 5;  // [s]

void HandleSignal(int) {
  if (!g_stop.exchange(true)) ::alarm(kStopGrace);
}

void HandleReload(int) {
  g_reload = true;
}

void HandleAlarm(int) {
  static const char kMessage[] =
      "palm: the node did not end within 5 s of its stop signal: exiting now\n";
  [[maybe_unused]] const ssize_t n = ::write(STDERR_FILENO, kMessage, sizeof kMessage - 1);
  ::_exit(1);
}
}  // namespace

void SetLogName(const std::string& name) {
  g_log_name = name;
}

void SetThreadLogName(const std::string& name) {
  t_log_name = name;
}

void Log(const char* format, ...) {
  char text[1024];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  const double t =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::lock_guard lock(g_log_mutex);
  std::fprintf(stderr, "%.3f [%s] %s\n", t,
               t_log_name.empty() ? g_log_name.c_str() : t_log_name.c_str(), text);
  std::fflush(stderr);
}

void InstallStopHandlers() {
  struct sigaction sa = {};
  sa.sa_handler = HandleSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  struct sigaction alarm_action = {};
  alarm_action.sa_handler = HandleAlarm;
  sigemptyset(&alarm_action.sa_mask);
  sigaction(SIGALRM, &alarm_action, nullptr);
}

bool StopRequested() {
  return g_stop;
}

void InstallReloadHandler() {
  struct sigaction sa = {};
  sa.sa_handler = HandleReload;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGHUP, &sa, nullptr);
}

bool TakeReloadRequest() {
  return g_reload.exchange(false);
}

const char* ToString(Refusal r) {
  switch (r) {
    case Refusal::kNonFinite:
      return "non_finite";
    case Refusal::kOutOfRange:
      return "out_of_range";
    case Refusal::kNoSuchFinger:
      return "no_such_finger";
    case Refusal::kOtherPartition:
      return "other_partition";
    case Refusal::kBadDescriptor:
      return "bad_descriptor";
    case Refusal::kNoIncarnation:
      return "no_incarnation";
    case Refusal::kIdHeld:
      return "id_held";
    case Refusal::kOtherIncarnation:
      return "other_incarnation";
  }
  return "unknown";
}

std::uint64_t Counters::CountRefusal(const char* topic, Refusal why) {
  ++rejected;
  std::lock_guard lock(tally_mutex_);
  return ++refusals_[{topic, why}];
}

std::uint64_t Counters::CountMessage(const char* format) {
  std::lock_guard lock(tally_mutex_);
  return ++messages_[format];
}

void Counters::CountEvent(const char* name) {
  std::lock_guard lock(tally_mutex_);
  ++events_[name];
}

std::map<std::string, std::map<std::string, std::uint64_t>> Counters::refusals() const {
  std::lock_guard lock(tally_mutex_);
  std::map<std::string, std::map<std::string, std::uint64_t>> out;
  for (const auto& [key, n] : refusals_) out[key.first][ToString(key.second)] = n;
  return out;
}

std::map<std::string, std::uint64_t> Counters::events() const {
  std::lock_guard lock(tally_mutex_);
  return events_;
}

void Refuse(Counters& counters, const char* topic, Refusal why, const char* format, ...) {
  // Each message of refusal (its format, per node's counters) is logged its first 10 times, then
  // every 1000th time: a flood of one kind neither floods the log nor hides another kind (a
  // LEAVING state of another incarnation among that incarnation's ordinary states).
  counters.CountRefusal(topic, why);
  const std::uint64_t of_kind = counters.CountMessage(format);
  if (of_kind > 10 && of_kind % 1000 != 0) return;
  const std::uint64_t n = counters.rejected.load();
  char text[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  Log("%s (%llu refused so far)", text, static_cast<unsigned long long>(n));
}

void FingerInbox::Announce(const msg::FingerDescriptor& d) {
  std::lock_guard lock(mutex_);
  members_.insert(d.finger_id);
  pending_.removed.erase(d.finger_id);
  pending_.announced[d.finger_id] = d;
}

bool FingerInbox::Remove(std::uint32_t id, const char* why) {
  std::lock_guard lock(mutex_);
  pending_.announced.erase(id);
  if (members_.erase(id) == 0) return false;
  pending_.removed.insert(id);
  Log("finger %u out: %s", id, why);
  return true;
}

void FingerInbox::Forget(std::uint32_t id) {
  std::lock_guard lock(mutex_);
  members_.erase(id);
}

FingerInbox::Changes FingerInbox::Take() {
  std::lock_guard lock(mutex_);
  Changes out;
  std::swap(out, pending_);
  return out;
}

bool FingerInbox::IsMember(std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  return members_.count(id) != 0;
}

LoopStats::LoopStats() : ring_(kWindow, 0.0), scratch_(kWindow, 0.0) {}

void LoopStats::Add(double seconds) {
  ring_[count_++ % kWindow] = seconds;
}

void LoopStats::Percentiles(double* p50, double* p99, double* max) const {
  const std::size_t n = std::min<std::uint64_t>(count_, kWindow);
  if (n == 0) {
    *p50 = *p99 = *max = 0.0;
    return;
  }
  std::copy(ring_.begin(), ring_.begin() + static_cast<long>(n), scratch_.begin());
  auto begin = scratch_.begin(), end = scratch_.begin() + static_cast<long>(n);
  *p50 = core::QuantileInPlace(begin, end, 0.50);
  *p99 = core::QuantileInPlace(begin, end, 0.99);
  *max = *std::max_element(begin, end);
}

StreamStats::Stream* StreamStats::Find(const char* topic, std::int32_t finger) {
  for (std::size_t i = 0; i < used_; ++i) {
    Stream& s = streams_[i];
    if (s.finger == finger && std::strcmp(s.topic, topic) == 0) return &s;
  }
  if (used_ == streams_.size()) return nullptr;
  Stream& s = streams_[used_++];
  s = Stream{};
  s.topic = topic;
  s.finger = finger;
  return &s;
}

void StreamStats::OnSample(const char* topic, std::int32_t finger, double latency_s) {
  std::lock_guard lock(mutex_);
  Stream* s = Find(topic, finger);
  if (s == nullptr) return;
  ++s->samples;
  if (std::isnan(latency_s)) return;
  s->latency[s->stamped++ % kLatencies] = latency_s;
  s->max_s = s->stamped == 1 ? latency_s : std::max(s->max_s, latency_s);
}

void StreamStats::OnDeadlineMissed(const char* topic, std::int32_t finger, std::uint32_t change) {
  std::lock_guard lock(mutex_);
  if (Stream* s = Find(topic, finger)) s->deadline_missed += change;
}

void StreamStats::Report(double window_s, msg::NodeDiagnostics* d) {
  std::lock_guard lock(mutex_);
  // Streams silent for kSilentReports reports make room (the last entry takes the place).
  for (std::size_t i = 0; i < used_;) {
    Stream& s = streams_[i];
    if (s.samples == 0 && ++s.silent_reports >= kSilentReports) {
      s = streams_[--used_];
      continue;
    }
    if (s.samples > 0) s.silent_reports = 0;
    ++i;
  }
  d->streams = static_cast<std::uint32_t>(used_);
  for (std::size_t i = 0; i < msg::kMaxStreams; ++i) {
    const bool used = i < used_;
    Stream& s = streams_[i];
    d->stream_topic[i] = used ? topics::StreamTopicNumber(s.topic) : 0;
    d->stream_finger[i] = used ? s.finger : -1;
    d->stream_samples[i] = used ? s.samples : 0;
    d->stream_rate_hz[i] = used && window_s > 0.0 ? s.samples / window_s : 0.0;
    d->stream_deadline_missed[i] = used ? s.deadline_missed : 0;
    const std::size_t n = used ? std::min<std::size_t>(s.stamped, kLatencies) : 0;
    std::copy(s.latency.begin(), s.latency.begin() + static_cast<long>(n), scratch_.begin());
    auto begin = scratch_.begin(), end = scratch_.begin() + static_cast<long>(n);
    d->stream_latency_p50_s[i] = core::QuantileInPlace(begin, end, 0.50);
    d->stream_latency_p99_s[i] = core::QuantileInPlace(begin, end, 0.99);
    d->stream_latency_max_s[i] = n > 0 ? s.max_s : 0.0;
    if (used) {
      s.samples = 0;
      s.stamped = 0;
      s.max_s = 0.0;
    }
  }
}

Diagnostics::Diagnostics(transport::Participant& participant, std::string node,
                         std::atomic<std::uint64_t>* write_failures, StreamStats* streams)
    : participant_(participant),
      node_(std::move(node)),
      writer_(
          participant.CreateWriter<msg::NodeDiagnostics>("palm/diagnostics", "palm.diagnostics")),
      streams_(streams),
      last_(std::chrono::steady_clock::now()) {
  writer_->CountFailuresIn(write_failures);
}

void Diagnostics::Tick(std::uint64_t step, const LoopStats& loop, const Counters& counters) {
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::seconds(1)) return;
  Publish(step, loop, counters);
}

void Diagnostics::Publish(std::uint64_t step, const LoopStats& loop, const Counters& counters) {
  const auto now = std::chrono::steady_clock::now();
  const double window_s = std::chrono::duration<double>(now - last_).count();
  last_ = now;
  msg::NodeDiagnostics& d = report_;  // kept: its strings are not made anew each second
  d.node = node_;
  d.step = step;
  d.stamp_ns = NowNs();
  d.cycles = loop.count();
  d.deadline_missed = counters.deadline_missed;
  d.offered_deadline_missed = counters.offered_deadline_missed;
  d.rejected_samples = counters.rejected_total();
  d.incompatible_qos = counters.incompatible_qos;
  d.listener_errors = participant_.listener_errors();
  d.live_fingers = counters.live_fingers;
  d.write_failures = counters.write_failures;
  loop.Percentiles(&d.loop_time_p50_s, &d.loop_time_p99_s, &d.loop_time_max_s);
  if (streams_ != nullptr) streams_->Report(window_s, &d);
  (void)writer_->Write(d);  // a failure is counted in the node's write_failures
}

std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

std::unique_ptr<transport::Participant> MakeParticipant(
    const NodeOptions& o, std::shared_ptr<transport::InMemoryBus> bus) {
  transport::ParticipantOptions p;
  p.backend = o.backend;
  p.domain_id = o.domain_id;
  p.name = o.name;
  p.network = o.network;
  p.peers = o.peers;
  p.qos_file = o.qos_file;
  p.share_dir = o.share_dir;
  p.bus = std::move(bus);
  p.security = {o.security_dir, SecurityIdentity(o.name)};
  p.statistics = o.statistics;
  return transport::Participant::Create(p);
}

int RunMain(const std::string& name, const std::function<int()>& body) {
  SetLogName(name);
  return RunGuarded(body);
}

int RunGuarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const transport::SecurityError& e) {
    Log("error: %s", e.what());
    return transport::kSecurityExitCode;
  } catch (const std::exception& e) {
    Log("error: %s", e.what());
    return 2;
  }
}

int RunReplicatedNode(int argc, char** argv, const std::string& name, const std::string& summary,
                      const std::function<int(const NodeOptions&)>& run) {
  return RunMain(name, [&] {
    NodeOptions o;
    o.name = name;
    Flags flags(name, summary);
    flags.AddNodeOptions(&o);
    flags.AddReplicaOption(&o);
    if (!flags.Parse(argc, argv)) return 0;
    if (o.replica >= 0) {
      o.name += "_r" + std::to_string(o.replica);
      SetLogName(o.name);
    }
    InstallStopHandlers();
    return run(o);
  });
}

}  // namespace palm::node
