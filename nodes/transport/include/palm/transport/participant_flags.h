#pragma once

// The participant flags every DDS tool shares (palm_monitor, palm_record, palm_replay): --dds,
// --domain and --network, with one text and one range. Header-only: for programs that parse their
// flags with core::Flags (palm_node_core) and make a participant (palm_transport).

#include <string>

#include "palm/core/flags.h"
#include "palm/transport/transport.h"

namespace palm::transport {

inline void AddParticipantFlags(core::Flags& flags, ParticipantOptions* o) {
  flags.Add("--dds", "fastdds|cyclone", "DDS implementation (default cyclone)",
            [o](const std::string& v) { o->backend = ParseBackend(v); });
  flags.Add("--domain", "ID", "DDS domain id, 0..230 (default 0)", [o](const std::string& v) {
    o->domain_id = static_cast<int>(core::ParseCount("--domain", v, 0, 230));
  });
  flags.Add("--network", "loopback|default|udp", "network profile (default loopback)",
            [o](const std::string& v) { o->network = v; });
}

}  // namespace palm::transport
