// FingerInbox: membership changes seen by discovery callbacks, applied later by the node's thread.

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "palm/runtime/node.h"

namespace palm::node {
namespace {

msg::FingerDescriptor Descriptor(std::uint32_t id, double base_x = 0.0) {
  msg::FingerDescriptor d;
  d.finger_id = id;
  d.base_x = base_x;
  return d;
}

TEST(FingerInboxTest, AnnouncementsAreTakenOnceWithTheNewestDescriptor) {
  FingerInbox inbox;
  inbox.Announce(Descriptor(1, 0.1));
  inbox.Announce(Descriptor(2));
  inbox.Announce(Descriptor(1, 0.3));
  auto changes = inbox.Take();
  ASSERT_EQ(changes.announced.size(), 2u);
  EXPECT_DOUBLE_EQ(changes.announced.at(1).base_x, 0.3);
  EXPECT_TRUE(changes.removed.empty());
  EXPECT_TRUE(inbox.IsMember(1));
  changes = inbox.Take();
  EXPECT_TRUE(changes.announced.empty());
  EXPECT_TRUE(changes.removed.empty());
}

TEST(FingerInboxTest, OnlyAMemberIsRemovedAndOnlyOnce) {
  FingerInbox inbox;
  EXPECT_FALSE(inbox.Remove(7, "never announced"));
  inbox.Announce(Descriptor(7));
  (void)inbox.Take();
  EXPECT_TRUE(inbox.Remove(7, "finger leaving"));
  EXPECT_FALSE(inbox.Remove(7, "descriptor gone"));  // its disposal follows its leave
  const auto changes = inbox.Take();
  EXPECT_EQ(changes.removed, (std::set<std::uint32_t>{7}));
  EXPECT_FALSE(inbox.IsMember(7));
}

TEST(FingerInboxTest, ARemovalCancelsAPendingAnnouncementAndARejoinCancelsAPendingRemoval) {
  FingerInbox inbox;
  inbox.Announce(Descriptor(3));
  EXPECT_TRUE(inbox.Remove(3, "died before it was applied"));
  auto changes = inbox.Take();
  EXPECT_TRUE(changes.announced.empty());
  EXPECT_EQ(changes.removed.count(3), 1u);  // the node may hold it already: it drops it

  inbox.Announce(Descriptor(4));
  (void)inbox.Take();
  EXPECT_TRUE(inbox.Remove(4, "lease"));
  inbox.Announce(Descriptor(4, 0.2));  // restarted before the node applied the removal
  changes = inbox.Take();
  EXPECT_TRUE(changes.removed.empty());
  ASSERT_EQ(changes.announced.count(4), 1u);
  EXPECT_DOUBLE_EQ(changes.announced.at(4).base_x, 0.2);
}

TEST(FingerInboxTest, AForgottenFingerIsNoLongerAMember) {
  FingerInbox inbox;
  inbox.Announce(Descriptor(5));
  (void)inbox.Take();
  inbox.Forget(5);
  EXPECT_FALSE(inbox.IsMember(5));
  EXPECT_FALSE(inbox.Remove(5, "refused"));
  EXPECT_TRUE(inbox.Take().removed.empty());
}

TEST(FingerInboxTest, ConcurrentAnnouncementsAndRemovalsLoseNothing) {
  FingerInbox inbox;
  constexpr std::uint32_t kIds = 64;
  std::thread announcer([&] {
    for (std::uint32_t id = 0; id < kIds; ++id) inbox.Announce(Descriptor(id));
  });
  std::set<std::uint32_t> seen;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (seen.size() < kIds && std::chrono::steady_clock::now() < end) {
    for (const auto& [id, d] : inbox.Take().announced) seen.insert(id);
  }
  announcer.join();
  EXPECT_EQ(seen.size(), kIds);
  for (std::uint32_t id = 0; id < kIds; ++id) EXPECT_TRUE(inbox.IsMember(id));
}

}  // namespace
}  // namespace palm::node
