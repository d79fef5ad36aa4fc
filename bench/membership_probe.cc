// palm_membership_probe: watches the coordinator's finger commands of a running node set and prints
// one JSON line per membership event, stamped with CLOCK_MONOTONIC (steady_clock) nanoseconds, the
// clock Python's time.monotonic_ns() reads, so that bench/membership_bench.py can time a finger's
// join and exclusion against the moment it started or signalled the finger process.
//
//   palm_membership_probe --dds fastdds|cyclone --domain ID [--quiet S] [--gap S] [--max-seconds S]
//
// Events (stdout, one line each):
//   {"ev":"ready"}                                   the reader exists
//   {"ev":"first_command","id":N,"t":NS,"mode":M}    a finger's first command (or the first after
//                                                    it fell silent)
//   {"ev":"silent","id":N,"last":NS}                 no command for that finger for --quiet s
//   (default
//                                                    0.2); `last` is the arrival of its last
//                                                    command
//   {"ev":"gap","id":N,"from":NS,"to":NS}           a command after more than --gap s (default
//                                                    0.015) without one for that finger (the node
//                                                    set paused), while it is not silent
//   {"ev":"command_end","id":N,"t":NS,"why":W}       the command instance ended: "disposed" (the
//                                                    coordinator took the finger out of its set) or
//                                                    "no_writers"
// Reads with the monitor profile (compatible with either cycle profile), on 127.0.0.1 only; exits
// on SIGTERM/SIGINT or after --max-seconds (default 900).

#include <signal.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "palm/bench/loopback.h"
#include "palm/common/flags.h"
#include "palm/common/run_main.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"

namespace palm::bench {
namespace {

namespace tp = palm::transport;
using Clock = std::chrono::steady_clock;

std::atomic<bool> g_stop{false};
void OnSignal(int) {
  g_stop.store(true);
}

long long Ns(Clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(t.time_since_epoch()).count();
}

struct Finger {
  bool active = false;  // commanded, not silent
  Clock::time_point last;
};

int Main(int argc, char** argv) {
  std::string dds = "cyclone";
  int domain = -1;
  double quiet_s = 0.2, gap_s = 0.015, max_seconds = 900;
  std::string security_dir;
  core::Flags flags(
      "palm_membership_probe",
      "Watches the coordinator's finger commands of a running node set and prints one "
      "JSON line per membership event (bench/membership_bench.py).");
  flags.Add("--dds", "fastdds|cyclone", "the DDS vendor (default cyclone)",
            [&](const std::string& v) { dds = v; });
  flags.Add("--domain", "ID", "the node set's DDS domain id, 0..230", [&](const std::string& v) {
    domain = static_cast<int>(core::ParseCount("--domain", v, 0, 230));
  });
  flags.Add("--quiet", "S", "a finger without a command for S seconds is silent (default 0.2)",
            [&](const std::string& v) { quiet_s = core::ParseDouble("--quiet", v); });
  flags.Add("--gap", "S",
            "a command after more than S seconds without one is a gap (default 0.015)",
            [&](const std::string& v) { gap_s = core::ParseDouble("--gap", v); });
  flags.Add("--max-seconds", "S", "exit after S seconds (default 900)",
            [&](const std::string& v) { max_seconds = core::ParseDouble("--max-seconds", v); });
  flags.Add("--security", "DIR",
            "DDS-Security files; the probe is a monitor (its identity \"monitor\")",
            [&](const std::string& v) { security_dir = v; });
  flags.Require("--domain");
  try {
    if (!flags.Parse(argc, argv)) return 0;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "palm_membership_probe: %s\n", e.what());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);

  const auto gap =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(gap_s));
  std::mutex mu;  // the map and stdout
  std::map<std::uint32_t, Finger> fingers;
  auto participant = LoopbackParticipant(
      dds, domain, "palm_membership_probe",
      security_dir.empty() ? tp::SecurityOptions{} : tp::SecurityOptions{security_dir, "monitor"});
  auto reader = participant->CreateReader<msg::FingerCommand>(
      topics::kFingerCommand, topics::kMonitorExclusiveProfile,
      {.on_data =
           [&](const msg::FingerCommand& c, const tp::SampleInfo&) {
             const auto now = Clock::now();
             std::lock_guard lock(mu);
             Finger& f = fingers[c.finger_id];
             if (f.active && now - f.last > gap) {
               std::printf("{\"ev\":\"gap\",\"id\":%u,\"from\":%lld,\"to\":%lld}\n", c.finger_id,
                           Ns(f.last), Ns(now));
               std::fflush(stdout);
             }
             f.last = now;
             if (!f.active) {
               f.active = true;
               std::printf("{\"ev\":\"first_command\",\"id\":%u,\"t\":%lld,\"mode\":%u}\n",
                           c.finger_id, Ns(now), static_cast<unsigned>(c.mode));
               std::fflush(stdout);
             }
           },
       .on_instance_end =
           [&](const msg::FingerCommand& key, tp::InstanceEnd why) {
             const auto now = Clock::now();
             std::lock_guard lock(mu);
             std::printf("{\"ev\":\"command_end\",\"id\":%u,\"t\":%lld,\"why\":\"%s\"}\n",
                         key.finger_id, Ns(now),
                         why == tp::InstanceEnd::kDisposed ? "disposed" : "no_writers");
             std::fflush(stdout);
           }},
      {.partition = topics::kEveryFingerPartition});
  std::printf("{\"ev\":\"ready\"}\n");
  std::fflush(stdout);
  const auto start = Clock::now();
  const auto quiet =
      std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(quiet_s));
  while (!g_stop.load() &&
         std::chrono::duration<double>(Clock::now() - start).count() < max_seconds) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    const auto now = Clock::now();
    std::lock_guard lock(mu);
    for (auto& [id, f] : fingers) {
      if (f.active && now - f.last > quiet) {
        f.active = false;
        std::printf("{\"ev\":\"silent\",\"id\":%u,\"last\":%lld}\n", id, Ns(f.last));
        std::fflush(stdout);
      }
    }
  }
  reader.reset();
  participant.reset();
  return 0;
}

}  // namespace
}  // namespace palm::bench

int main(int argc, char** argv) {
  return palm::core::RunMain(
      "palm_membership_probe", [&] { return palm::bench::Main(argc, argv); }, 1);
}
