#pragma once

// Factories of the three backends (internal to the transport seam).

#include <array>
#include <cstdint>
#include <memory>
#include <string>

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

namespace palm::transport::detail {
/// A remote writer as a reader's backend learned it from discovery: kept per writer, so that a
/// sample's origin costs a lookup, not a discovery query.
struct KnownWriter {
  std::string partition;  // names joined by ','
  std::string identity;   // secured: IdentityOfParticipant(guid); "" otherwise
  std::array<std::uint8_t, 16> guid{};
  WriterOrigin Origin() const { return {true, partition, identity, guid}; }
};
/// At most this many writers are remembered per reader (a flood of writers cannot grow a reader
/// without bound; the book is emptied and learned again past it).
inline constexpr std::size_t kMostKnownWriters = 4096;
}  // namespace palm::transport::detail
