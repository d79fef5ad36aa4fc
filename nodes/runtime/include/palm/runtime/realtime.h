#pragma once

// Realtime scheduling of a node process: SCHED_FIFO, one priority for every node of the cycle, and
// its memory locked, asked for by default and reported either way. The DDS
// threads a node creates afterwards inherit the policy, so it is applied before the participant.

#include <string>
#include <vector>

namespace palm::node {

/// The SCHED_FIFO priority every node of the cycle asks for by default. One priority for all: each
/// node's work is short and runs to completion, none preempts another, and all preempt any program
/// on the normal scheduler. Staggered priorities (world 50, finger 48, coordinator 46, planner 44)
/// were measured worse: the fingers' middleware threads, which deliver every other finger's samples
/// too, preempted the coordinator on a 2-core host, and a finger's death then dropped the object in
/// 9 of 18 runs (palm_faults --only "finger 2 SIGKILL"; 0 of 6 at one priority, 0 of 12
/// unscheduled).
inline constexpr int kNodeRealtimePriority = 40;
/// palm_record's in a realtime run (palm_launch.py): below the nodes (it never delays a cycle),
/// above the host's normal load. Not in lockstep, where the nodes keep the normal scheduler: a
/// recorder at SCHED_FIFO there starves them (seen: the plot test's MCAP and CSV then differed at
/// one step in 2 of 6 runs).
inline constexpr int kRecorderRealtimePriority = 20;

/// The default SCHED_FIFO priority of a realtime-clock node (a lockstep run asks for none: it runs
/// as fast as its chain allows and would starve the host), by its name: kNodeRealtimePriority for
/// palm_world, palm_finger, palm_coordinator and palm_planner; 0 for any other process (tools,
/// monitors), which keep the normal scheduler.
int DefaultRealtimePriority(const std::string& node_name);

struct RealtimeResult {
  bool fifo = false;    // SCHED_FIFO granted
  bool locked = false;  // mlockall granted
  int priority = 0;     // the priority asked for (0: not asked)
  std::string message;  // one line for the log, saying what was granted and what was not
};

/// The CPUs of `--cpus`: a list of CPU numbers and ranges ("0", "0,2", "1-3"), or "auto" (the
/// node's place by its name and id, AutoCpu), or "" (none asked for: the kernel places the
/// node). Throws std::invalid_argument, naming the flag, on anything else.
std::vector<int> ParseCpus(const std::string& text, const std::string& node_name, int cpu_count);

/// "auto": one CPU per node along the cycle's critical path, with `cpu_count` CPUs: the world on
/// CPU 0, the coordinator and the planner on the last CPU (away from the world, which steps while
/// the coordinator shares the wrench), finger N on CPU N mod cpu_count (the fingers of a cycle run
/// at once, spread over every CPU); any other process on CPU 0. One CPU: everything on it.
int AutoCpu(const std::string& node_name, int cpu_count);

/// Binds this process (and the threads it creates afterwards: call it before the participant) to
/// `cpus`; empty asks for nothing. Never throws: the message says what was granted or refused.
std::string ApplyAffinity(const std::vector<int>& cpus);

/// Asks for SCHED_FIFO at `priority` (1..98) and for mlockall; `priority` 0 asks for nothing.
/// Never throws: a host that refuses (no CAP_SYS_NICE, a container, RLIMIT_RTPRIO) is reported in
/// the message and the node runs on the normal scheduler.
RealtimeResult ApplyRealtime(int priority);

}  // namespace palm::node
