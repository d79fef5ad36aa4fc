// palm_floor_bench: the transport floor. A ping-pong round trip of a ~100-byte payload between this
// process and a child process (this executable re-run with --palm-echo) on 127.0.0.1, with no
// computation on either side:
//   BM_FloorUdp        plain UDP sockets, blocking recv on both sides (100-byte datagrams)
//   BM_FloorDds/...    palm's transport seam, msg::FingerState (~90 bytes of CDR), the child
//                      replies from its listener, the parent's main thread waits for the reply
//                      (woken by the parent's listener: one extra thread hand-off per round trip)
// Every round trip is timed on its own; p50_us, p99_us, max_us, allocs_per_iter (heap allocations
// of the parent process during a round trip, all threads) and lost (round trips that timed out
// and were resent) are user counters. The number of round trips is bounded (--round_trips, default
// 5000) and so is the time: a benchmark stops after --max_seconds (default 30).
//
// DDS traffic stays on loopback (network profile "loopback") on a domain id derived from the pid.
// The child is ended by PID (SIGTERM, then waited for) and also dies with its parent
// (PR_SET_PDEATHSIG).

#include <arpa/inet.h>
#include <netinet/in.h>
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
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "palm/bench/child.h"
#include "palm/bench/loopback.h"
#include "palm/bench/measure.h"
#include "palm/common/flags.h"
#include "palm/transport/transport.h"

namespace palm::bench {
namespace {

namespace tp = palm::transport;
using Clock = std::chrono::steady_clock;

constexpr std::size_t kUdpPayload = 100;
constexpr auto kReplyTimeout = std::chrono::milliseconds(200);
constexpr int kWarmup = 200;

int g_round_trips = 5000;
double g_max_seconds = 30.0;

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop.store(true);
}

// ------------------------------------------------------------------------------------- child

int UdpSocket(sockaddr_in* bound) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) throw std::runtime_error("socket failed");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  if (bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) throw std::runtime_error("bind");
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  if (bound != nullptr) *bound = a;
  return fd;
}

int UdpEcho(int parent_port) {
  const int fd = UdpSocket(nullptr);
  sockaddr_in parent{};
  parent.sin_family = AF_INET;
  parent.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  parent.sin_port = htons(static_cast<std::uint16_t>(parent_port));
  std::array<char, kUdpPayload> buf{};
  std::memcpy(buf.data(), "hello", 5);
  // Announce until the parent answers (it may not be reading yet).
  timeval tv{0, 100000};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  for (;;) {
    if (g_stop.load()) return 0;
    sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&parent), sizeof parent);
    if (recv(fd, buf.data(), buf.size(), 0) > 0) break;
  }
  for (;;) {  // the first ping has arrived; echo until SIGTERM
    sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&parent), sizeof parent);
    ssize_t n;
    do {
      if (g_stop.load()) return 0;
      n = recv(fd, buf.data(), buf.size(), 0);
    } while (n <= 0);
  }
}

int DdsEcho(const std::string& backend, int domain, const std::string& profile) {
  auto participant = LoopbackParticipant(backend, domain, "palm_floor_echo");
  auto pong = participant->CreateWriter<msg::FingerState>("palm_floor_pong", profile);
  tp::Writer<msg::FingerState>* writer = pong.get();
  tp::ReaderCallbacks<msg::FingerState> cb;
  cb.on_data = [writer](const msg::FingerState& m, const tp::SampleInfo&) {
    (void)writer->Write(m);
  };
  auto ping = participant->CreateReader<msg::FingerState>("palm_floor_ping", profile, cb);
  while (!g_stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ping.reset();
  pong.reset();
  participant.reset();
  return 0;
}

// ------------------------------------------------------------------------------------ parent

bool OutOfTime(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count() > g_max_seconds;
}

/// The timed loop: one round trip per iteration; a round trip that timed out counts as lost.
template <class F>
void TimeRoundTrips(benchmark::State& state, Clock::time_point start, F&& round_trip) {
  CallStats stats(state);
  int lost = 0;
  for (auto _ : state) {
    if (OutOfTime(start)) {
      state.SkipWithError("time bound reached");
      break;
    }
    const std::uint64_t a0 = Allocations();
    const std::int64_t t0 = NowNs();
    const bool ok = round_trip();
    const std::int64_t t1 = NowNs();
    if (!ok) {
      ++lost;
      continue;
    }
    stats.Record(t1 - t0, Allocations() - a0);
  }
  stats.Publish();
  state.counters["lost"] = lost;
}

void BM_FloorUdp(benchmark::State& state) {
  sockaddr_in self{};
  const int fd = UdpSocket(&self);
  Child child({"--palm-echo", "udp", std::to_string(ntohs(self.sin_port))}, SIGTERM);
  timeval tv{0, static_cast<suseconds_t>(
                    std::chrono::duration_cast<std::chrono::microseconds>(kReplyTimeout).count())};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  std::array<char, kUdpPayload> buf{};
  sockaddr_in peer{};
  socklen_t len = sizeof peer;
  const auto start = Clock::now();
  if (recvfrom(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&peer), &len) <= 0) {
    state.SkipWithError("the UDP echo process did not announce itself");
    close(fd);
    return;
  }
  // A sequence number in the payload: a stale datagram (an extra announcement, a late echo) is
  // skipped, never taken for the reply.
  std::uint64_t seq = 0;
  auto round_trip = [&]() -> bool {
    ++seq;
    std::memcpy(buf.data(), &seq, sizeof seq);
    sendto(fd, buf.data(), buf.size(), 0, reinterpret_cast<sockaddr*>(&peer), sizeof peer);
    for (;;) {
      if (recv(fd, buf.data(), buf.size(), 0) <= 0) return false;
      std::uint64_t echoed = 0;
      std::memcpy(&echoed, buf.data(), sizeof echoed);
      if (echoed == seq) return true;
    }
  };
  for (int i = 0; i < kWarmup; ++i) round_trip();
  TimeRoundTrips(state, start, round_trip);
  state.counters["payload_bytes"] = kUdpPayload;
  close(fd);
}

int g_domain_base = 1;

void BM_FloorDds(benchmark::State& state, std::string backend, std::string profile, int domain_k) {
  const int domain = g_domain_base + domain_k;
  auto participant = LoopbackParticipant(backend, domain, "palm_floor_ping");
  std::mutex mu;
  std::condition_variable cv;
  std::uint64_t received = 0;  // step of the newest reply
  tp::ReaderCallbacks<msg::FingerState> cb;
  cb.on_data = [&](const msg::FingerState& m, const tp::SampleInfo&) {
    {
      std::lock_guard<std::mutex> lock(mu);
      received = m.step;
    }
    cv.notify_one();
  };
  auto ping = participant->CreateWriter<msg::FingerState>("palm_floor_ping", profile);
  auto pong = participant->CreateReader<msg::FingerState>("palm_floor_pong", profile, cb);
  Child child({"--palm-echo", backend, std::to_string(domain), profile}, SIGTERM);

  const auto start = Clock::now();
  while ((ping->matched() < 1 || pong->matched() < 1) && !OutOfTime(start)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  const double discovery_s = std::chrono::duration<double>(Clock::now() - start).count();
  msg::FingerState m;
  m.finger_id = 1;
  m.position = {0.01, 0.02};
  m.velocity = {0.1, 0.2};
  m.force = {1.0, 2.0};
  m.contact_angle = 0.5;
  std::uint64_t step = 0;
  auto round_trip = [&]() -> bool {
    m.step = ++step;
    (void)ping->Write(m);
    std::unique_lock<std::mutex> lock(mu);
    return cv.wait_for(lock, kReplyTimeout, [&] { return received == step; });
  };
  // Warm-up: the first samples can be lost while the endpoints finish matching.
  int warm = 0;
  while (warm < kWarmup && !OutOfTime(start)) warm += round_trip() ? 1 : 0;
  if (warm < kWarmup) {
    state.SkipWithError("no echo from the DDS child within the time bound");
    return;
  }
  TimeRoundTrips(state, start, round_trip);
  state.counters["discovery_s"] = discovery_s;
  state.counters["domain"] = domain;
}

// Removes "--name=value" from argv; returns the value or nullptr.
const char* TakeFlag(int* argc, char** argv, const char* name) {
  const std::size_t n = std::strlen(name);
  for (int i = 1; i < *argc; ++i) {
    if (std::strncmp(argv[i], name, n) == 0 && argv[i][n] == '=') {
      const char* v = argv[i] + n + 1;
      for (int j = i; j + 1 < *argc; ++j) argv[j] = argv[j + 1];
      --*argc;
      return v;
    }
  }
  return nullptr;
}

}  // namespace
}  // namespace palm::bench

int main(int argc, char** argv) {
  using namespace palm::bench;
  if (argc >= 2 && std::strcmp(argv[1], "--palm-echo") == 0) {
    struct sigaction sa {};
    sa.sa_handler = OnSignal;  // no SA_RESTART: a blocked recv returns and the loop sees the stop
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    try {
      if (argc == 4 && std::strcmp(argv[2], "udp") == 0) {
        return UdpEcho(static_cast<int>(palm::core::ParseCount("PORT", argv[3], 1, 65535)));
      }
      if (argc == 5) {
        return DdsEcho(argv[2], static_cast<int>(palm::core::ParseCount("DOMAIN", argv[3], 0, 232)),
                       argv[4]);
      }
    } catch (const std::exception& e) {
      std::fprintf(stderr, "palm_floor_bench echo: %s\n", e.what());
      return 1;
    }
    std::fprintf(stderr, "usage: palm_floor_bench --palm-echo udp PORT | BACKEND DOMAIN PROFILE\n");
    return 2;
  }
  try {
    if (const char* v = TakeFlag(&argc, argv, "--round_trips")) {
      g_round_trips = static_cast<int>(palm::core::ParseCount("--round_trips", v, 1, 100000000));
    }
    if (const char* v = TakeFlag(&argc, argv, "--max_seconds")) {
      g_max_seconds = palm::core::ParseDoubleIn("--max_seconds", v, 0.0, 86400.0);
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "palm_floor_bench: %s\n", e.what());
    return 2;
  }
  g_domain_base = 1 + static_cast<int>(getpid() % 190);  // 1..190, +0..9 below

  auto bound = [](benchmark::internal::Benchmark* b) {
    b->Iterations(g_round_trips)->UseRealTime()->Unit(benchmark::kMicrosecond);
  };
  bound(benchmark::RegisterBenchmark("BM_FloorUdp", BM_FloorUdp));
  struct Variant {
    const char* name;
    const char* backend;
    const char* profile;
  };
  const Variant variants[] = {
      {"BM_FloorDds/fastdds/best_effort", "fastdds", "palm.cycle.best_effort"},
      {"BM_FloorDds/fastdds/reliable", "fastdds", "palm.cycle.reliable"},
      {"BM_FloorDds/cyclone/best_effort", "cyclone", "palm.cycle.best_effort"},
      {"BM_FloorDds/cyclone/reliable", "cyclone", "palm.cycle.reliable"},
  };
  int k = 0;
  for (const Variant& v : variants) {
    bound(benchmark::RegisterBenchmark(v.name, BM_FloorDds, std::string(v.backend),
                                       std::string(v.profile), k++));
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
