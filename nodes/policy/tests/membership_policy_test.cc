// Who holds a finger id (FingerClaims) and what a finger does when it sees its id claimed by
// another process (OnOwnIdClaimed), under a fake clock.
#include "palm/policy/membership_policy.h"

#include <gtest/gtest.h>

namespace palm::core {
namespace {

using A = FingerClaims::Announce;
using S = FingerClaims::Sample;

TEST(MembershipPolicy, IncarnationsAreNonzeroAndOrderedByStartTime) {
  EXPECT_NE(MakeIncarnation(0, 0), 0u);
  const std::uint64_t early = MakeIncarnation(1'800'000'000'000'000'000, 0xFFFFF);
  const std::uint64_t late = MakeIncarnation(1'800'000'000'001'000'000, 0);  // 1 ms later
  EXPECT_LT(early, late);
  EXPECT_NE(MakeIncarnation(5'000'000, 1), MakeIncarnation(5'000'000, 2));
}

TEST(MembershipPolicy, TheFirstIncarnationKeepsItsIdWhileLive) {
  FakeClock clock;
  FingerClaims c;
  EXPECT_EQ(c.OnDescriptor(1, 100, clock.Now()).verdict, A::kAdmit);
  clock.AdvanceSeconds(0.2);
  const auto refused = c.OnDescriptor(1, 200, clock.Now());
  EXPECT_EQ(refused.verdict, A::kRefuse);
  EXPECT_EQ(refused.holder, 100u);
  EXPECT_EQ(c.Holder(1), 100u);
  // The duplicate's samples and its LEAVING are refused; the holder's pass.
  EXPECT_EQ(c.OnSample(1, 200, false, clock.Now()), S::kOtherIncarnation);
  EXPECT_EQ(c.OnSample(1, 200, true, clock.Now()), S::kOtherIncarnation);
  EXPECT_EQ(c.OnSample(1, 100, false, clock.Now()), S::kPass);
  // The duplicate's disposals (no incarnation) do not evict a holder that is still heard.
  EXPECT_TRUE(c.OnDisposed(1, clock.Now()));
  for (int i = 0; i < 400; ++i) {
    clock.AdvanceSeconds(0.005);
    EXPECT_EQ(c.OnSample(1, 100, false, clock.Now()), S::kPass);
    EXPECT_TRUE(c.Expire(clock.Now()).empty());
  }
  EXPECT_EQ(c.Holder(1), 100u);
  EXPECT_EQ(c.OnSample(1, 100, true, clock.Now()), S::kLeave);
  EXPECT_EQ(c.Holder(1), 0u);
  EXPECT_EQ(c.OnSample(1, 100, false, clock.Now()), S::kNotMember);
  // Readmission: whoever announces next.
  EXPECT_EQ(c.OnDescriptor(1, 200, clock.Now()).verdict, A::kAdmit);
}

TEST(MembershipPolicy, ASilentHolderIsTakenOverAndADisposedSilentOneRemoved) {
  FakeClock clock;
  FingerClaims c({.silent_after_s = 1.5, .disposed_silent_s = 0.5});
  c.OnDescriptor(2, 100, clock.Now());
  clock.AdvanceSeconds(1.4);
  EXPECT_EQ(c.OnDescriptor(2, 300, clock.Now()).verdict, A::kRefuse);
  clock.AdvanceSeconds(0.2);
  const auto d = c.OnDescriptor(2, 300, clock.Now());
  EXPECT_EQ(d.verdict, A::kTakeOver);
  EXPECT_EQ(d.holder, 100u);
  EXPECT_NEAR(d.holder_silent_s, 1.6, 1e-6);
  EXPECT_EQ(c.Holder(2), 300u);
  EXPECT_EQ(c.OnDescriptor(2, 300, clock.Now()).verdict, A::kRefresh);
  EXPECT_EQ(c.OnDescriptor(2, 0, clock.Now()).verdict, A::kNoIncarnation);

  EXPECT_TRUE(c.OnDisposed(2, clock.Now()));
  clock.AdvanceSeconds(0.4);
  EXPECT_TRUE(c.Expire(clock.Now()).empty());
  clock.AdvanceSeconds(0.2);
  EXPECT_EQ(c.Expire(clock.Now()), std::vector<std::uint32_t>{2});
  EXPECT_EQ(c.Holder(2), 0u);
  EXPECT_FALSE(c.OnDisposed(2, clock.Now())) << "a disposal of an id nobody holds";
  c.OnDescriptor(3, 7, clock.Now());
  EXPECT_TRUE(c.OnNoWriters(3));
  EXPECT_FALSE(c.OnNoWriters(3));
}

TEST(MembershipPolicy, AFingerRefusesToStartOrYieldsOnlyWhileJoining) {
  // Before it announced: any other live incarnation of its id.
  EXPECT_EQ(OnOwnIdClaimed(500, 900, -1.0, 2.0), SelfClaim::kRefuseToStart);
  EXPECT_EQ(OnOwnIdClaimed(500, 100, -1.0, 2.0), SelfClaim::kRefuseToStart);
  // Started together: the later start yields, the earlier keeps it.
  EXPECT_EQ(OnOwnIdClaimed(500, 100, 0.3, 2.0), SelfClaim::kYield);
  EXPECT_EQ(OnOwnIdClaimed(100, 500, 0.3, 2.0), SelfClaim::kKeep);
  // A finger in use keeps running whatever claims its id (a phantom, a stale copy).
  EXPECT_EQ(OnOwnIdClaimed(500, 100, 30.0, 2.0), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 500, -1.0, 2.0), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 0, -1.0, 2.0), SelfClaim::kKeep);
}

}  // namespace
}  // namespace palm::core
