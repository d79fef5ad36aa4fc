#pragma once

// The participant flags every DDS tool shares (palm_monitor, palm_record, palm_replay): --dds,
// --domain, --network and --security (each tool sets its own identity), with one text and one
// range. Header-only: for programs that parse their flags with core::Flags (palm_common) and
// make a participant (palm_transport).

#include <cstdio>
#include <functional>
#include <string>

#include "palm/common/flags.h"
#include "palm/common/run_main.h"
#include "palm/transport/security.h"
#include "palm/transport/transport.h"

namespace palm::transport {

inline void AddParticipantFlags(core::Flags& flags, ParticipantOptions* o) {
  flags.Add("--dds", "fastdds|cyclone", "DDS implementation (default fastdds, as the nodes)",
            [o](const std::string& v) { o->backend = ParseBackend(v); });
  flags.Add("--domain", "ID", "DDS domain id, 0..230 (default 0)", [o](const std::string& v) {
    o->domain_id = static_cast<int>(core::ParseCount("--domain", v, 0, 230));
  });
  flags.Add("--network", "loopback|shm|default|udp|unicast", "network profile (default loopback)",
            [o](const std::string& v) { o->network = v; });
  flags.Add("--peers", "ADDR[,ADDR...]",
            "--network unicast: every host's IPv4 address (default and \"\": 127.0.0.1)",
            [o](const std::string& v) { o->peers = ParsePeers(v); });
  flags.Add(
      "--share-dir", "DIR",
      "palm's shared files (dds/ profiles; default: $PALM_SHARE_DIR, else <prefix>/share/palm "
      "of the executable's <prefix>/bin)",
      [o](const std::string& v) {
        if (v.empty()) throw std::invalid_argument("--share-dir: expected a directory");
        o->share_dir = v;
      });
  flags.Add("--security", "DIR",
            "DDS-Security on, with this tool's identity in DIR (deploy/security/make_pki.sh; "
            "default: off)",
            [o](const std::string& v) {
              if (v.empty()) throw std::invalid_argument("--security: expected a directory");
              o->security.dir = v;
            });
}

/// A DDS tool's main (palm_monitor, palm_record, palm_replay, palm_foxglove): core::RunMain (an
/// exception: "NAME: what", exit status 2), and a refused identity (SecurityError): "NAME: error:
/// security: ...", exit status kSecurityExitCode, as the nodes.
inline int RunTool(const char* name, const std::function<int()>& body) {
  return core::RunMain(name, [&] {
    try {
      return body();
    } catch (const SecurityError& e) {
      std::fprintf(stderr, "%s: error: %s\n", name, e.what());
      return kSecurityExitCode;
    }
  });
}

}  // namespace palm::transport
