#pragma once

// Factories of the three backends (internal to the transport seam).

#include <memory>

#include "palm/transport/transport.h"

namespace palm::transport::detail {

std::unique_ptr<Participant> CreateFastDdsParticipant(const ParticipantOptions& options);
std::unique_ptr<Participant> CreateCycloneParticipant(const ParticipantOptions& options);
std::unique_ptr<Participant> CreateInMemoryParticipant(const ParticipantOptions& options);

/// The Participant constructor is protected; backends derive through this.
class ParticipantBase : public Participant {
 protected:
  explicit ParticipantBase(ParticipantOptions options) : Participant(std::move(options)) {}
};

}  // namespace palm::transport::detail

namespace palm::transport::detail {
/// Name of a standard DDS QoS policy id (the numbering both vendors use), e.g. 4 -> "DEADLINE".
std::string PolicyName(unsigned id);
}  // namespace palm::transport::detail
