// Who holds a finger id (FingerClaims, the world's and the coordinator's one rule) and what a
// finger process does when it sees its id claimed by another (OnOwnIdClaimed) or commands for
// another incarnation (OwnClaim), under a fake clock.
#include "palm/core/membership_policy.h"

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

TEST(MembershipPolicy, AFingerRefusesToStartOnlyBeforeItAnnounced) {
  // Before it announced: any other live incarnation of its id.
  EXPECT_EQ(OnOwnIdClaimed(500, 900, -1.0), SelfClaim::kRefuseToStart);
  EXPECT_EQ(OnOwnIdClaimed(500, 100, -1.0), SelfClaim::kRefuseToStart);
  // After: no start time makes it go, not an earlier one in its first seconds either.
  EXPECT_EQ(OnOwnIdClaimed(500, 100, 0.0), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 100, 0.3), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(100, 500, 0.3), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 100, 30.0), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 500, -1.0), SelfClaim::kKeep);
  EXPECT_EQ(OnOwnIdClaimed(500, 0, -1.0), SelfClaim::kKeep);
}

TEST(MembershipPolicy, AProcessLeavesWhenTheCommandsNameAnotherIncarnation) {
  FakeClock clock;
  OwnClaim own(100, 1.0);
  EXPECT_EQ(own.OnCommand(0, clock.Now()), OwnClaim::Command::kNobodys);
  EXPECT_EQ(own.OnCommand(100, clock.Now()), OwnClaim::Command::kMine);
  // Commands for another incarnation: not acted on; past 1 s of them, the id is given up.
  EXPECT_EQ(own.OnCommand(500, clock.Now()), OwnClaim::Command::kOthers);
  EXPECT_EQ(own.other(), 500u);
  clock.AdvanceSeconds(0.9);
  EXPECT_EQ(own.OnCommand(500, clock.Now()), OwnClaim::Command::kOthers);
  EXPECT_FALSE(own.MustYield(clock.Now()));
  // One for this process (a failover's new owner that still names it) starts the wait again.
  EXPECT_EQ(own.OnCommand(100, clock.Now()), OwnClaim::Command::kMine);
  clock.AdvanceSeconds(0.5);
  own.OnCommand(500, clock.Now());
  clock.AdvanceSeconds(0.9);
  EXPECT_FALSE(own.MustYield(clock.Now()));
  clock.AdvanceSeconds(0.2);
  EXPECT_TRUE(own.MustYield(clock.Now()));
}

// The hand's nodes (world and coordinator: two FingerClaims) and the finger processes (OwnClaim),
// each fed the events its node would see, every 5 ms (a 200 Hz run). The holder of each node at
// the end, and which process leaves.
struct Hand {
  FakeClock clock;
  FingerClaims world, coordinator;
  void Announce(std::uint64_t inc) {
    world.OnDescriptor(1, inc, clock.Now());
    coordinator.OnDescriptor(1, inc, clock.Now());
  }
  void State(std::uint64_t inc, bool leaving = false) {
    world.OnSample(1, inc, leaving, clock.Now());
    coordinator.OnSample(1, inc, leaving, clock.Now());
  }
};

TEST(MembershipPolicy, AnEarlierClaimDoesNotEvictARunningFinger) {
  Hand h;
  OwnClaim real(500);
  h.Announce(500);
  for (int k = 0; k < 600; ++k) {  // 3 s
    if (k == 20) {
      // A phantom's claim with an earlier start, 0.1 s after the real finger's start.
      EXPECT_EQ(h.world.OnDescriptor(1, 100, h.clock.Now()).verdict, FingerClaims::Announce::kRefuse);
      EXPECT_EQ(h.coordinator.OnDescriptor(1, 100, h.clock.Now()).verdict,
                FingerClaims::Announce::kRefuse);
      EXPECT_EQ(OnOwnIdClaimed(500, 100, 0.1), SelfClaim::kKeep);
    }
    if (k > 20 && k % 100 == 0) h.State(100);  // and its states: refused
    h.State(500);
    EXPECT_EQ(real.OnCommand(h.coordinator.Holder(1), h.clock.Now()), OwnClaim::Command::kMine);
    h.clock.AdvanceSeconds(0.005);
  }
  EXPECT_EQ(h.world.Holder(1), 500u);
  EXPECT_EQ(h.coordinator.Holder(1), 500u);
  EXPECT_FALSE(real.MustYield(h.clock.Now()));
}

TEST(MembershipPolicy, AFingerBackFromItsLeaseYieldsToItsReplacement) {
  Hand h;
  OwnClaim original(100), replacement(500);
  h.Announce(100);
  h.State(100);
  // The original frozen 2 s: its lease ends at 1 s at both nodes, the replacement starts at 1.2 s.
  h.clock.AdvanceSeconds(1.0);
  EXPECT_TRUE(h.world.OnNoWriters(1));
  EXPECT_TRUE(h.coordinator.OnNoWriters(1));
  h.clock.AdvanceSeconds(0.2);
  h.Announce(500);
  EXPECT_EQ(h.world.Holder(1), 500u);
  bool original_left = false;
  for (int k = 0; k < 600 && !original_left; ++k) {
    h.State(500);
    EXPECT_EQ(replacement.OnCommand(h.coordinator.Holder(1), h.clock.Now()),
              OwnClaim::Command::kMine);
    if (h.clock.Now() >= TimePoint{} + Seconds(2.0)) {
      // The original resumes: its descriptor and states are fenced; its commands name 500.
      EXPECT_EQ(h.world.OnDescriptor(1, 100, h.clock.Now()).verdict, FingerClaims::Announce::kRefuse);
      EXPECT_EQ(h.world.OnSample(1, 100, false, h.clock.Now()), FingerClaims::Sample::kOtherIncarnation);
      EXPECT_EQ(h.coordinator.OnSample(1, 100, false, h.clock.Now()),
                FingerClaims::Sample::kOtherIncarnation);
      EXPECT_EQ(original.OnCommand(h.coordinator.Holder(1), h.clock.Now()),
                OwnClaim::Command::kOthers);
      EXPECT_EQ(OnOwnIdClaimed(500, 100, 0.8), SelfClaim::kKeep) << "the replacement stays";
      original_left = original.MustYield(h.clock.Now());
    }
    h.clock.AdvanceSeconds(0.005);
  }
  EXPECT_TRUE(original_left) << "the stale original gives the id up";
  EXPECT_FALSE(replacement.MustYield(h.clock.Now()));
  // Its LEAVING on the way out is another incarnation's: refused, the replacement stays.
  h.State(100, /*leaving=*/true);
  EXPECT_EQ(h.world.Holder(1), 500u);
  EXPECT_EQ(h.coordinator.Holder(1), 500u);
}

TEST(MembershipPolicy, AContenderNoLongerHeardIsNotTakenIn) {
  FakeClock clock;
  FingerClaims c;
  c.OnDescriptor(1, 100, clock.Now());
  EXPECT_EQ(c.OnDescriptor(1, 500, clock.Now()).verdict, FingerClaims::Announce::kRefuse);
  clock.AdvanceSeconds(2.0);  // the contender silent since (a phantom that announced once)
  c.OnSample(1, 100, /*leaving=*/true, clock.Now());
  EXPECT_EQ(c.TakeContender(1, clock.Now()), 0u);
  EXPECT_EQ(c.Holder(1), 0u);
  // A contender's own LEAVING ends its contention.
  c.OnDescriptor(2, 100, clock.Now());
  c.OnDescriptor(2, 500, clock.Now());
  c.OnSample(2, 500, /*leaving=*/true, clock.Now());
  EXPECT_TRUE(c.OnNoWriters(2));
  EXPECT_EQ(c.TakeContender(2, clock.Now()), 0u);
}

TEST(MembershipPolicy, TwoProcessesStartedTogetherEndWithOneHolderAtBothNodes) {
  // The two announcements reach the world and the coordinator in opposite orders.
  FakeClock clock;
  FingerClaims world, coordinator;
  OwnClaim a(100), b(500);
  world.OnDescriptor(1, 100, clock.Now());
  world.OnDescriptor(1, 500, clock.Now());
  coordinator.OnDescriptor(1, 500, clock.Now());
  coordinator.OnDescriptor(1, 100, clock.Now());
  bool a_left = false;
  for (int k = 0; k < 1000; ++k) {
    const auto now = clock.Now();
    if (!a_left) {
      world.OnSample(1, 100, false, now);
      coordinator.OnSample(1, 100, false, now);
      a.OnCommand(coordinator.Holder(1), now);
      if (a.MustYield(now)) {
        a_left = true;
        // Its LEAVING removes it where it was held; the refused contender is taken in there.
        EXPECT_EQ(world.OnSample(1, 100, /*leaving=*/true, now), FingerClaims::Sample::kLeave);
        EXPECT_EQ(world.TakeContender(1, now), 500u);
        EXPECT_EQ(coordinator.OnSample(1, 100, /*leaving=*/true, now),
                  FingerClaims::Sample::kOtherIncarnation);
      }
    }
    world.OnSample(1, 500, false, now);
    coordinator.OnSample(1, 500, false, now);
    b.OnCommand(coordinator.Holder(1), now);
    // b is commanded from the start (the coordinator holds it): it does not announce again.
    clock.AdvanceSeconds(0.005);
  }
  EXPECT_TRUE(a_left);
  EXPECT_FALSE(b.MustYield(clock.Now()));
  EXPECT_EQ(world.Holder(1), 500u);
  EXPECT_EQ(coordinator.Holder(1), 500u);
}

TEST(MembershipPolicy, AHolderThatNeverAnswersFencesNothingPastItsFirstSeconds) {
  FakeClock clock;
  FingerClaims c({.silent_after_s = 1.5});
  c.OnDescriptor(4, 100, clock.Now());
  clock.AdvanceSeconds(1.0);
  EXPECT_EQ(c.OnDescriptor(4, 100, clock.Now()).verdict, A::kRefresh);  // announces, never answers
  EXPECT_EQ(c.OnDescriptor(4, 200, clock.Now()).verdict, A::kRefuse) << "within its first 1.5 s";
  clock.AdvanceSeconds(0.6);
  EXPECT_EQ(c.OnDescriptor(4, 100, clock.Now()).verdict, A::kRefresh);
  const auto d = c.OnDescriptor(4, 200, clock.Now());
  EXPECT_EQ(d.verdict, A::kTakeOver);
  EXPECT_LT(d.holder_silent_s, 0.0) << "taken over for never answering, not for silence";
  // A holder that answers keeps its id however long it runs.
  c.OnSample(4, 200, false, clock.Now());
  clock.AdvanceSeconds(10.0);
  c.OnSample(4, 200, false, clock.Now());
  EXPECT_EQ(c.OnDescriptor(4, 300, clock.Now()).verdict, A::kRefuse);
}

TEST(MembershipPolicy, AFullSetMakesRoomFromAPhantomNeverFromAnAnsweringFinger) {
  FakeClock clock;
  FingerClaims c({.silent_after_s = 1.5, .max_members = 3});
  c.OnDescriptor(0, 10, clock.Now());
  c.OnSample(0, 10, false, clock.Now());
  c.OnDescriptor(20, 200, clock.Now());  // phantoms: descriptors only
  clock.AdvanceSeconds(0.1);
  c.OnDescriptor(21, 210, clock.Now());
  // Full, and the phantoms are within their first seconds: refused, with that reason.
  EXPECT_EQ(c.OnDescriptor(3, 30, clock.Now()).verdict, A::kSetFull);
  clock.AdvanceSeconds(2.0);
  c.OnSample(0, 10, false, clock.Now());
  c.OnDescriptor(20, 200, clock.Now());  // re-announcing does not count as answering
  const auto d = c.OnDescriptor(3, 30, clock.Now());
  EXPECT_EQ(d.verdict, A::kAdmit);
  EXPECT_EQ(d.evicted, 20) << "the longest-admitted phantom goes first";
  EXPECT_EQ(c.Holder(3), 30u);
  EXPECT_EQ(c.Holder(0), 10u);
  EXPECT_EQ(c.size(), 3u);
  // With every member answering, a newcomer is refused: the set is full.
  c.OnSample(3, 30, false, clock.Now());
  c.OnSample(21, 210, false, clock.Now());
  EXPECT_EQ(c.OnDescriptor(5, 50, clock.Now()).verdict, A::kSetFull);
}

}  // namespace
}  // namespace palm::core
