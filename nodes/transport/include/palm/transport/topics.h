#pragma once

// palm's topic names and the QoS profile each stream uses (profiles: deploy/dds/palm_qos.xml).

#include <cstdint>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>

#include "palm/messages.h"

namespace palm::topics {

inline constexpr char kObjectState[] = "palm/object/state";
inline constexpr char kObjectReference[] = "palm/object/reference";
inline constexpr char kWrench[] = "palm/object/wrench";
inline constexpr char kFingerDescriptor[] = "palm/finger/descriptor";
inline constexpr char kFingerCommand[] = "palm/finger/command";
inline constexpr char kFingerState[] = "palm/finger/state";
inline constexpr char kFingerActuation[] = "palm/finger/actuation";
inline constexpr char kJointState[] = "palm/finger/joint_state";
inline constexpr char kDiagnostics[] = "palm/diagnostics";
inline constexpr char kGraspFeasibility[] = "palm/grasp/feasibility";

/// Every topic by its number in NodeDiagnostics.stream_topic (idl/palm.idl lists them).
inline constexpr const char* kStreamTopics[] = {
    kObjectState, kObjectReference, kWrench,     kFingerDescriptor, kFingerCommand,
    kFingerState, kFingerActuation, kJointState, kDiagnostics,      kGraspFeasibility};
/// The number of `topic` in kStreamTopics; its size for a name that is not palm's.
inline std::uint32_t StreamTopicNumber(std::string_view topic) {
  std::uint32_t i = 0;
  while (i < std::size(kStreamTopics) && topic != kStreamTopics[i]) ++i;
  return i;
}
/// The topic of number `n`; null for a number that is none.
inline const char* StreamTopicName(std::uint32_t n) {
  return n < std::size(kStreamTopics) ? kStreamTopics[n] : nullptr;
}

/// Per-cycle streams: every sample delivered (lockstep) or the newest wins (realtime).
inline constexpr char kCycleReliable[] = "palm.cycle.reliable";
inline constexpr char kCycleBestEffort[] = "palm.cycle.best_effort";
inline constexpr char kDescriptorProfile[] = "palm.descriptor";
inline constexpr char kDiagnosticsProfile[] = "palm.diagnostics";
/// Readers of monitoring tools: compatible with every writer profile of a shared stream.
inline constexpr char kMonitorProfile[] = "palm.monitor";
/// The hot-standby streams (wrench, finger commands, grasp feasibility) have EXCLUSIVE ownership:
/// every endpoint on them uses the ".exclusive" variant of a profile (DDS does not match SHARED
/// with EXCLUSIVE), and a reader gets, per instance, the samples of the strongest live writer only.
inline constexpr char kCycleReliableExclusive[] = "palm.cycle.reliable.exclusive";
inline constexpr char kCycleBestEffortExclusive[] = "palm.cycle.best_effort.exclusive";
inline constexpr char kMonitorExclusiveProfile[] = "palm.monitor.exclusive";

/// The per-finger streams: a finger's commands (palm/finger/command) and its joint states
/// (palm/finger/joint_state) are written in a DDS partition of the finger's own,
/// "palm_finger_<id>". A finger's readers (and a board emulator's) are in its partition only, so
/// that it receives its own samples and no other finger's (without partitions every finger got
/// every finger's samples: N x N deliveries a cycle); the topic stays one stream for monitoring
/// tools, which read every partition with the pattern "palm_finger_*". What a finger writes (its
/// state, actuation and descriptor) is in its partition too, so that DDS-Security permissions can
/// say "finger 2 writes finger 2's streams only" (a permission names partitions, not key values:
/// deploy/security/make_pki.sh); the world and the coordinator read them with the pattern. The
/// other streams are in the default partition.
inline constexpr char kFingerPartitionPrefix[] = "palm_finger_";
inline constexpr char kEveryFingerPartition[] = "palm_finger_*";
inline std::string FingerPartition(std::uint32_t finger_id) {
  return kFingerPartitionPrefix + std::to_string(finger_id);
}
/// The finger of a partition "palm_finger_<id>"; none for any other name.
inline std::optional<std::uint32_t> FingerOfPartition(std::string_view partition) {
  const std::string_view prefix = kFingerPartitionPrefix;
  if (partition.substr(0, prefix.size()) != prefix || partition.size() == prefix.size() ||
      partition.size() > prefix.size() + 10) {
    return std::nullopt;
  }
  std::uint64_t id = 0;
  for (char c : partition.substr(prefix.size())) {
    if (c < '0' || c > '9') return std::nullopt;
    id = id * 10 + static_cast<std::uint64_t>(c - '0');
  }
  if (id > 0xffffffffull) return std::nullopt;
  return static_cast<std::uint32_t>(id);
}
inline constexpr bool IsPerFingerTopic(std::string_view topic) {
  return topic == kFingerCommand || topic == kJointState || topic == kFingerState ||
         topic == kFingerActuation || topic == kFingerDescriptor;
}
/// The partition a tool that reads a whole topic uses: every finger's for a per-finger topic.
inline constexpr const char* WatchPartition(std::string_view topic) {
  return IsPerFingerTopic(topic) ? kEveryFingerPartition : "";
}

/// Every palm topic with the reader profile of a tool that watches them all (monitor, recorder):
/// calls f(M{}, topic, profile) per topic, M its message type; its readers use the partition
/// WatchPartition(topic).
template <class F>
void ForEachWatchedTopic(F&& f) {
  f(msg::ObjectState{}, kObjectState, kMonitorProfile);
  f(msg::ObjectReference{}, kObjectReference, kMonitorProfile);
  f(msg::WrenchCommand{}, kWrench, kMonitorExclusiveProfile);
  f(msg::FingerDescriptor{}, kFingerDescriptor, kDescriptorProfile);
  f(msg::FingerCommand{}, kFingerCommand, kMonitorExclusiveProfile);
  f(msg::FingerState{}, kFingerState, kMonitorProfile);
  f(msg::FingerActuation{}, kFingerActuation, kMonitorProfile);
  f(msg::JointState{}, kJointState, kMonitorProfile);
  f(msg::NodeDiagnostics{}, kDiagnostics, kDiagnosticsProfile);
  f(msg::GraspFeasibility{}, kGraspFeasibility, kMonitorExclusiveProfile);
}

}  // namespace palm::topics
