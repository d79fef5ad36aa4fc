// palm_chain_floor: the distributed cycle's chain of hops with no computation, the floor the node
// set's cycle is compared with (bench/cycle_bench.py runs it beside each node-set configuration).
//
// The process layout is the node set's: one world-like process (this one), one planner-like, one
// coordinator-like and N finger-like processes (this executable re-run with --child), or, with
// --fingers-per-process K, finger hosts of K fingers each (as palm_finger --id 0,1,2,3: over DDS
// one participant per finger in the host's process; over UDP one socket per host). Each hop
// carries a sample of the size of the real message of that hop; every relay answers at once from
// its receive path (DDS: the reader's listener; UDP: a blocking recv loop), nothing is computed:
//
//   world --ObjectState--> planner --WrenchCommand--> coordinator
//   world --ObjectState--> coordinator
//   world --JointState[i]--> finger i --FingerState[i]--> coordinator
//   coordinator (once it has the wrench, the object state and all N finger states of step k)
//           --FingerCommand[i]--> finger i --FingerActuation[i]--> world
//
// The world-like process steps on the wall clock at --rate and measures what palm_world measures:
// its samples of step k out to every finger's actuation of step k in (its main thread waits, woken
// by the DDS listener, as palm_world's does). A step whose answers do not all come within the
// deadline (the nodes' realtime deadline, max(10 periods, 50 ms)) is counted as lost.
//
//   --transport udp      plain UDP sockets on 127.0.0.1, one datagram per hop and destination
//                        (best-effort by nature: --reliability is ignored)
//   --transport fastdds|cyclone|mixed
//                        bare DDS through palm's transport seam (no node logic): palm's topics and
//                        generated types (msg::ObjectState ... msg::FingerActuation), the same QoS
//                        profile as the nodes (palm.cycle.reliable / palm.cycle.best_effort) and
//                        the same deadline.
//   --fan-out per-finger (default) as the nodes: each finger's JointState and FingerCommand
//                        samples in the finger's own DDS partition (topics::FingerPartition), one
//                        writer per finger, so a finger-like process receives its own only;
//             keyed      the topology before partitions: one writer, every finger-like process
//                        reads every finger's sample of the keyed topics and keeps its own (N x N
//                        deliveries a hop), for the before/after.
//                        mixed: the vendors of bench/cycle_bench.py's mixed node set (world and
//                        coordinator Fast DDS, planner Cyclone, finger i Fast DDS when i is even).
//
// Output: one JSON line {"palm_chain_floor":{...}} with cycle_p50_s, cycle_p99_s, cycle_max_s over
// every measured step (after a warm-up), complete and lost cycles, and the wake-ups (context
// switches of every thread, from /proc) per measured cycle of the world-like process, the
// planner-like, the coordinator-like and, per finger, the finger-like processes' (their sum over
// the fingers: a host's shared among its fingers); then, as each DDS child ends, a line
// {"palm_chain_child":{...}} with the samples it received and the answers it wrote (and the fingers
// it relays). Network: 127.0.0.1 only (DDS
// network profile "loopback"), on the --domain given. Every child is ended by PID (SIGTERM, then
// SIGKILL), dies with this process (PR_SET_PDEATHSIG) and exits by itself after a time bound.

#include <arpa/inet.h>
#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "palm/bench/child.h"
#include "palm/bench/loopback.h"
#include "palm/common/flags.h"
#include "palm/common/quantile.h"
#include "palm/common/run_main.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm::bench {
namespace {

namespace tp = palm::transport;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
std::atomic<std::uint64_t> g_in{0}, g_out{0};  // samples received and sent by a DDS child (debug)
void OnSignal(int) {
  g_stop.store(true);
}

Clock::duration Seconds(double s) {
  return std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(s));
}
double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

struct Config {
  std::string transport = "udp";  // udp | fastdds | cyclone | mixed
  bool best_effort = false;
  bool per_finger = true;  // --fan-out per-finger | keyed
  int fingers = 3;
  int per_process = 1;  // --fingers-per-process: fingers of a finger-like process (a host)
  double rate_hz = 200;
  double seconds = 3;
  double warmup_s = 0.3;
  double start_timeout_s = 30;
  int domain = 150;
  double period() const { return 1.0 / rate_hz; }
  // The nodes' realtime deadline (node::DeadlineFor): max(10 periods, period + 3 ms, 50 ms).
  double deadline() const { return std::max({10 * period(), period() + 0.003, 0.05}); }
  bool qos_deadline =
      true;  // --qos-deadline yes|no: the DEADLINE QoS on every endpoint (the nodes')
  /// The endpoints' DEADLINE: the nodes' deadline, or none (an infinite period) with --qos-deadline
  /// no.
  double endpoint_deadline() const { return qos_deadline ? deadline() : -1.0; }
  const char* profile() const {
    return best_effort ? topics::kCycleBestEffort : topics::kCycleReliable;
  }
  int finger_processes() const { return (fingers + per_process - 1) / per_process; }
};

// Process indices: 0 world, 1 planner, 2 coordinator, 3 + j the finger-like process j, which
// relays fingers j * K .. j * K + K - 1 (K = --fingers-per-process; 1: finger j alone).
constexpr int kWorld = 0, kPlanner = 1, kCoordinator = 2, kFirstFinger = 3;
int ProcessOfFinger(const Config& c, int finger) {
  return kFirstFinger + finger / c.per_process;
}
std::vector<std::uint32_t> FingersOf(const Config& c, int process) {
  std::vector<std::uint32_t> out;
  for (int i = (process - kFirstFinger) * c.per_process;
       i < std::min(c.fingers, (process - kFirstFinger + 1) * c.per_process); ++i) {
    out.push_back(static_cast<std::uint32_t>(i));
  }
  return out;
}

std::string VendorOf(const Config& c, int process) {
  const std::string& transport = c.transport;
  if (transport != "mixed") return transport;
  // bench/cycle_bench.py: world and coordinator vendor(0), planner vendor(1), finger i vendor(i).
  // A host: the vendor of its first finger.
  const int i = process == kWorld || process == kCoordinator ? 0
                : process == kPlanner                        ? 1
                                      : (process - kFirstFinger) * c.per_process;
  return i % 2 == 0 ? "fastdds" : "cyclone";
}

// ------------------------------------------------------------------------------ processes

// ------------------------------------------------------------------------------------ UDP

// Datagram sizes: the XCDR1 size of each palm message plus the 4-byte encapsulation header
// (ObjectState 64, WrenchCommand 64, JointState 136, FingerState 100, FingerCommand 64,
// FingerActuation 40 bytes of CDR; see idl/palm.idl).
enum Kind : std::uint8_t { kObject = 1, kWrench, kJoints, kState, kCommand, kActuation };
std::size_t SizeOf(Kind k) {
  switch (k) {
    case kObject:
      return 68;
    case kWrench:
      return 68;
    case kJoints:
      return 140;
    case kState:
      return 104;
    case kCommand:
      return 68;
    case kActuation:
      return 44;
  }
  return 64;
}
struct Header {
  std::uint8_t kind;
  std::uint8_t pad[3];
  std::uint32_t finger;
  std::uint64_t step;
};
constexpr std::size_t kMaxDatagram = 256;

int UdpSocket(std::uint16_t* port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);  // no CLOEXEC: the children inherit theirs
  if (fd < 0) throw std::runtime_error("socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind");
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  *port = ntohs(a.sin_port);
  return fd;
}

class UdpEndpoint {
 public:
  UdpEndpoint(int fd, std::vector<std::uint16_t> ports) : fd_(fd) {
    for (std::uint16_t p : ports) {
      sockaddr_in a{};
      a.sin_family = AF_INET;
      a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
      a.sin_port = htons(p);
      peers_.push_back(a);
    }
  }
  void Send(int to, Kind kind, std::uint32_t finger, std::uint64_t step) {
    std::array<char, kMaxDatagram> buf{};
    Header h{kind, {}, finger, step};
    std::memcpy(buf.data(), &h, sizeof h);
    sendto(fd_, buf.data(), SizeOf(kind), 0, reinterpret_cast<const sockaddr*>(&peers_.at(to)),
           sizeof(sockaddr_in));
  }
  /// Waits up to `timeout_ms` for a datagram; false on timeout or signal.
  bool Receive(Header* h, int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    std::array<char, kMaxDatagram> buf{};
    const ssize_t n = recv(fd_, buf.data(), buf.size(), 0);
    if (n < static_cast<ssize_t>(sizeof(Header))) return false;
    std::memcpy(h, buf.data(), sizeof *h);
    return true;
  }

 private:
  int fd_;
  std::vector<sockaddr_in> peers_;
};

// The coordinator's join: a step is answered once its wrench, object state and every finger's
// state are in. Steps older than the newest by more than a few are forgotten (lost on the way).
class Join {
 public:
  explicit Join(int fingers) : fingers_(fingers) {}
  /// Notes one input of `step`; true when this completes the step (answer it now).
  bool Note(std::uint64_t step, Kind kind, std::uint32_t finger) {
    if (step + 8 < newest_ || answered_.count(step) != 0) return false;
    newest_ = std::max(newest_, step);
    Pending& p = pending_[step];
    if (p.states.empty()) p.states.assign(static_cast<std::size_t>(fingers_), false);
    if (kind == kWrench) p.wrench = true;
    if (kind == kObject) p.object = true;
    if (kind == kState && finger < p.states.size() && !p.states[finger]) {
      p.states[finger] = true;
      ++p.count;
    }
    const bool done = p.wrench && p.object && p.count == fingers_;
    if (done) answered_[step] = true;
    // Forget old steps.
    while (!pending_.empty() &&
           (done ? pending_.begin()->first <= step : pending_.begin()->first + 8 < newest_)) {
      pending_.erase(pending_.begin());
    }
    while (!answered_.empty() && answered_.begin()->first + 16 < newest_) {
      answered_.erase(answered_.begin());
    }
    return done;
  }

 private:
  struct Pending {
    bool wrench = false, object = false;
    int count = 0;
    std::vector<bool> states;
  };
  int fingers_;
  std::uint64_t newest_ = 0;
  std::map<std::uint64_t, Pending> pending_;
  std::map<std::uint64_t, bool> answered_;
};

int UdpChild(const Config& c, int process, int fd, const std::vector<std::uint16_t>& ports,
             double max_life_s) {
  const int fingers = c.fingers;
  UdpEndpoint ep(fd, ports);
  Join join(fingers);
  const auto born = Clock::now();
  const std::vector<std::uint32_t> mine =
      process >= kFirstFinger ? FingersOf(c, process) : std::vector<std::uint32_t>{};
  const auto relays = [&](std::uint32_t f) {
    return std::find(mine.begin(), mine.end(), f) != mine.end();
  };
  Header h{};
  while (!g_stop.load() && Since(born) < max_life_s) {
    if (!ep.Receive(&h, 100)) continue;
    if (process == kPlanner) {
      if (h.kind == kObject) ep.Send(kCoordinator, kWrench, 0, h.step);
    } else if (process == kCoordinator) {
      if (join.Note(h.step, static_cast<Kind>(h.kind), h.finger)) {
        for (int i = 0; i < fingers; ++i) {
          ep.Send(ProcessOfFinger(c, i), kCommand, static_cast<std::uint32_t>(i), h.step);
        }
      }
    } else if (h.kind == kJoints && relays(h.finger)) {
      ep.Send(kCoordinator, kState, h.finger, h.step);
    } else if (h.kind == kCommand && relays(h.finger)) {
      ep.Send(kWorld, kActuation, h.finger, h.step);
    }
  }
  return 0;
}

// ------------------------------------------------------------------------------------ DDS

int DdsChild(const Config& c, int process, double max_life_s) {
  const std::string vendor = VendorOf(c, process);
  // A finger-like process: one participant per finger it relays (the first also the `participant`
  // below, which the planner and coordinator branches use alone).
  std::vector<std::unique_ptr<tp::Participant>> fingers;
  const std::vector<std::uint32_t> mine =
      process >= kFirstFinger ? FingersOf(c, process) : std::vector<std::uint32_t>{};
  std::unique_ptr<tp::Participant> participant;
  if (mine.empty()) {
    participant = LoopbackParticipant(vendor, c.domain, "palm_chain_" + std::to_string(process));
  }
  const tp::EndpointOptions dl{.deadline_s = c.endpoint_deadline()};
  const char* profile = c.profile();
  // The wrench and command streams are the hot-standby ones (EXCLUSIVE ownership), as the nodes'.
  const std::string exclusive = std::string(profile) + ".exclusive";
  std::mutex mu;  // the coordinator's join (its inputs arrive on several listener threads)
  Join join(c.fingers);
  // Writers first (the listeners below write to them), readers last; destroyed in reverse.
  std::unique_ptr<tp::Writer<msg::WrenchCommand>> wrench;
  std::vector<std::unique_ptr<tp::Writer<msg::FingerCommand>>> commands;  // one, or one per finger
  std::vector<std::unique_ptr<tp::Writer<msg::FingerState>>> states;      // one per finger relayed
  std::vector<std::unique_ptr<tp::Writer<msg::FingerActuation>>> actuations;
  std::vector<std::shared_ptr<void>> readers;
  std::vector<std::function<int()>> matched;  // debug: matched remote endpoints of each reader
  auto keep = [&](auto reader) {
    std::shared_ptr<typename decltype(reader)::element_type> r = std::move(reader);
    matched.push_back([r] { return r->matched(); });
    readers.push_back(r);
  };
  if (process == kPlanner) {
    wrench = participant->CreateWriter<msg::WrenchCommand>(topics::kWrench, exclusive, {}, dl);
    keep(participant->CreateReader<msg::ObjectState>(
        topics::kObjectState, profile,
        {.on_data =
             [&](const msg::ObjectState& s, const tp::SampleInfo&) {
               ++g_in;
               msg::WrenchCommand w;
               w.step = s.step;
               if (wrench->Write(w)) ++g_out;
             }},
        dl));
  } else if (process == kCoordinator) {
    for (int i = 0; i < (c.per_finger ? c.fingers : 1); ++i) {
      tp::EndpointOptions e = dl;
      if (c.per_finger) e.partition = topics::FingerPartition(static_cast<std::uint32_t>(i));
      commands.push_back(
          participant->CreateWriter<msg::FingerCommand>(topics::kFingerCommand, exclusive, {}, e));
    }
    auto note = [&](std::uint64_t step, Kind kind, std::uint32_t finger) {
      bool done = false;
      ++g_in;
      {
        std::lock_guard lock(mu);
        done = join.Note(step, kind, finger);
      }
      if (!done) return;
      msg::FingerCommand m;
      m.step = step;
      for (int i = 0; i < c.fingers; ++i) {
        m.finger_id = static_cast<std::uint32_t>(i);
        if (commands[c.per_finger ? static_cast<std::size_t>(i) : 0]->Write(m)) ++g_out;
      }
    };
    keep(participant->CreateReader<msg::WrenchCommand>(
        topics::kWrench, exclusive,
        {.on_data = [&, note](const msg::WrenchCommand& w,
                              const tp::SampleInfo&) { note(w.step, kWrench, 0); }},
        dl));
    keep(participant->CreateReader<msg::ObjectState>(
        topics::kObjectState, profile,
        {.on_data = [&, note](const msg::ObjectState& s,
                              const tp::SampleInfo&) { note(s.step, kObject, 0); }},
        dl));
    keep(participant->CreateReader<msg::FingerState>(
        topics::kFingerState, profile,
        {.on_data = [&, note](const msg::FingerState& s,
                              const tp::SampleInfo&) { note(s.step, kState, s.finger_id); }},
        dl));
  } else {
    states.resize(mine.size());
    actuations.resize(mine.size());
    for (std::size_t k = 0; k < mine.size(); ++k) {
      const std::uint32_t me = mine[k];
      fingers.push_back(
          LoopbackParticipant(vendor, c.domain, "palm_chain_finger_" + std::to_string(me)));
      tp::Participant& p = *fingers.back();
      tp::EndpointOptions own = dl;  // its own partition, or the default one (keyed)
      if (c.per_finger) own.partition = topics::FingerPartition(me);
      auto* state =
          (states[k] = p.CreateWriter<msg::FingerState>(topics::kFingerState, profile, {}, dl))
              .get();
      auto* actuation = (actuations[k] = p.CreateWriter<msg::FingerActuation>(
                             topics::kFingerActuation, profile, {}, dl))
                            .get();
      keep(p.CreateReader<msg::JointState>(
          topics::kJointState, profile,
          {.on_data =
               [state, me](const msg::JointState& js, const tp::SampleInfo&) {
                 ++g_in;
                 if (js.finger_id != me) return;  // another finger's instance
                 msg::FingerState s;
                 s.finger_id = me;
                 s.step = js.step;
                 if (state->Write(s)) ++g_out;
               }},
          own));
      keep(p.CreateReader<msg::FingerCommand>(
          topics::kFingerCommand, exclusive,
          {.on_data =
               [actuation, me](const msg::FingerCommand& cmd, const tp::SampleInfo&) {
                 ++g_in;
                 if (cmd.finger_id != me) return;
                 msg::FingerActuation a;
                 a.finger_id = me;
                 a.step = cmd.step;
                 if (actuation->Write(a)) ++g_out;
               }},
          own));
    }
  }
  const auto born = Clock::now();
  while (!g_stop.load() && Since(born) < max_life_s) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (std::getenv("PALM_CHAIN_DEBUG") !=
      nullptr) {  // counts; matched = at exit (peers may be gone)
    std::string m;
    for (auto& f : matched) m += " " + std::to_string(f());
    std::fprintf(stderr, "palm_chain_floor child %d (%s): %llu in, %llu out, matched%s\n", process,
                 vendor.c_str(), static_cast<unsigned long long>(g_in.load()),
                 static_cast<unsigned long long>(g_out.load()), m.c_str());
  }
  std::printf(
      "{\"palm_chain_child\":{\"process\":%d,\"role\":\"%s\",\"received\":%llu,"
      "\"written\":%llu,\"fingers\":%zu}}\n",
      process,
      process == kPlanner       ? "planner"
      : process == kCoordinator ? "coordinator"
                                : "finger",
      static_cast<unsigned long long>(g_in.load()), static_cast<unsigned long long>(g_out.load()),
      mine.size());
  std::fflush(stdout);
  readers.clear();
  wrench.reset();
  commands.clear();
  states.clear();
  actuations.clear();
  participant.reset();
  fingers.clear();
  return 0;
}

// ---------------------------------------------------------------------------------- world

/// The world's side of one transport: sends step k, waits for its N answers.
class WorldLink {
 public:
  virtual ~WorldLink() = default;
  /// True once the chain is connected (DDS: endpoints matched).
  virtual bool Ready() = 0;
  virtual void Send(std::uint64_t step) = 0;
  /// Waits until every finger answered `step` or `until`; true when all answered.
  virtual bool Wait(std::uint64_t step, Clock::time_point until) = 0;
};

class UdpWorld final : public WorldLink {
 public:
  UdpWorld(int fd, std::vector<std::uint16_t> ports, const Config& c)
      : ep_(fd, std::move(ports)), c_(c), fingers_(c.fingers) {}
  bool Ready() override { return true; }
  void Send(std::uint64_t step) override {
    step_ = step;
    seen_.assign(static_cast<std::size_t>(fingers_), false);
    count_ = 0;
    ep_.Send(kPlanner, kObject, 0, step);
    ep_.Send(kCoordinator, kObject, 0, step);
    for (int i = 0; i < fingers_; ++i) {
      ep_.Send(ProcessOfFinger(c_, i), kJoints, static_cast<std::uint32_t>(i), step);
    }
  }
  bool Wait(std::uint64_t step, Clock::time_point until) override {
    Header h{};
    while (count_ < fingers_) {
      const auto left = std::chrono::duration_cast<std::chrono::microseconds>(until - Clock::now());
      if (left.count() <= 0 || g_stop.load()) return false;
      if (!ep_.Receive(&h, static_cast<int>((left.count() + 999) / 1000))) continue;
      if (h.kind == kActuation && h.step == step && h.finger < seen_.size() && !seen_[h.finger]) {
        seen_[h.finger] = true;
        ++count_;
      }
    }
    return true;
  }

 private:
  UdpEndpoint ep_;
  const Config c_;
  int fingers_;
  std::uint64_t step_ = 0;
  std::vector<bool> seen_;
  int count_ = 0;
};

class DdsWorld final : public WorldLink {
 public:
  explicit DdsWorld(const Config& c) : fingers_(c.fingers) {
    participant_ = LoopbackParticipant(VendorOf(c, kWorld), c.domain, "palm_chain_world");
    const tp::EndpointOptions dl{.deadline_s = c.endpoint_deadline()};
    object_ =
        participant_->CreateWriter<msg::ObjectState>(topics::kObjectState, c.profile(), {}, dl);
    for (int i = 0; i < (c.per_finger ? c.fingers : 1); ++i) {
      tp::EndpointOptions e = dl;
      if (c.per_finger) e.partition = topics::FingerPartition(static_cast<std::uint32_t>(i));
      joints_.push_back(
          participant_->CreateWriter<msg::JointState>(topics::kJointState, c.profile(), {}, e));
    }
    actuation_ = participant_->CreateReader<msg::FingerActuation>(
        topics::kFingerActuation, c.profile(),
        {.on_data =
             [this](const msg::FingerActuation& a, const tp::SampleInfo&) {
               {
                 std::lock_guard lock(mu_);
                 if (a.step != step_ || a.finger_id >= seen_.size() || seen_[a.finger_id]) return;
                 seen_[a.finger_id] = true;
                 ++count_;
               }
               cv_.notify_one();
             }},
        dl);
  }
  ~DdsWorld() override {
    actuation_.reset();
    joints_.clear();
    object_.reset();
    participant_.reset();
  }
  bool Ready() override {
    // Keyed: the one joint-state writer matched by every finger; per finger: each by its own.
    const int each = joints_.size() == 1 ? fingers_ : 1;
    for (const auto& w : joints_) {
      if (w->matched() < each) return false;
    }
    return object_->matched() >= 2 && actuation_->matched() >= fingers_;
  }
  void Send(std::uint64_t step) override {
    {
      std::lock_guard lock(mu_);
      step_ = step;
      seen_.assign(static_cast<std::size_t>(fingers_), false);
      count_ = 0;
    }
    msg::ObjectState o;
    o.step = step;
    (void)object_->Write(o);
    msg::JointState js;
    js.step = step;
    for (int i = 0; i < fingers_; ++i) {
      js.finger_id = static_cast<std::uint32_t>(i);
      (void)joints_[joints_.size() == 1 ? 0 : static_cast<std::size_t>(i)]->Write(js);
    }
  }
  bool Wait(std::uint64_t step, Clock::time_point until) override {
    std::unique_lock lock(mu_);
    return cv_.wait_until(lock, until, [&] {
      return g_stop.load() || (step_ == step && count_ == fingers_);
    }) && !g_stop.load();
  }

 private:
  int fingers_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::uint64_t step_ = ~std::uint64_t{0};
  std::vector<bool> seen_;
  int count_ = 0;
  std::unique_ptr<tp::Participant> participant_;
  std::unique_ptr<tp::Writer<msg::ObjectState>> object_;
  std::vector<std::unique_ptr<tp::Writer<msg::JointState>>> joints_;  // one, or one per finger
  std::unique_ptr<tp::Reader<msg::FingerActuation>> actuation_;
};

/// Calls `read` with the open /proc/PID/task/TID/`file` of every thread of `pid`; false when the
/// process is gone. A thread that ended between two readings takes its counts with it.
template <class Read>
bool ForEachThreadFile(pid_t pid, const char* file, Read read) {
  const std::string dir = "/proc/" + std::to_string(pid) + "/task";
  DIR* d = opendir(dir.c_str());
  if (d == nullptr) return false;
  while (const dirent* e = readdir(d)) {
    if (e->d_name[0] == '.') continue;
    std::FILE* f = std::fopen((dir + "/" + e->d_name + "/" + file).c_str(), "r");
    if (f == nullptr) continue;
    read(f);
    std::fclose(f);
  }
  closedir(d);
  return true;
}

/// Context switches (voluntary and not) of every thread of `pid` so far, from /proc; -1 when the
/// process is gone.
long long ContextSwitches(pid_t pid) {
  long long total = 0;
  const bool alive = ForEachThreadFile(pid, "status", [&](std::FILE* f) {
    char line[256];
    while (std::fgets(line, sizeof line, f) != nullptr) {
      long long n = 0;
      if (std::sscanf(line, "voluntary_ctxt_switches: %lld", &n) == 1 ||
          std::sscanf(line, "nonvoluntary_ctxt_switches: %lld", &n) == 1) {
        total += n;
      }
    }
  });
  return alive ? total : -1;
}

/// CPU time and run-queue wait [ns] of every thread of `pid` so far, from /proc schedstat; {-1, -1}
/// when the process is gone.
std::pair<long long, long long> CpuAndWait(pid_t pid) {
  long long cpu = 0, wait = 0;
  const bool alive = ForEachThreadFile(pid, "schedstat", [&](std::FILE* f) {
    long long run = 0, queued = 0;
    if (std::fscanf(f, "%lld %lld", &run, &queued) == 2) {
      cpu += run;
      wait += queued;
    }
  });
  return alive ? std::pair<long long, long long>{cpu, wait}
               : std::pair<long long, long long>{-1, -1};
}

double Quantile(const std::vector<double>& sorted, double p) {
  return core::QuantileOfSorted(sorted, p);
}

int RunWorld(const Config& c) {
  const int processes = kFirstFinger + c.finger_processes();
  const double max_life = c.start_timeout_s + c.warmup_s + c.seconds + 30;
  std::vector<std::string> common = {"--transport",
                                     c.transport,
                                     "--reliability",
                                     c.best_effort ? "best-effort" : "reliable",
                                     "--fingers",
                                     std::to_string(c.fingers),
                                     "--fingers-per-process",
                                     std::to_string(c.per_process),
                                     "--rate",
                                     std::to_string(c.rate_hz),
                                     "--domain",
                                     std::to_string(c.domain),
                                     "--fan-out",
                                     c.per_finger ? "per-finger" : "keyed",
                                     "--qos-deadline",
                                     c.qos_deadline ? "yes" : "no",
                                     "--max-life",
                                     std::to_string(max_life)};
  std::unique_ptr<WorldLink> link;
  std::vector<int> fds;
  std::string ports;
  if (c.transport == "udp") {
    std::vector<std::uint16_t> list;
    for (int p = 0; p < processes; ++p) {
      std::uint16_t port = 0;
      fds.push_back(UdpSocket(&port));
      list.push_back(port);
      ports += (p == 0 ? "" : ",") + std::to_string(port);
    }
    link = std::make_unique<UdpWorld>(fds[0], list, c);
  } else {
    link = std::make_unique<DdsWorld>(c);
  }
  std::vector<std::unique_ptr<Child>> children;
  for (int p = 1; p < processes; ++p) {
    std::vector<std::string> args = {"--child", std::to_string(p)};
    args.insert(args.end(), common.begin(), common.end());
    if (c.transport == "udp") {
      args.insert(args.end(),
                  {"--fd", std::to_string(fds[static_cast<std::size_t>(p)]), "--ports", ports});
    }
    children.push_back(std::make_unique<Child>(args));
    // Staggered: with the six Cyclone processes of a 3-finger chain started at the same instant,
    // the coordinator received no finger state although its reader had matched (0 of 3 runs
    // connected; 6 of 6 with 50 ms between starts). Cause not analysed.
    std::this_thread::sleep_for(std::chrono::milliseconds(c.transport == "udp" ? 0 : 50));
  }
  // The world keeps only its own socket.
  for (std::size_t p = 1; p < fds.size(); ++p) close(fds[p]);

  const auto start = Clock::now();
  auto out_of_time = [&] { return g_stop.load() || Since(start) > c.start_timeout_s; };
  while (!link->Ready() && !out_of_time())
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  // The first step waits for the whole chain (resent every 100 ms), as palm_world's first step
  // does.
  std::uint64_t step = 0;
  bool connected = false;
  while (!connected && !out_of_time()) {
    link->Send(++step);
    connected = link->Wait(step, Clock::now() + std::chrono::milliseconds(100));
  }
  const double discovery_s = Since(start);
  if (!connected) {
    std::fprintf(stderr,
                 "palm_chain_floor: the chain did not connect within %.0f s (endpoints %s)\n",
                 c.start_timeout_s, link->Ready() ? "matched" : "not matched");
  }
  // Wake-ups of each process over the measured steps: world, planner, coordinator, fingers.
  std::vector<pid_t> pids = {getpid()};
  for (const auto& child : children) pids.push_back(child->pid());
  auto switches = [&] {
    std::vector<long long> n;
    for (pid_t pid : pids) n.push_back(ContextSwitches(pid));
    return n;
  };
  auto cpu = [&] {
    std::pair<long long, long long> sum{0, 0};
    for (pid_t pid : pids) {
      const auto [run, queued] = CpuAndWait(pid);
      if (run < 0) return std::pair<long long, long long>{-1, -1};
      sum.first += run;
      sum.second += queued;
    }
    return sum;
  };
  std::vector<long long> switches_at_start, switches_at_end;
  std::pair<long long, long long> cpu_at_start{-1, -1}, cpu_at_end{-1, -1};
  std::vector<double> cycles;
  std::uint64_t lost = 0, measured_steps = 0, clock_restarts = 0;
  double measured_s = 0;
  if (connected) {
    const double period = c.period();
    // Bounded in steps and in wall time: warm-up for warmup_s, then `seconds` measured (a chain
    // slower than its period runs fewer steps).
    const long max_steps = static_cast<long>((c.warmup_s + c.seconds) / period) + 1;
    cycles.reserve(static_cast<std::size_t>(max_steps));
    auto tick = Clock::now();
    const auto warm_end = tick + Seconds(c.warmup_s);
    Clock::time_point measure_start = warm_end, end = warm_end + Seconds(c.seconds);
    bool measuring = false;
    for (long k = 0; k < max_steps && !g_stop.load(); ++k) {
      const auto t0 = Clock::now();
      if (!measuring && t0 >= warm_end) {
        measuring = true;
        switches_at_start = switches();
        cpu_at_start = cpu();
        measure_start = t0;
        end = t0 + Seconds(c.seconds);
      }
      if (measuring && t0 >= end) break;
      link->Send(++step);
      const bool all = link->Wait(step, t0 + Seconds(c.deadline()));
      const auto t1 = Clock::now();
      if (measuring) {
        ++measured_steps;
        if (all) {
          cycles.push_back(std::chrono::duration<double>(t1 - t0).count());
        } else {
          ++lost;
        }
      }
      tick += Seconds(period);
      if (t1 > tick + Seconds(c.deadline() - period)) {  // a deadline behind: restart the clock
        tick = t1;
        ++clock_restarts;
      }
      std::this_thread::sleep_until(tick);
    }
    measured_s = Since(measure_start);
    switches_at_end = switches();
    cpu_at_end = cpu();
  }
  // The whole chain's CPU time and run-queue wait per measured cycle [s] (-1: unknown).
  const bool cpu_known = cpu_at_start.first >= 0 && cpu_at_end.first >= 0 && measured_steps > 0;
  const double steps_measured = static_cast<double>(std::max<std::uint64_t>(measured_steps, 1));
  const double cpu_per_cycle =
      cpu_known ? static_cast<double>(cpu_at_end.first - cpu_at_start.first) * 1e-9 / steps_measured
                : -1.0;
  const double wait_per_cycle =
      cpu_known
          ? static_cast<double>(cpu_at_end.second - cpu_at_start.second) * 1e-9 / steps_measured
          : -1.0;
  // Per measured cycle: world, planner, coordinator, and per finger (-1: unknown).
  auto wakeups = [&](std::size_t from, std::size_t to, int share = 0) {
    if (switches_at_start.size() != pids.size() || switches_at_end.size() != pids.size() ||
        measured_steps == 0) {
      return -1.0;
    }
    double sum = 0;
    for (std::size_t i = from; i < to; ++i) {
      if (switches_at_start[i] < 0 || switches_at_end[i] < 0) return -1.0;
      sum += static_cast<double>(switches_at_end[i] - switches_at_start[i]);
    }
    return sum / static_cast<double>(share > 0 ? share : static_cast<int>(to - from)) /
           static_cast<double>(measured_steps);
  };
  const std::size_t first_finger = static_cast<std::size_t>(kFirstFinger);
  std::sort(cycles.begin(), cycles.end());
  std::printf(
      "{\"palm_chain_floor\":{\"transport\":\"%s\",\"reliability\":\"%s\",\"fingers\":%d,"
      "\"rate_hz\":%g,\"connected\":%s,\"discovery_s\":%.3f,\"steps\":%llu,\"seconds\":%.3f,"
      "\"complete_cycles\":%zu,\"lost_cycles\":%llu,\"clock_restarts\":%llu,"
      "\"cycle_p50_s\":%.6g,\"cycle_p99_s\":%.6g,\"cycle_max_s\":%.6g,\"fan_out\":\"%s\","
      "\"wakeups_per_cycle\":{\"world\":%.2f,\"planner\":%.2f,\"coordinator\":%.2f,"
      "\"finger\":%.2f},\"cpu_per_cycle_s\":%.6g,\"runq_wait_per_cycle_s\":%.6g,"
      "\"fingers_per_process\":%d}}\n",
      c.transport.c_str(),
      c.transport == "udp" ? "best-effort" : (c.best_effort ? "best-effort" : "reliable"),
      c.fingers, c.rate_hz, connected ? "true" : "false", discovery_s,
      static_cast<unsigned long long>(measured_steps), measured_s, cycles.size(),
      static_cast<unsigned long long>(lost), static_cast<unsigned long long>(clock_restarts),
      Quantile(cycles, 0.50), Quantile(cycles, 0.99), cycles.empty() ? 0.0 : cycles.back(),
      c.per_finger ? "per-finger" : "keyed", wakeups(0, 1), wakeups(1, 2), wakeups(2, 3),
      wakeups(first_finger, pids.size(), c.fingers), cpu_per_cycle, wait_per_cycle, c.per_process);
  std::fflush(stdout);
  for (auto& child : children) child->Terminate();
  children.clear();  // each waited for by PID (SIGKILL after 3 s)
  link.reset();
  if (!fds.empty()) close(fds[0]);
  return connected ? 0 : 1;
}

std::vector<std::uint16_t> ParsePorts(const std::string& s) {
  std::vector<std::uint16_t> out;
  std::size_t pos = 0;
  while (pos <= s.size()) {
    const std::size_t comma = s.find(',', pos);
    out.push_back(static_cast<std::uint16_t>(
        core::ParseCount("--ports", s.substr(pos, comma - pos), 0, 65535)));
    if (comma == std::string::npos) break;
    pos = comma + 1;
  }
  return out;
}

// One of two words for a flag: true for `yes`, false for `no`.
bool Either(const std::string& flag, const std::string& v, const char* yes, const char* no) {
  if (v != yes && v != no) {
    throw std::invalid_argument(flag + ": '" + v + "' is neither " + yes + " nor " + no);
  }
  return v == yes;
}

int Main(int argc, char** argv) {
  Config c;
  int child = -1, fd = -1;
  double max_life = 120;
  std::string ports;
  const auto count = [](const char* flag, int* out) {
    return [flag, out](const std::string& v) {
      *out = static_cast<int>(core::ParseCount(flag, v, std::numeric_limits<int>::min(),
                                               std::numeric_limits<int>::max()));
    };
  };
  const auto number = [](const char* flag, double* out) {
    return [flag, out](const std::string& v) { *out = core::ParseDouble(flag, v); };
  };
  core::Flags flags("palm_chain_floor",
                    "The distributed cycle's chain of hops with no computation: the floor the node "
                    "set's cycle is compared with (bench/cycle_bench.py).");
  flags.Add("--transport", "udp|fastdds|cyclone|mixed",
            "plain UDP on 127.0.0.1, or bare DDS through palm's transport seam (default udp)",
            [&](const std::string& v) { c.transport = v; });
  flags.Add(
      "--reliability", "reliable|best-effort", "the DDS profile (default reliable; udp: ignored)",
      [&](const std::string& v) { c.best_effort = v == "best-effort" || v == "best_effort"; });
  flags.Add("--fingers", "N", "fingers (default 3)", count("--fingers", &c.fingers));
  flags.Add("--fingers-per-process", "K",
            "fingers of one finger-like process, a finger host (default 1: a process per finger)",
            count("--fingers-per-process", &c.per_process));
  flags.Add("--rate", "HZ", "steps per second of the world-like process (default 200)",
            number("--rate", &c.rate_hz));
  flags.Add("--seconds", "S", "measured time (default 3)", number("--seconds", &c.seconds));
  flags.Add("--warmup", "S", "time before measuring (default 0.3)",
            number("--warmup", &c.warmup_s));
  flags.Add("--start-timeout", "S", "bound of the processes' start (default 30)",
            number("--start-timeout", &c.start_timeout_s));
  flags.Add("--domain", "ID", "DDS domain id (default 150)", count("--domain", &c.domain));
  flags.Add(
      "--fan-out", "per-finger|keyed",
      "one topic per finger, or one keyed topic (default per-finger)",
      [&](const std::string& v) { c.per_finger = Either("--fan-out", v, "per-finger", "keyed"); });
  flags.Add(
      "--qos-deadline", "yes|no", "the nodes' DEADLINE QoS on every endpoint (default yes)",
      [&](const std::string& v) { c.qos_deadline = Either("--qos-deadline", v, "yes", "no"); });
  flags.Add("--max-life", "S", "a child process ends itself after S (default 120)",
            number("--max-life", &max_life));
  flags.Add("--child", "K", "internal: the relay's index when the executable re-runs itself",
            count("--child", &child));
  flags.Add("--fd", "N", "internal: the relay's socket", count("--fd", &fd));
  flags.Add("--ports", "P", "internal: the relays' UDP ports",
            [&](const std::string& v) { ports = v; });
  try {
    if (!flags.Parse(argc, argv)) return 0;
    if (c.transport != "udp" && c.transport != "fastdds" && c.transport != "cyclone" &&
        c.transport != "mixed") {
      throw std::invalid_argument("--transport: '" + c.transport +
                                  "' is not udp, fastdds, cyclone or mixed");
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "palm_chain_floor: %s\n", e.what());
    return 2;
  }
  if (c.fingers < 1 || c.fingers > 60 || c.per_process < 1 || c.per_process > c.fingers ||
      c.rate_hz <= 0 || c.seconds <= 0 || c.seconds > 600 || c.domain < 0 || c.domain > 230) {
    std::fprintf(stderr, "palm_chain_floor: argument out of range\n");
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = OnSignal;  // no SA_RESTART: blocking calls return and the loops see the stop
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  if (child >= 0) {
    if (c.transport == "udp") return UdpChild(c, child, fd, ParsePorts(ports), max_life);
    return DdsChild(c, child, max_life);
  }
  return RunWorld(c);
}

}  // namespace
}  // namespace palm::bench

int main(int argc, char** argv) {
  return palm::core::RunMain(
      "palm_chain_floor", [&] { return palm::bench::Main(argc, argv); }, 1);
}
