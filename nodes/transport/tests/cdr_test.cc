// palm's CDR encoder (palm/cdr.h, what palm_record stores in MCAP) against Fast DDS's own
// serialisation, byte for byte, for every message type, with every field set to a distinct value
// (zero and default values would hide an alignment or order mistake).
#include "palm/cdr.h"

#include <gtest/gtest.h>

#include <string>
#include <type_traits>

#include "palm/messages.h"
#include "palm/testing/distinct_message.h"
#include "palm/transport/vendor_cdr.h"

namespace palm {
namespace {

using msg::testing::Distinct;

template <class M>
void ExpectSameBytes() {
  for (int seed : {0, 1, 2, 3}) {
    const M m = Distinct<M>(seed);
    EXPECT_EQ(msg::EncodeCdr(m), transport::FastDdsCdr(m))
        << msg::TypeName<M>() << " seed " << seed;
  }
}

TEST(CdrAgainstFastDds, EveryMessageTypeEncodesToTheSameBytes) {
#define PALM_CHECK_TYPE(T) ExpectSameBytes<msg::T>();
  PALM_ALL_MESSAGES(PALM_CHECK_TYPE)
#undef PALM_CHECK_TYPE
}

// Fast DDS 2.9's payload protection (DDS-Security, data_protection_kind SIGN or ENCRYPT) fails to
// decode a payload whose length is not a multiple of 4 ("Error decoding encoded payload": the
// reader drops every such sample). A type must therefore not end with a string, whose length
// sets the payload's: every type's payload is whole 4-octet words whatever its strings hold.
template <class M>
void ExpectWholeWords() {
  for (int seed = 0; seed < 7; ++seed) {
    EXPECT_EQ(transport::FastDdsCdr(Distinct<M>(seed)).size() % 4, 0u)
        << msg::TypeName<M>() << " seed " << seed;
  }
}

TEST(CdrAgainstFastDds, EveryMessageTypesPayloadIsWholeWords) {
#define PALM_CHECK_TYPE(T) ExpectWholeWords<msg::T>();
  PALM_ALL_MESSAGES(PALM_CHECK_TYPE)
#undef PALM_CHECK_TYPE
}

}  // namespace
}  // namespace palm
