#pragma once

// The benchmarks' DDS participant: palm's transport seam on the loopback network profile, so that
// every sample stays on 127.0.0.1.

#include <memory>
#include <string>

#include "palm/transport/transport.h"

namespace palm::bench {

inline std::unique_ptr<transport::Participant> LoopbackParticipant(const std::string& vendor,
                                                                   int domain,
                                                                   const std::string& name) {
  transport::ParticipantOptions o;
  o.backend = transport::ParseBackend(vendor);
  o.domain_id = domain;
  o.name = name;
  o.network = "loopback";
  return transport::Participant::Create(o);
}

}  // namespace palm::bench
