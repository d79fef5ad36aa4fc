#pragma once

// The benchmarks' DDS participant: palm's transport seam on the loopback network profile, so that
// every sample stays on 127.0.0.1.

#include <memory>
#include <string>

#include "palm/transport/transport.h"

namespace palm::bench {

/// `security`: DDS-Security with that identity of a deploy/security/make_pki.sh directory.
inline std::unique_ptr<transport::Participant> LoopbackParticipant(
    const std::string& vendor, int domain, const std::string& name,
    transport::SecurityOptions security = {}) {
  transport::ParticipantOptions o;
  o.security = std::move(security);
  o.backend = transport::ParseBackend(vendor);
  o.domain_id = domain;
  o.name = name;
  o.network = "loopback";
  return transport::Participant::Create(o);
}

}  // namespace palm::bench
