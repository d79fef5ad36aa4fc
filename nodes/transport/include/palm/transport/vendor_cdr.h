#pragma once
// A vendor's own serialisation of a palm message, as its writers put it on the wire: used to
// check palm's CDR encoder (palm/cdr.h), which the recorder stores in MCAP, byte for byte.

#include <cstdint>
#include <vector>

#include "palm/messages.h"

namespace palm::transport {

/// Fast DDS's serialised payload (encapsulation header included) of the palm message `message`
/// of type `type_name` ("palm::FingerState"). Throws std::invalid_argument for an unknown type.
std::vector<std::uint8_t> FastDdsCdr(const void* message, const char* type_name);

template <class M>
std::vector<std::uint8_t> FastDdsCdr(const M& m) {
  return FastDdsCdr(&m, msg::TypeName<M>());
}

}  // namespace palm::transport
