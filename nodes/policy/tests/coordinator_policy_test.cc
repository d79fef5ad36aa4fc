// The coordinator's policies: which states a cycle uses and what a repeated wrench gets.
#include "palm/policy/coordinator_policy.h"

#include <gtest/gtest.h>

namespace palm::core {
namespace {

msg::FingerState State(std::uint32_t id, std::uint64_t step) {
  msg::FingerState s;
  s.finger_id = id;
  s.step = step;
  return s;
}

TEST(CoordinatorPolicy, AStateBeforeItsDescriptorIsRefusedThenKeptFromTheAnnouncement) {
  FingerStateBook book;
  EXPECT_EQ(book.OnState(State(3, 0)), FingerStateBook::Accepted::kNoSuchFinger);
  book.Announce(3);  // descriptor seen by the listener, not yet applied by the stage
  EXPECT_EQ(book.OnState(State(3, 1)), FingerStateBook::Accepted::kAccepted);
  std::vector<msg::FingerState> used;
  book.Usable(1, 1, true, &used);
  EXPECT_TRUE(used.empty()) << "not used before the stage knows the finger";
  EXPECT_TRUE(book.StatesComplete(1, false)) << "an unknown finger is not waited for";
  book.MarkKnown(3);
  book.Usable(1, 1, true, &used);
  ASSERT_EQ(used.size(), 1u);
  EXPECT_EQ(used[0].step, 1u) << "the state kept while it was unknown is used";
}

TEST(CoordinatorPolicy, ARefusedDescriptorForgetsOnlyAFingerNeverKnown) {
  FingerStateBook book;
  book.Announce(1);
  book.ForgetUnknown(1);
  EXPECT_EQ(book.OnState(State(1, 0)), FingerStateBook::Accepted::kNoSuchFinger);
  book.Announce(2);
  book.MarkKnown(2);
  book.ForgetUnknown(2);  // a bad re-announcement of a known finger keeps it
  EXPECT_TRUE(book.IsKnown(2));
}

TEST(CoordinatorPolicy, ALaggingStaleFingerIsLeftOutButNotWhenTheWholeSetStalls) {
  FingerStateBook book;
  for (std::uint32_t id : {0u, 1u}) {
    book.Announce(id);
    book.MarkKnown(id);
    book.OnState(State(id, 10));
  }
  EXPECT_TRUE(book.StatesComplete(10, false));
  // Finger 1 misses its deadline.
  EXPECT_TRUE(book.OnDeadlineMissed(1));
  book.OnState(State(0, 11));
  EXPECT_TRUE(book.StatesComplete(11, false)) << "a stale finger is not waited for";
  std::vector<msg::FingerState> used;
  book.Usable(11, 11, false, &used);
  ASSERT_EQ(used.size(), 1u) << "the world moved on without finger 1: it is left out";
  EXPECT_EQ(used[0].finger_id, 0u);
  // The whole set stalls (the world too): object still at step 10, nobody is left out.
  book.Usable(10, 10, false, &used);
  EXPECT_EQ(used.size(), 2u);
  EXPECT_EQ(book.OnState(State(1, 12)), FingerStateBook::Accepted::kBackIn);
  book.OnState(State(0, 12));
  book.Usable(12, 12, false, &used);
  EXPECT_EQ(used.size(), 2u);
}

// Realtime, after a stall of the whole set (the world waited out a deadline): every finger misses
// its state deadline at once. Within the grace the cycle still waits for each of them, so the
// wrench is not shared among the first to answer (a one-step force jump of up to 3 N at a standby
// coordinator's takeover, seen in Clocks/Standby.AKilledOwnerCoordinator...); a finger stale for
// longer than the grace (dead) is no longer waited for.
TEST(CoordinatorPolicy, AFingerJustStaleIsWaitedForDuringTheGraceOnly) {
  const Duration grace = Seconds(StaleGraceSeconds(0.005, 0.05));
  EXPECT_EQ(grace, Seconds(0.02));
  FingerStateBook book(grace);
  FakeClock clock;
  for (std::uint32_t id : {0u, 1u, 2u}) {
    book.Announce(id);
    book.MarkKnown(id);
    book.OnState(State(id, 10));
  }
  for (std::uint32_t id : {0u, 1u, 2u}) EXPECT_TRUE(book.OnDeadlineMissed(id, clock.Now()));
  // The world steps again; finger 0's state of step 11 comes first.
  book.OnState(State(0, 11));
  clock.AdvanceSeconds(0.001);
  EXPECT_FALSE(book.StatesComplete(11, false, clock.Now())) << "just stale: still waited for";
  EXPECT_EQ(book.Missing(11, clock.Now()), " 1@10 2@10");
  EXPECT_EQ(book.OnState(State(1, 11)), FingerStateBook::Accepted::kBackIn);
  EXPECT_EQ(book.OnState(State(2, 11)), FingerStateBook::Accepted::kBackIn);
  EXPECT_TRUE(book.StatesComplete(11, false, clock.Now()));
  std::vector<msg::FingerState> used;
  book.Usable(11, 11, false, &used);
  EXPECT_EQ(used.size(), 3u) << "nobody is left out after the stall";
  // Finger 2 dies: stale, and past the grace it is no longer waited for.
  EXPECT_TRUE(book.OnDeadlineMissed(2, clock.Now()));
  book.OnState(State(0, 12));
  book.OnState(State(1, 12));
  EXPECT_FALSE(book.StatesComplete(12, false, clock.Now() + grace / 2));
  EXPECT_TRUE(book.StatesComplete(12, false, clock.Now() + grace));
  book.Usable(12, 12, false, &used);
  EXPECT_EQ(used.size(), 2u) << "the dead finger lags the object: left out";
}

TEST(CoordinatorPolicy, LockstepUsesOnlyStatesOfTheWrenchsStepAndNamesTheMissing) {
  FingerStateBook book;
  for (std::uint32_t id : {0u, 1u}) {
    book.Announce(id);
    book.MarkKnown(id);
  }
  book.OnState(State(0, 5));
  book.OnState(State(1, 4));
  EXPECT_FALSE(book.StatesComplete(5, false));
  EXPECT_EQ(book.Missing(5), " 1@4");
  std::vector<msg::FingerState> used;
  book.Usable(5, 5, true, &used);
  EXPECT_EQ(used.size(), 1u);
  book.Usable(5, 5, false, &used);
  EXPECT_EQ(used.size(), 2u) << "realtime uses the newest of each";
}

// A hardware finger's state carries the newest object step it sensed after, which may be ahead of
// the wrench being solved (its board streams on its own clock): a newer state is no missing one.
TEST(CoordinatorPolicy, AStateNewerThanTheStepCompletesIt) {
  FingerStateBook book;
  for (std::uint32_t id : {0u, 1u}) {
    book.Announce(id);
    book.MarkKnown(id);
  }
  book.OnState(State(0, 7));
  book.OnState(State(1, 6));
  EXPECT_TRUE(book.StatesComplete(6, false));
  EXPECT_FALSE(book.StatesComplete(7, false));
  EXPECT_EQ(book.Missing(7), " 1@6");
  book.OnState(State(1, 8));
  EXPECT_TRUE(book.StatesComplete(7, false));
  EXPECT_EQ(book.Missing(7), "");
}

// Lockstep decides nothing on a deadline (the node does not call OnDeadlineMissed there): a late
// state is waited for; a finger that departs is neither waited for nor used, until announced again.
TEST(CoordinatorPolicy, ADepartedFingerIsNeitherWaitedForNorUsedUntilAnnouncedAgain) {
  FingerStateBook book;
  for (std::uint32_t id : {0u, 1u}) {
    book.Announce(id);
    book.MarkKnown(id);
    book.OnState(State(id, 4));
  }
  book.OnState(State(0, 5));
  EXPECT_FALSE(book.StatesComplete(5, false)) << "a late state is waited for";
  book.Depart(1);
  EXPECT_TRUE(book.StatesComplete(5, false)) << "a departed finger is still waited for";
  EXPECT_EQ(book.Missing(5), "");
  std::vector<msg::FingerState> used;
  book.Usable(4, 4, false, &used);
  ASSERT_EQ(used.size(), 1u) << "a departed finger's state is still used";
  EXPECT_EQ(used[0].finger_id, 0u);
  book.Announce(1);  // readmitted before its removal was applied
  EXPECT_FALSE(book.StatesComplete(5, false));
  book.Usable(4, 4, false, &used);
  EXPECT_EQ(used.size(), 2u);
}

// A finger without any state is waited for in the first cycle (the run's start: the world sends
// every starting finger its joints) and not after it (one taken in mid-run is stepped by the
// world only from its next step on).
TEST(CoordinatorPolicy, AFingerWithoutAStateIsWaitedForInTheFirstCycleOnly) {
  FingerStateBook book;
  book.Announce(0);
  book.MarkKnown(0);
  EXPECT_FALSE(book.StatesComplete(0, true));
  EXPECT_EQ(book.Missing(0), " 0@none");
  EXPECT_TRUE(book.StatesComplete(0, false));
  book.OnState(State(0, 0));
  EXPECT_TRUE(book.StatesComplete(0, true));
  WrenchSequencer seq;
  EXPECT_TRUE(seq.first());
  seq.Done(0);
  EXPECT_FALSE(seq.first());
}

TEST(CoordinatorPolicy, ARepeatedStepIsAnsweredAgainAndAnOlderOneIgnored) {
  WrenchSequencer seq;
  EXPECT_EQ(seq.OnWrench(0), WrenchSequencer::Action::kSolve)
      << "the first wrench, whatever its step";
  seq.Done(0);
  EXPECT_EQ(seq.OnWrench(0), WrenchSequencer::Action::kAgain);
  EXPECT_EQ(seq.OnWrench(1), WrenchSequencer::Action::kSolve);
  seq.Done(5);
  EXPECT_EQ(seq.OnWrench(4), WrenchSequencer::Action::kIgnore);
  EXPECT_TRUE(WrenchSequencer::Outdated(5, 6));
  EXPECT_FALSE(WrenchSequencer::Outdated(5, 5));
}

TEST(CoordinatorPolicy, ARepeatedStepOverTheSameFingersReusesTheCachedCommands) {
  std::vector<msg::FingerState> states = {State(0, 3), State(2, 3)};
  std::vector<msg::FingerCommand> commands(2);
  commands[0].finger_id = 0;
  commands[1].finger_id = 2;
  EXPECT_TRUE(WrenchSequencer::SameFingers(states, commands));
  states.push_back(State(3, 3));  // a finger joined between the two: solve anew
  EXPECT_FALSE(WrenchSequencer::SameFingers(states, commands));
}

}  // namespace
}  // namespace palm::core
