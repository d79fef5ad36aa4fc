// palm's CDR encoder (palm/cdr.h, what palm_record stores in MCAP) against Fast DDS's own
// serialisation, byte for byte, for every message type, with every field set to a distinct value
// (zero and default values would hide an alignment or order mistake).
#include <gtest/gtest.h>

#include <string>
#include <type_traits>

#include "palm/cdr.h"
#include "palm/testing/distinct_message.h"
#include "palm/messages.h"
#include "palm/transport/vendor_cdr.h"

namespace palm {
namespace {

using msg::testing::Distinct;

template <class M>
void ExpectSameBytes() {
  for (int seed : {0, 1, 2, 3}) {
    const M m = Distinct<M>(seed);
    EXPECT_EQ(msg::EncodeCdr(m), transport::FastDdsCdr(m)) << msg::TypeName<M>() << " seed " << seed;
  }
}

TEST(CdrAgainstFastDds, EveryMessageTypeEncodesToTheSameBytes) {
#define PALM_CHECK_TYPE(T) ExpectSameBytes<msg::T>();
  PALM_ALL_MESSAGES(PALM_CHECK_TYPE)
#undef PALM_CHECK_TYPE
}

}  // namespace
}  // namespace palm
