#pragma once

// Whether a sample may speak for what it says it is about: a per-finger sample's finger id against
// the partition its writer wrote it in, and, with DDS-Security, against the identity whose
// certificate the writer authenticated with; a health report's node name against that identity.
// DDS permissions grant partitions and topics, not key values: an identity allowed to write
// palm_finger_1 may write samples that say finger 7 there. This is the check the key needs. No
// DDS: the transport gives the writer's partition and identity (transport::WriterOrigin).

#include <cstdint>
#include <string>
#include <string_view>

namespace palm::core {

/// palm's streams, for the question who may write them.
enum class Stream {
  kFingerDescriptor,
  kFingerState,
  kFingerActuation,
  kFingerCommand,
  kJointState,
  kObjectState,
  kObjectReference,
  kWrench,
  kDiagnostics,
};

/// The stream of a topic name (topics.h); false for a name palm does not have.
bool StreamOfTopic(std::string_view topic, Stream* stream);
/// Whether samples of `stream` are about one finger (its id in the sample's key).
bool PerFinger(Stream stream);

/// A sample's writer as the reader learned it from discovery.
struct Origin {
  bool known = false;           // false: its discovery data is not known (yet): no partition
  std::string_view partition;   // its partition ("" default; several joined by ',')
  std::string_view identity;    // secured: the palm identity it authenticated as, "" none of them
};

enum class OriginVerdict {
  kPass,
  kWrongPartition,   // a per-finger sample written outside its finger's partition
  kWrongIdentity,    // secured: the writer's identity may not speak for this finger or node
};
/// A sentence for a log line: "its finger id is not its partition's", ...
const char* Describe(OriginVerdict v);

/// The palm identities (make_pki.sh's roles) that write `stream` for finger `finger` (per-finger
/// streams) or for the node of role `node_role` (diagnostics): a finger's own identity its
/// descriptor, state and actuation; the coordinator the commands; the world the joint and object
/// states; the planner the wrench and the reference; every node its own diagnostics; and "replay",
/// which republishes recordings. The monitor and the recorder write nothing that a node takes.
bool IdentityMayWrite(Stream stream, std::uint32_t finger, std::string_view node_role,
                      std::string_view identity);

/// The check of one sample: `finger` its finger id (per-finger streams), `node_role` the role its
/// node name says (diagnostics: core::RoleOfNodeName), `secured` whether the reader's participant
/// runs DDS-Security (only then is an identity authenticated). A writer whose partition is not
/// known yet is checked by its identity alone (secured) or passes (unsecured).
OriginVerdict CheckOrigin(Stream stream, std::uint32_t finger, std::string_view node_role,
                          const Origin& origin, bool secured);

/// The security identity of a node name: "palm_finger_2" -> "finger_2", "palm_coordinator_r2" ->
/// "coordinator" (a replica's suffix), "palm_world" -> "world".
std::string RoleOfNodeName(std::string_view node_name);

}  // namespace palm::core
