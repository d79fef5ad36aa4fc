#include "palm/node/realtime.h"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <string_view>

namespace palm::node {

int DefaultRealtimePriority(const std::string& node_name) {
  const std::string_view n(node_name);
  // The world emulators stand for a finger's hardware (a board's firmware, a servo's): on time
  // like the nodes, or the emulated hardware is what lags.
  for (const char* role : {"palm_world", "palm_finger", "palm_coordinator", "palm_planner",
                           "palm_modbot_world_emulator", "palm_dxl_world_emulator"}) {
    if (n.starts_with(role)) return kNodeRealtimePriority;
  }
  return 0;
}

RealtimeResult ApplyRealtime(int priority) {
  RealtimeResult r;
  r.priority = priority;
  if (priority <= 0) {
    r.message = "normal scheduler (realtime scheduling is asked for by default with the realtime "
                "clock only; --rt-priority N asks for it)";
    return r;
  }
  sched_param p{};
  p.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
    r.fifo = true;
  } else {
    const int e = errno;
    r.message = "realtime scheduling refused by this host (SCHED_FIFO " +
                std::to_string(priority) + ": " + std::strerror(e) +
                "): running on the normal scheduler, so other load can delay the cycle "
                "(grant CAP_SYS_NICE or an RLIMIT_RTPRIO, or pass --rt-priority 0 to silence this)";
    return r;
  }
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
    r.locked = true;
    r.message = "realtime: SCHED_FIFO priority " + std::to_string(priority) + ", memory locked";
  } else {
    const int e = errno;
    r.message = "realtime: SCHED_FIFO priority " + std::to_string(priority) +
                ", but memory not locked (" + std::strerror(e) + "): page faults can delay it";
  }
  return r;
}

}  // namespace palm::node
