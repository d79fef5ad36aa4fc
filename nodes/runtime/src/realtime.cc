#include "palm/runtime/realtime.h"

#include <sched.h>
#include <sys/mman.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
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

int AutoCpu(const std::string& node_name, int cpu_count) {
  if (cpu_count <= 1) return 0;
  const std::string_view n(node_name);
  if (n.starts_with("palm_coordinator") || n.starts_with("palm_planner")) return cpu_count - 1;
  constexpr std::string_view kFinger = "palm_finger_";
  if (n.starts_with(kFinger)) {
    unsigned long id = 0;
    for (char c : n.substr(kFinger.size())) {
      if (c < '0' || c > '9') return 0;
      id = id * 10 + static_cast<unsigned long>(c - '0');
      if (id > 1000000) return 0;
    }
    return static_cast<int>(id % static_cast<unsigned long>(cpu_count));
  }
  return 0;  // palm_world, and any other process
}

std::vector<int> ParseCpus(const std::string& text, const std::string& node_name, int cpu_count) {
  if (text.empty()) return {};
  if (text == "auto") return {AutoCpu(node_name, cpu_count)};
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument(
        "--cpus: expected CPU numbers and ranges such as 0,2 or 1-3, "
        "or auto, got '" +
        text + "' (" + why + ")");
  };
  std::vector<int> cpus;
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string part = text.substr(at, comma - at);
    const std::size_t dash = part.find('-');
    const auto number = [&](const std::string& digits) {
      if (digits.empty() || digits.size() > 4 ||
          digits.find_first_not_of("0123456789") != std::string::npos) {
        throw bad("'" + part + "' is not a CPU number or range");
      }
      const int v = std::stoi(digits);
      if (v >= CPU_SETSIZE) throw bad("CPU " + digits + " is past " + std::to_string(CPU_SETSIZE));
      return v;
    };
    const int first = number(dash == std::string::npos ? part : part.substr(0, dash));
    const int last = dash == std::string::npos ? first : number(part.substr(dash + 1));
    if (last < first) throw bad("range " + part + " ends before it starts");
    for (int c = first; c <= last; ++c) cpus.push_back(c);
    at = comma + 1;
  }
  return cpus;
}

std::string ApplyAffinity(const std::vector<int>& cpus) {
  if (cpus.empty()) return "";
  cpu_set_t set;
  CPU_ZERO(&set);
  std::string list;
  for (int c : cpus) {
    CPU_SET(c, &set);
    list += (list.empty() ? "" : ",") + std::to_string(c);
  }
  if (sched_setaffinity(0, sizeof set, &set) != 0) {
    const int e = errno;
    return "CPU affinity refused (CPUs " + list + ": " + std::strerror(e) +
           "): the kernel places this node";
  }
  return "bound to CPU " + list;
}

RealtimeResult ApplyRealtime(int priority) {
  RealtimeResult r;
  r.priority = priority;
  if (priority <= 0) {
    r.message =
        "normal scheduler (realtime scheduling is asked for by default with the realtime "
        "clock only; --rt-priority N asks for it)";
    return r;
  }
  sched_param p{};
  p.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &p) == 0) {
    r.fifo = true;
  } else {
    const int e = errno;
    r.message = "realtime scheduling refused by this host (SCHED_FIFO " + std::to_string(priority) +
                ": " + std::strerror(e) +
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
