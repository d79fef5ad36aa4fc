#include "palm/messages.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "palm/transport/topics.h"

namespace palm::msg {
namespace {

TEST(Messages, TypeNamesMatchTheIdlModule) {
  EXPECT_STREQ(TypeName<ObjectState>(), "palm::ObjectState");
  EXPECT_STREQ(TypeName<FingerDescriptor>(), "palm::FingerDescriptor");
  EXPECT_STREQ(TypeName<NodeDiagnostics>(), "palm::NodeDiagnostics");
}

TEST(Messages, FieldsAreVisitedInIdlOrder) {
  std::vector<std::string> names;
  FingerActuation a;
  ForEachField(a, [&](const char* name, auto&) { names.emplace_back(name); });
  EXPECT_EQ(names,
            (std::vector<std::string>{"finger_id", "step", "stamp_ns", "torque", "incarnation"}));
}

TEST(Messages, KeysAreTheFirstField) {
  static_assert(KeyTraits<FingerCommand>::kKeyed);
  static_assert(!KeyTraits<ObjectState>::kKeyed);
  FingerCommand c;
  c.finger_id = 7;
  EXPECT_EQ(KeyTraits<FingerCommand>::Key(c), 7u);
  NodeDiagnostics d;
  d.node = "palm_world";
  EXPECT_EQ(KeyTraits<NodeDiagnostics>::Key(d), "palm_world");
}

TEST(Topics, TheFingerOfAPartition) {
  EXPECT_EQ(topics::FingerOfPartition(topics::FingerPartition(2)), 2u);
  EXPECT_EQ(topics::FingerOfPartition("palm_finger_4294967295"), 4294967295u);
  for (const char* p : {"", "palm_finger_", "palm_finger_*", "palm_finger_4294967296",
                        "palm_finger_2x", "other_2", "palm_finger_-1"}) {
    EXPECT_FALSE(topics::FingerOfPartition(p).has_value()) << p;
  }
}

}  // namespace
}  // namespace palm::msg
