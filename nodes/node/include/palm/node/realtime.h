#pragma once

// Realtime scheduling of a node process: SCHED_FIFO at a priority that follows the cycle's
// critical path, and its memory locked, asked for by default and reported either way. The DDS
// threads a node creates afterwards inherit the policy, so it is applied before the participant.

#include <string>

namespace palm::node {

/// The default SCHED_FIFO priority of a realtime-clock node (a lockstep run asks for none: it runs
/// as fast as its chain allows and would starve the host), by its name: palm_world 50 (the clock), palm_finger
/// 48, palm_coordinator 46, palm_planner 44 (each answers the one before it in the cycle); 0 for
/// any other process (tools, monitors), which keep the normal scheduler.
int DefaultRealtimePriority(const std::string& node_name);

struct RealtimeResult {
  bool fifo = false;      // SCHED_FIFO granted
  bool locked = false;    // mlockall granted
  int priority = 0;       // the priority asked for (0: not asked)
  std::string message;    // one line for the log, saying what was granted and what was not
};

/// Asks for SCHED_FIFO at `priority` (1..98) and for mlockall; `priority` 0 asks for nothing.
/// Never throws: a host that refuses (no CAP_SYS_NICE, a container, RLIMIT_RTPRIO) is reported in
/// the message and the node runs on the normal scheduler.
RealtimeResult ApplyRealtime(int priority);

}  // namespace palm::node
