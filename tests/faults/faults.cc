// palm_faults: injects faults into a realtime node set holding the object (scenario hold_4f,
// 4 fingers) and measures, per fault and run: was the object held through the hold time, held to
// the end of the run, how long until every finger was commanded again after the fault ended, and
// how many fingers went to hold or safe. Writes the table as markdown (FAULTS.md). Each finger runs
// in a process of its own, but in the host rows (scenario hold_6f, 6 fingers), where fingers 1, 3
// and 5 share a finger host.
//
//   palm_faults [--runs N] [--subset short|all] [--only SUBSTRING] [--out FILE]
//
// Exit status 0 when every fault whose expectation is "held" was held in every run; 1 otherwise.
// The short subset runs in the default test suite; the whole matrix is `bash tests/faults/run.sh`.
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "integration/node_set.h"
#include "palm/common/flags.h"
#include "palm/common/run_main.h"

namespace palm::testing {
namespace {

using namespace std::chrono_literals;
constexpr double kHoldTime = 2.0;      // palm_finger's default --hold-time
constexpr std::uint32_t kFingers = 4;  // hold_4f's; the host rows' hold_6f has 6

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

struct Run {
  NodeSet& nodes;
  Observer& observer;
  bool duplicate_refused = true;  // a duplicate finger process started by the fault was refused
};

struct Fault {
  std::string name;
  std::string expect;  // "held": held to the end; "hold time": held through the hold time
  bool short_subset = false;
  bool standby = false;              // a second planner and coordinator run beside the owners
  double run_s = 10.0;               // length of the world's run
  std::function<void(Run&)> inject;  // returns when the fault has ended
  // Fingers run together in a finger host (process "host"); the others in processes of their own.
  std::vector<std::uint32_t> host = {};
  std::string scenario = "hold_4f.yaml";  // deploy/scenarios/
  std::uint32_t fingers = kFingers;       // the scenario's
};

// The process that runs finger `id`.
std::string ProcessOf(const Fault& f, std::uint32_t id) {
  return std::find(f.host.begin(), f.host.end(), id) != f.host.end()
             ? "host"
             : "finger" + std::to_string(id);
}

struct Outcome {
  bool started = false;
  bool held_hold_time = false;  // the object within 10 mm of its pose for the hold time
  bool held_end = false;        // the world's summary: not dropped
  double recover_s = NAN;       // fault end -> every finger commanded again (NaN: not measured)
  int fingers_hold = 0;         // fingers whose log says they held
  int fingers_safe = 0;         // fingers whose log says they went safe
};

void Pause(Process& p, std::chrono::milliseconds d) {
  p.Signal(SIGSTOP);
  std::this_thread::sleep_for(d);  // the fault's duration, not a wait for a condition
  p.Signal(SIGCONT);
}

std::vector<Fault> Matrix() {
  std::vector<Fault> m;
  auto kill = [](const char* node) {
    return [node](Run& r) { r.nodes.Get(node).Signal(SIGKILL); };
  };
  auto pause = [](const char* node, int ms) {
    return [node, ms](Run& r) { Pause(r.nodes.Get(node), std::chrono::milliseconds(ms)); };
  };
  m.push_back({"coordinator SIGKILL", "hold time", false, false, 8.0, kill("coordinator")});
  m.push_back({"coordinator SIGKILL, restarted after 0.5 s", "held", true, false, 10.0, [](Run& r) {
                 r.nodes.Get("coordinator").Signal(SIGKILL);
                 std::this_thread::sleep_for(500ms);  // the restart's delay
                 r.nodes.StartCoordinator("cyclone", "coordinator");
               }});
  for (int ms : {300, 1000, 5000}) {
    m.push_back({"coordinator SIGSTOP " + std::to_string(ms) + " ms",
                 ms <= 1000 ? "held" : "hold time", ms == 1000, false, 12.0,
                 pause("coordinator", ms)});
  }
  m.push_back({"planner SIGKILL", "hold time", false, false, 8.0, kill("planner")});
  m.push_back({"planner SIGKILL, restarted after 0.5 s", "held", false, false, 10.0, [](Run& r) {
                 r.nodes.Get("planner").Signal(SIGKILL);
                 std::this_thread::sleep_for(500ms);  // the restart's delay
                 r.nodes.StartPlanner("fastdds", "planner");
               }});
  for (int ms : {300, 1000, 5000}) {
    m.push_back({"planner SIGSTOP " + std::to_string(ms) + " ms", ms <= 1000 ? "held" : "hold time",
                 false, false, 12.0, pause("planner", ms)});
  }
  m.push_back({"finger 2 SIGKILL", "held", true, false, 8.0, kill("finger2")});
  for (int ms : {200, 1000, 5000}) {
    m.push_back({"finger 2 SIGSTOP " + std::to_string(ms) + " ms", "held", false, false, 12.0,
                 pause("finger2", ms)});
  }
  // A second process with a live finger's id: it must refuse to start and change nothing.
  m.push_back({"a second finger 2 process started", "held", false, false, 8.0, [](Run& r) {
                 Process& dup = r.nodes.StartFinger(2, "cyclone", {}, "finger2_dup");
                 const auto status = dup.WaitFor(std::chrono::seconds(10));
                 if (!status || *status != 1) {
                   std::printf("a second finger 2 process: not refused (%s)\n",
                               status ? ("exit status " + std::to_string(*status)).c_str()
                                      : "still running after 10 s");
                   r.duplicate_refused = false;
                 }
               }});
  // Six fingers, 1, 3 and 5 in one finger host: its death is the leave of the three at once;
  // fingers 0, 2 and 4, spread around the object, hold it alone.
  m.push_back({"host of fingers 1, 3, 5 (of 6) SIGKILL",
               "held",
               true,
               false,
               8.0,
               kill("host"),
               {1, 3, 5},
               "hold_6f.yaml",
               6});
  m.push_back({"host of fingers 1, 3, 5 (of 6) SIGSTOP 1000 ms",
               "held",
               false,
               false,
               12.0,
               pause("host", 1000),
               {1, 3, 5},
               "hold_6f.yaml",
               6});
  m.push_back({"world SIGKILL", "fingers hold", false, false, 8.0, kill("world")});
  // With a standby: a second planner and coordinator (strength 10) beside the owners (20).
  m.push_back(
      {"owner coordinator SIGKILL, standby running", "held", true, true, 8.0, kill("coordinator")});
  for (int ms : {1000, 5000}) {
    m.push_back({"owner coordinator SIGSTOP " + std::to_string(ms) + " ms, standby running", "held",
                 false, true, 12.0, pause("coordinator", ms)});
  }
  m.push_back(
      {"owner planner SIGKILL, standby running", "held", false, true, 8.0, kill("planner")});
  for (int ms : {1000, 5000}) {
    m.push_back({"owner planner SIGSTOP " + std::to_string(ms) + " ms, standby running", "held",
                 false, true, 12.0, pause("planner", ms)});
  }
  m.push_back({"two CPU hogs beside the set", "held", false, false, 10.0, [](Run&) {
                 std::atomic<bool> stop{false};
                 std::vector<std::thread> hogs;
                 for (int i = 0; i < 2; ++i) {
                   hogs.emplace_back([&] {
                     volatile double x = 0;
                     while (!stop) x = x + 1.0;
                   });
                 }
                 std::this_thread::sleep_for(5s);  // the fault's duration
                 stop = true;
                 for (auto& h : hogs) h.join();
               }});
  return m;
}

// The timestamp (seconds since the epoch, as the nodes log it) of each line of `log` containing
// `what` (and `tag`, when given: "[palm_finger_2]", one finger's lines in a finger host's log).
std::vector<double> StampsOf(const std::string& log, const char* what,
                             const std::string& tag = "") {
  std::vector<double> out;
  std::istringstream in(log);
  for (std::string line; std::getline(in, line);) {
    if (line.find(what) == std::string::npos) continue;
    if (!tag.empty() && line.find(tag) == std::string::npos) continue;
    char* end = nullptr;
    const double t = std::strtod(line.c_str(), &end);
    if (end != line.c_str()) out.push_back(t);
  }
  return out;
}

double EpochNow() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Fingers whose log says `what` in [from, until): the fault's effect, not the hold every finger
// enters when the world ends its run.
int CountIn(const Fault& f, NodeSet& nodes, const char* what, double from, double until) {
  int n = 0;
  for (std::uint32_t id = 0; id < f.fingers; ++id) {
    const std::string tag = "[palm_finger_" + std::to_string(id) + "]";
    for (double t : StampsOf(nodes.Get(ProcessOf(f, id)).Log(), what, tag)) {
      if (t >= from && t < until) {
        ++n;
        break;
      }
    }
  }
  return n;
}

Outcome RunOnce(const Fault& f) {
  const std::string scenario = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/" + f.scenario;
  Outcome o;
  const int domain = TestDomainId();
  const std::string dir = MakeTempDir("palm_faults");
  NodeSet nodes(scenario, domain, "realtime", dir);
  Observer observer(domain);
  if (f.standby) {
    nodes.StartPlanner("fastdds", "planner", {"--replica", "20"});
    nodes.StartPlanner("cyclone", "planner_b", {"--replica", "10"});
    nodes.StartCoordinator("cyclone", "coordinator", {"--replica", "20"});
    nodes.StartCoordinator("fastdds", "coordinator_b", {"--replica", "10"});
  } else {
    nodes.StartPlanner("fastdds");
    nodes.StartCoordinator("cyclone");
  }
  if (!f.host.empty()) nodes.StartFingerHost("host", f.host, "fastdds");
  for (std::uint32_t id = 0; id < f.fingers; ++id) {
    if (ProcessOf(f, id) != "host") nodes.StartFinger(id, "fastdds");
  }
  std::vector<std::string> world_flags = {"--steps",
                                          std::to_string(static_cast<int>(f.run_s * 200)),
                                          "--wait-fingers", std::to_string(f.fingers)};
  if (const char* rec = std::getenv("PALM_FAULTS_RECORD")) {
    world_flags.insert(world_flags.end(), {"--record", rec});
  }
  nodes.StartWorld("fastdds", world_flags);
  if (!WaitUntil([&] { return observer.Object().step >= 400; }, 60s)) {
    std::fprintf(stderr, "%s: the node set did not start\n%s\n", f.name.c_str(),
                 nodes.Logs().c_str());
    return o;
  }
  o.started = true;
  const msg::ObjectState before = observer.Object();
  // Watch the object through the hold time from the fault's start.
  std::atomic<double> excursion{0.0};
  std::atomic<bool> watching{true};
  const auto start = Clock::now();
  std::thread watcher([&] {
    while (watching && Clock::now() < start + std::chrono::duration<double>(kHoldTime)) {
      const msg::ObjectState s = observer.Object();
      excursion = std::max(excursion.load(), std::hypot(s.x - before.x, s.y - before.y));
      std::this_thread::sleep_for(5ms);
    }
  });
  Run r{nodes, observer};
  const double fault_epoch = EpochNow();
  f.inject(r);
  const auto ended = Clock::now();
  // Commands are stamped with their writer's wall clock when computed: a command computed after
  // the fault ended proves a live commander (commands of a killed coordinator still in flight, or
  // a frozen one's from before its stop, do not).
  const auto ended_ns = static_cast<long long>(EpochNow() * 1e9);
  // Recovery: every finger still running commanded again after the fault ended, measured while
  // the watcher still runs (joining it first would add the rest of the hold time). Not measured
  // when the world was killed: no finger is commanded again without it.
  std::vector<std::uint32_t> live;
  for (std::uint32_t id = 0; id < f.fingers; ++id) {
    if (nodes.Get(ProcessOf(f, id)).Running()) live.push_back(id);
  }
  const bool world_gone = !nodes.Get("world").Running();
  const bool recovered =
      !world_gone && WaitUntil(
                         [&] {
                           for (std::uint32_t id : live) {
                             const auto fl = observer.Finger(id);
                             const auto m = fl.state.mode;
                             if (!fl.last_command || *fl.last_command < ended ||
                                 fl.command.stamp_ns < ended_ns || m == msg::FingerMode::kHold ||
                                 m == msg::FingerMode::kRelease || m == msg::FingerMode::kSafe) {
                               return false;
                             }
                           }
                           return true;
                         },
                         5s);
  if (recovered) o.recover_s = Seconds(Clock::now() - ended);
  watcher.join();
  o.held_hold_time = excursion < 0.01;
  Process& world = nodes.Get("world");
  const auto status =
      world.WaitFor(std::chrono::milliseconds(static_cast<int>(f.run_s * 1000) + 30000));
  const std::string summary = LastJsonLine(world.Log());
  o.held_end = status && *status == 0 && summary.find("\"dropped\":false") != std::string::npos &&
               r.duplicate_refused;
  // The world's end of its run (its last line, "done: ..."); a killed world ends nothing.
  const std::vector<double> done = StampsOf(world.Log(), "] done:");
  const double until = world_gone || done.empty() ? INFINITY : done.back();
  o.fingers_hold = CountIn(f, nodes, "holding for", fault_epoch, until);
  o.fingers_safe = CountIn(f, nodes, "going safe", fault_epoch, until);
  const bool unrecovered = !world_gone && std::isnan(o.recover_s);
  if ((!o.held_hold_time || !o.held_end || unrecovered) &&
      std::getenv("PALM_FAULTS_LOGS") != nullptr) {
    std::fprintf(
        stderr,
        "----- %s: the logs of a run that dropped the object or did not recover -----\n%s\n",
        f.name.c_str(), nodes.Logs().c_str());
    std::fprintf(stderr, "----- world (whole) -----\n%s\n", nodes.Get("world").Log().c_str());
  }
  std::filesystem::remove_all(dir);
  return o;
}

std::string Percentiles(std::vector<double> v) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return "—";
  std::sort(v.begin(), v.end());
  char b[64];
  std::snprintf(b, sizeof b, "%.2f / %.2f", v[v.size() / 2], v.back());
  return b;
}

}  // namespace
}  // namespace palm::testing

int main(int argc, char** argv) {
  using namespace palm::testing;
  int runs = 10;
  std::string subset = "all", only, out;
  return palm::core::RunMain(
      "palm_faults",
      [&] {
        palm::core::Flags flags("palm_faults",
                                "Fault injection against a realtime node set holding the object.");
        flags.Add("--runs", "N", "runs per fault, 1..100 (default 10)", [&](const std::string& v) {
          runs = static_cast<int>(palm::core::ParseCount("--runs", v, 1, 100));
        });
        flags.Add("--subset", "short|all", "the faults to run (default all)",
                  [&](const std::string& v) {
                    if (v != "short" && v != "all")
                      throw std::invalid_argument("--subset: expected short or all");
                    subset = v;
                  });
        flags.Add("--only", "TEXT", "only the faults whose name contains TEXT",
                  [&](const std::string& v) { only = v; });
        flags.Add("--out", "FILE", "write the table as markdown to FILE",
                  [&](const std::string& v) { out = v; });
        return flags.Parse(argc, argv);
      },
      [&] {
        // The nodes' own scheduling default (SCHED_FIFO in realtime), not the test harness's.
        setenv("PALM_RT_PRIORITY", "-1", /*overwrite=*/0);
        std::ostringstream table;
        table << "| fault | expected | runs | held through the hold time | held to the end | "
                 "recovery "
                 "p50 / max [s] | fingers holding (mean) | fingers safe (mean) |\n"
                 "|---|---|---|---|---|---|---|---|\n";
        bool ok = true;
        for (const Fault& f : Matrix()) {
          if (subset == "short" && !f.short_subset) continue;
          if (!only.empty() && f.name.find(only) == std::string::npos) continue;
          int held_hold = 0, held_end = 0, started = 0;
          double holding = 0, safe = 0;
          std::vector<double> recover;
          for (int i = 0; i < runs; ++i) {
            const Outcome o = RunOnce(f);
            started += o.started;
            held_hold += o.held_hold_time;
            held_end += o.held_end;
            holding += o.fingers_hold;
            safe += o.fingers_safe;
            recover.push_back(o.recover_s);
            std::printf(
                "%s, run %d: started %d, held through the hold time %d, to the end %d, recovery "
                "%.3f s, holding %d, safe %d\n",
                f.name.c_str(), i + 1, o.started, o.held_hold_time, o.held_end, o.recover_s,
                o.fingers_hold, o.fingers_safe);
            std::fflush(stdout);
          }
          if (f.expect == "held" && held_end != runs) ok = false;
          if (f.expect == "hold time" && held_hold != runs) ok = false;
          if (f.expect == "fingers hold" && holding < runs * f.fingers) ok = false;
          char row[512];
          std::snprintf(row, sizeof row, "| %s | %s | %d | %d | %d | %s | %.1f | %.1f |\n",
                        f.name.c_str(), f.expect.c_str(), runs, held_hold, held_end,
                        Percentiles(recover).c_str(), holding / runs, safe / runs);
          table << row;
        }
        std::printf("\n%s", table.str().c_str());
        if (!out.empty()) {
          std::ofstream file(out);
          file << table.str();
        }
        return ok ? 0 : 1;
      });
}
