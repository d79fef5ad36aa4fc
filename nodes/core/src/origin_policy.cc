#include "palm/core/origin_policy.h"

#include <string>

namespace palm::core {

bool StreamOfTopic(std::string_view topic, Stream* stream) {
  struct Entry {
    std::string_view topic;
    Stream stream;
  };
  static constexpr Entry kTopics[] = {
      {"palm/finger/descriptor", Stream::kFingerDescriptor},
      {"palm/finger/state", Stream::kFingerState},
      {"palm/finger/actuation", Stream::kFingerActuation},
      {"palm/finger/command", Stream::kFingerCommand},
      {"palm/finger/joint_state", Stream::kJointState},
      {"palm/object/state", Stream::kObjectState},
      {"palm/object/reference", Stream::kObjectReference},
      {"palm/object/wrench", Stream::kWrench},
      {"palm/diagnostics", Stream::kDiagnostics},
  };
  for (const Entry& e : kTopics) {
    if (e.topic == topic) {
      *stream = e.stream;
      return true;
    }
  }
  return false;
}

bool PerFinger(Stream stream) {
  switch (stream) {
    case Stream::kFingerDescriptor:
    case Stream::kFingerState:
    case Stream::kFingerActuation:
    case Stream::kFingerCommand:
    case Stream::kJointState: return true;
    default: return false;
  }
}

const char* Describe(OriginVerdict v) {
  switch (v) {
    case OriginVerdict::kPass: return "accepted";
    case OriginVerdict::kWrongPartition: return "its finger id is not its partition's";
    case OriginVerdict::kWrongIdentity: return "its writer's identity may not write it";
  }
  return "?";
}

namespace {
// "finger_<finger>" without building a string.
bool IsFingerIdentity(std::string_view identity, std::uint32_t finger) {
  constexpr std::string_view kPrefix = "finger_";
  if (identity.substr(0, kPrefix.size()) != kPrefix) return false;
  const std::string_view digits = identity.substr(kPrefix.size());
  if (digits.empty() || digits.size() > 10 || (digits.size() > 1 && digits[0] == '0')) return false;
  std::uint64_t v = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return false;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return v == finger;
}

// "palm_finger_<finger>" without building a string.
bool IsFingerPartition(std::string_view partition, std::uint32_t finger) {
  constexpr std::string_view kPrefix = "palm_";
  return partition.substr(0, kPrefix.size()) == kPrefix &&
         IsFingerIdentity(partition.substr(kPrefix.size()), finger);
}
}  // namespace

bool IdentityMayWrite(Stream stream, std::uint32_t finger, std::string_view node_role,
                      std::string_view identity) {
  if (identity == "replay") return true;
  switch (stream) {
    case Stream::kFingerDescriptor:
    case Stream::kFingerState:
    case Stream::kFingerActuation: return IsFingerIdentity(identity, finger);
    case Stream::kFingerCommand: return identity == "coordinator";
    case Stream::kJointState:
    case Stream::kObjectState: return identity == "world";
    case Stream::kObjectReference:
    case Stream::kWrench: return identity == "planner";
    case Stream::kDiagnostics:
      return !identity.empty() && identity == node_role && identity != "monitor" &&
             identity != "recorder";
  }
  return false;
}

OriginVerdict CheckOrigin(Stream stream, std::uint32_t finger, std::string_view node_role,
                          const Origin& origin, bool secured) {
  if (!origin.known) {
    // The writer's discovery data is not here yet (Fast DDS reports a remote writer's discovery on
    // another thread than its first samples). Its identity needs none (it is its GUID's): secured,
    // it is checked, and the permissions bind that identity to its partitions; unsecured there is
    // nothing to check it against.
    if (secured && !IdentityMayWrite(stream, finger, node_role, origin.identity)) {
      return OriginVerdict::kWrongIdentity;
    }
    return OriginVerdict::kPass;
  }
  if (PerFinger(stream) && !IsFingerPartition(origin.partition, finger)) {
    return OriginVerdict::kWrongPartition;
  }
  if (secured && !IdentityMayWrite(stream, finger, node_role, origin.identity)) {
    return OriginVerdict::kWrongIdentity;
  }
  return OriginVerdict::kPass;
}

std::string RoleOfNodeName(std::string_view node_name) {
  std::string id(node_name);
  if (id.rfind("palm_", 0) == 0) id.erase(0, 5);
  const std::size_t r = id.rfind("_r");
  if (r != std::string::npos && r + 2 < id.size() &&
      id.find_first_not_of("0123456789", r + 2) == std::string::npos) {
    id.erase(r);
  }
  return id;
}

}  // namespace palm::core
