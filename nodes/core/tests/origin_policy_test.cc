#include "palm/core/origin_policy.h"

#include <gtest/gtest.h>

namespace palm::core {
namespace {

Origin From(std::string_view partition, std::string_view identity = "") {
  return {.known = true, .partition = partition, .identity = identity};
}

TEST(OriginPolicy, APerFingerSampleMustBeInItsFingersPartition) {
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", From("palm_finger_2"), false),
            OriginVerdict::kPass);
  // A phantom finger 7 announced from finger 1's partition, finger 2's state from finger 1's.
  EXPECT_EQ(CheckOrigin(Stream::kFingerDescriptor, 7, "", From("palm_finger_1"), false),
            OriginVerdict::kWrongPartition);
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", From("palm_finger_1"), false),
            OriginVerdict::kWrongPartition);
  // Near misses of the name, the default partition, and several partitions at once.
  for (std::string_view p : {"palm_finger_20", "palm_finger_02", "palm_finger_", "palm_finger_*",
                             "", "palm_finger_2,palm_finger_3", "xpalm_finger_2", "finger_2"}) {
    EXPECT_EQ(CheckOrigin(Stream::kFingerActuation, 2, "", From(p), false),
              OriginVerdict::kWrongPartition)
        << p;
  }
  EXPECT_EQ(CheckOrigin(Stream::kFingerCommand, 4294967295u, "", From("palm_finger_4294967295"),
                        false),
            OriginVerdict::kPass);
  EXPECT_EQ(CheckOrigin(Stream::kFingerCommand, 1, "", From("palm_finger_4294967297"), false),
            OriginVerdict::kWrongPartition);
}

TEST(OriginPolicy, AWriterWhosePartitionIsNotKnownYetIsCheckedByItsIdentity) {
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", Origin{}, false), OriginVerdict::kPass);
  Origin finger1{.known = false, .partition = "", .identity = "finger_1"};
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 1, "", finger1, true), OriginVerdict::kPass);
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", finger1, true), OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", Origin{}, true), OriginVerdict::kWrongIdentity);
}

TEST(OriginPolicy, SecuredAFingersIdentityWritesItsOwnFingerOnly) {
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 1, "", From("palm_finger_1", "finger_1"), true),
            OriginVerdict::kPass);
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", From("palm_finger_2", "finger_1"), true),
            OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kFingerDescriptor, 1, "", From("palm_finger_1", "finger_11"), true),
            OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kFingerDescriptor, 1, "", From("palm_finger_1", "monitor"), true),
            OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kFingerActuation, 1, "", From("palm_finger_1", ""), true),
            OriginVerdict::kWrongIdentity);
  // Unsecured there is no identity to check: the partition is all.
  EXPECT_EQ(CheckOrigin(Stream::kFingerState, 2, "", From("palm_finger_2", ""), false),
            OriginVerdict::kPass);
}

TEST(OriginPolicy, EachStreamHasItsWriters) {
  EXPECT_TRUE(IdentityMayWrite(Stream::kFingerCommand, 3, "", "coordinator"));
  EXPECT_FALSE(IdentityMayWrite(Stream::kFingerCommand, 3, "", "finger_3"));
  EXPECT_FALSE(IdentityMayWrite(Stream::kFingerCommand, 3, "", "planner"));
  EXPECT_TRUE(IdentityMayWrite(Stream::kJointState, 3, "", "world"));
  EXPECT_FALSE(IdentityMayWrite(Stream::kJointState, 3, "", "finger_3"));
  EXPECT_TRUE(IdentityMayWrite(Stream::kObjectState, 0, "", "world"));
  EXPECT_TRUE(IdentityMayWrite(Stream::kWrench, 0, "", "planner"));
  EXPECT_TRUE(IdentityMayWrite(Stream::kObjectReference, 0, "", "planner"));
  EXPECT_FALSE(IdentityMayWrite(Stream::kWrench, 0, "", "coordinator"));
  for (Stream s : {Stream::kFingerDescriptor, Stream::kFingerState, Stream::kFingerActuation,
                   Stream::kFingerCommand, Stream::kJointState, Stream::kObjectState,
                   Stream::kObjectReference, Stream::kWrench}) {
    EXPECT_FALSE(IdentityMayWrite(s, 0, "", "monitor"));
    EXPECT_FALSE(IdentityMayWrite(s, 0, "", "recorder"));
    EXPECT_TRUE(IdentityMayWrite(s, 0, "", "replay"));
  }
}

TEST(OriginPolicy, AHealthReportNamesItsWritersOwnRole) {
  const Origin finger1 = From("", "finger_1");
  EXPECT_EQ(CheckOrigin(Stream::kDiagnostics, 0, RoleOfNodeName("palm_finger_1"), finger1, true),
            OriginVerdict::kPass);
  EXPECT_EQ(CheckOrigin(Stream::kDiagnostics, 0, RoleOfNodeName("palm_coordinator"), finger1,
                        true),
            OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kDiagnostics, 0, RoleOfNodeName("palm_coordinator_r2"),
                        From("", "coordinator"), true),
            OriginVerdict::kPass);
  EXPECT_EQ(CheckOrigin(Stream::kDiagnostics, 0, RoleOfNodeName("palm_monitor"),
                        From("", "monitor"), true),
            OriginVerdict::kWrongIdentity);
  EXPECT_EQ(CheckOrigin(Stream::kDiagnostics, 0, RoleOfNodeName(""), From("", ""), true),
            OriginVerdict::kWrongIdentity);
}

TEST(OriginPolicy, RolesOfNodeNames) {
  EXPECT_EQ(RoleOfNodeName("palm_world"), "world");
  EXPECT_EQ(RoleOfNodeName("palm_finger_12"), "finger_12");
  EXPECT_EQ(RoleOfNodeName("palm_planner_r1"), "planner");
  EXPECT_EQ(RoleOfNodeName("palm_coordinator_r"), "coordinator_r");
}

TEST(OriginPolicy, TopicsHaveStreams) {
  Stream s{};
  ASSERT_TRUE(StreamOfTopic("palm/finger/descriptor", &s));
  EXPECT_EQ(s, Stream::kFingerDescriptor);
  ASSERT_TRUE(StreamOfTopic("palm/diagnostics", &s));
  EXPECT_EQ(s, Stream::kDiagnostics);
  EXPECT_FALSE(StreamOfTopic("palm/other", &s));
}

}  // namespace
}  // namespace palm::core
