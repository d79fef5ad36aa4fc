// The world's policies under a fake clock: each test runs in microseconds.
#include "palm/policy/world_policy.h"

#include <gtest/gtest.h>

namespace palm::core {
namespace {

msg::FingerActuation Actuation(std::uint32_t id, std::uint64_t step) {
  msg::FingerActuation a;
  a.finger_id = id;
  a.step = step;
  a.torque = {0.1 * id, -0.1};
  return a;
}

WorldPolicySettings Realtime() {
  return {.lockstep = false, .period_s = 0.005, .deadline_s = 0.05};
}

// Three fingers answering step k; returns the clock after them.
void AllAnswer(ActuationBook& book, std::uint64_t k, FakeClock& clock,
               std::initializer_list<std::uint32_t> ids) {
  for (std::uint32_t id : ids) {
    clock.AdvanceSeconds(0.0002);
    book.OnActuation(Actuation(id, k), clock.Now());
  }
}

TEST(WorldPolicy, StaleGraceIsFourPeriodsAtLeastTenMillisecondsAtMostTheDeadline) {
  EXPECT_DOUBLE_EQ(Realtime().StaleGrace(), 0.02);
  EXPECT_DOUBLE_EQ((WorldPolicySettings{false, 0.001, 0.05}).StaleGrace(), 0.01);
  EXPECT_DOUBLE_EQ((WorldPolicySettings{false, 0.02, 0.05}).StaleGrace(), 0.05);
  EXPECT_EQ(Realtime().FreshSteps(), 10u);
}

TEST(WorldPolicy, AStepSomeFingersAnsweredWaitsThePartialWaitForTheOthers) {
  FakeClock clock;
  ActuationBook book(Realtime());
  for (std::uint32_t id : {0u, 1u, 2u}) book.Join(id);
  AllAnswer(book, 1, clock, {0, 1, 2});
  // Step 2: nobody has answered (the machine is late), then fingers 0 and 2 (1 died).
  EXPECT_FALSE(book.AnyAnswered(2));
  AllAnswer(book, 2, clock, {0, 2});
  EXPECT_TRUE(book.AnyAnswered(2));
  EXPECT_FALSE(book.Complete(2, clock.Now(), /*first=*/false));
  EXPECT_EQ(book.PartialWait(), Seconds(0.5 * Realtime().deadline_s));
  // Finger 1 keeps its newest torques while they are fresh: step 2 applies all three.
  std::uint64_t current = 0, late = 0;
  EXPECT_EQ(book.ToApply(2, &current, &late).size(), 3u);
  EXPECT_EQ(current, 2u);
  EXPECT_EQ(late, 1u);
  // A finger that departed answers nothing that counts.
  book.Depart(0);
  book.Depart(2);
  EXPECT_FALSE(book.AnyAnswered(2));
}

TEST(WorldPolicy, AKilledFingerIsWaitedForDuringTheGraceThenSkipped) {
  FakeClock clock;
  ActuationBook book(Realtime());
  for (std::uint32_t id : {0u, 1u, 2u}) book.Join(id);
  AllAnswer(book, 7, clock, {0, 1, 2});
  EXPECT_TRUE(book.Complete(7, clock.Now(), false));
  // Finger 2 dies: the others answer step 8, finger 2 never does.
  AllAnswer(book, 8, clock, {0, 1});
  EXPECT_FALSE(book.Complete(8, clock.Now(), false))
      << "a finger that just fell silent is waited for";
  clock.AdvanceSeconds(0.05);
  ASSERT_TRUE(book.OnDeadlineMissed(2, clock.Now()));
  EXPECT_FALSE(book.OnDeadlineMissed(2, clock.Now())) << "stale once until it answers";
  EXPECT_FALSE(book.Complete(8, clock.Now(), false)) << "still within the grace";
  clock.AdvanceSeconds(0.019);
  EXPECT_FALSE(book.Complete(8, clock.Now(), false));
  clock.AdvanceSeconds(0.002);
  EXPECT_TRUE(book.Complete(8, clock.Now(), false)) << "past the grace the dead finger is skipped";
  // Its old answer is no longer applied once it is older than the deadline in steps.
  std::uint64_t current = 0, late = 0;
  EXPECT_EQ(book.ToApply(8, &current, &late).size(), 3u);
  EXPECT_EQ(book.ToApply(18, &current, &late).size(), 2u);
}

TEST(WorldPolicy, AWholeMachineStallDoesNotDropTheFingers) {
  FakeClock clock;
  ActuationBook book(Realtime());
  for (std::uint32_t id : {0u, 1u, 2u, 3u}) book.Join(id);
  AllAnswer(book, 3, clock, {0, 1, 2, 3});
  // The machine stalls for 80 ms: every finger misses its deadline at once.
  clock.AdvanceSeconds(0.08);
  for (std::uint32_t id : {0u, 1u, 2u, 3u}) EXPECT_TRUE(book.OnDeadlineMissed(id, clock.Now()));
  // The world publishes step 4; every finger is still waited for.
  EXPECT_FALSE(book.Complete(4, clock.Now(), false));
  // They answer within a cycle: the step integrates with all of them, not with stale torques.
  AllAnswer(book, 4, clock, {0, 1, 2, 3});
  EXPECT_TRUE(book.Complete(4, clock.Now(), false));
  std::uint64_t current = 0, late = 0;
  EXPECT_EQ(book.ToApply(4, &current, &late).size(), 4u);
  EXPECT_EQ(current, 4u);
  EXPECT_EQ(late, 0u);
}

TEST(WorldPolicy, ActuationsOfUnknownFingersAreRefusedAndAStaleFingerAnswersAgain) {
  FakeClock clock;
  ActuationBook book(Realtime());
  book.Join(1);
  EXPECT_EQ(book.OnActuation(Actuation(5, 0), clock.Now()), ActuationBook::Accepted::kNoSuchFinger);
  EXPECT_EQ(book.OnActuation(Actuation(1, 0), clock.Now()), ActuationBook::Accepted::kAccepted);
  book.OnDeadlineMissed(1, clock.Now());
  EXPECT_EQ(book.OnActuation(Actuation(1, 1), clock.Now()), ActuationBook::Accepted::kAnswersAgain);
  book.Leave(1);
  EXPECT_FALSE(book.IsLive(1));
  EXPECT_EQ(book.OnActuation(Actuation(1, 2), clock.Now()), ActuationBook::Accepted::kNoSuchFinger);
}

TEST(WorldPolicy, TheFirstStepWaitsForEveryFingersAnswerAndCommand) {
  FakeClock clock;
  ActuationBook book({.lockstep = false});
  book.Join(0);
  book.Join(1);
  EXPECT_FALSE(book.Complete(0, clock.Now(), true));
  AllAnswer(book, 0, clock, {0, 1});
  EXPECT_FALSE(book.Complete(0, clock.Now(), true))
      << "answers without commands do not close the chain";
  book.OnCommanded(0);
  EXPECT_FALSE(book.Complete(0, clock.Now(), true));
  book.OnCommanded(1);
  EXPECT_TRUE(book.Complete(0, clock.Now(), true));
}

TEST(WorldPolicy, LockstepResendRecoversALostSample) {
  FakeClock clock;
  ActuationBook book({.lockstep = true, .period_s = 0.005, .deadline_s = 0.2});
  book.Join(0);
  book.Join(1);
  AllAnswer(book, 0, clock, {0, 1});
  // Step 1: finger 1's answer is lost on the way.
  LockstepCollector collect(clock.Now(), Seconds(0.2), Seconds(0.005));
  book.OnActuation(Actuation(0, 1), clock.Now());
  EXPECT_EQ(collect.Next(clock.Now(), book.Complete(1, clock.Now(), false)),
            LockstepCollector::Action::kWait);
  EXPECT_EQ(collect.WaitUntil(), clock.Now() + Seconds(0.005));
  clock.AdvanceSeconds(0.005);
  EXPECT_EQ(collect.Next(clock.Now(), book.Complete(1, clock.Now(), false)),
            LockstepCollector::Action::kResend);
  EXPECT_EQ(collect.resends(), 1u);
  // The resent inputs are answered from the finger's cache.
  book.OnActuation(Actuation(1, 1), clock.Now());
  EXPECT_EQ(collect.Next(clock.Now(), book.Complete(1, clock.Now(), false)),
            LockstepCollector::Action::kIntegrate);
  std::uint64_t current = 0, late = 0;
  EXPECT_EQ(book.ToApply(1, &current, &late).size(), 2u);
}

TEST(WorldPolicy, LockstepGivesUpAtTheDeadlineAndNamesTheMissingFinger) {
  FakeClock clock;
  ActuationBook book({.lockstep = true, .period_s = 0.005, .deadline_s = 0.2});
  book.Join(0);
  book.Join(1);
  AllAnswer(book, 0, clock, {0, 1});
  LockstepCollector collect(clock.Now(), Seconds(0.2), Seconds(0.005));
  book.OnActuation(Actuation(0, 1), clock.Now());
  int resends = 0;
  for (int i = 0; i < 100; ++i) {
    clock.AdvanceSeconds(0.005);
    const auto a = collect.Next(clock.Now(), book.Complete(1, clock.Now(), false));
    if (a == LockstepCollector::Action::kGiveUp) break;
    if (a == LockstepCollector::Action::kResend) ++resends;
  }
  EXPECT_EQ(resends, 39);
  EXPECT_EQ(book.Missing(1, false), std::vector<std::uint32_t>{1});
  // In lockstep a stale finger is waited for until the collector gives up: determinism first.
  book.OnDeadlineMissed(1, clock.Now());
  clock.AdvanceSeconds(1.0);
  EXPECT_FALSE(book.Complete(1, clock.Now(), false));
}

// A finger that departs (it left, or DDS ended its instances at its lease) is not waited for from
// that event on, in lockstep as in realtime, and is waited for again once it returns.
TEST(WorldPolicy, ADepartedFingerIsNotWaitedForUntilItReturns) {
  FakeClock clock;
  ActuationBook book({.lockstep = true, .period_s = 0.005, .deadline_s = 0.2});
  book.Join(0);
  book.Join(1);
  AllAnswer(book, 0, clock, {0, 1});
  book.OnActuation(Actuation(0, 1), clock.Now());
  EXPECT_FALSE(book.Complete(1, clock.Now(), false));
  book.Depart(1);
  EXPECT_TRUE(book.Complete(1, clock.Now(), false)) << "a departed finger is still waited for";
  EXPECT_TRUE(book.Missing(1, false).empty()) << "a departed finger is still counted as a miss";
  EXPECT_TRUE(book.IsLive(1)) << "the removal itself is applied between steps";
  book.Return(1);
  EXPECT_FALSE(book.Complete(1, clock.Now(), false)) << "a returned finger is not waited for";
  book.OnActuation(Actuation(1, 1), clock.Now());
  EXPECT_TRUE(book.Complete(1, clock.Now(), false));
}

TEST(WorldPolicy, TheRealtimeClockCatchesUpAndRestartsWhenADeadlineBehind) {
  FakeClock clock;
  RealtimeTicker ticker(Realtime());
  ticker.Start(clock.Now());
  const TimePoint t0 = clock.Now();
  const TimePoint latest = ticker.NextTick();
  EXPECT_EQ(ticker.tick(), t0 + Seconds(0.005));
  EXPECT_EQ(latest, t0 + Seconds(0.05));
  clock.AdvanceSeconds(0.001);
  EXPECT_EQ(ticker.AfterCollect(clock.Now(), true), t0 + Seconds(0.005));
  EXPECT_EQ(ticker.overrun_steps(), 0u);
  // A late cycle: answers come 10 ms after the tick, within the deadline: no restart.
  ticker.NextTick();
  clock.AdvanceSeconds(0.019);
  EXPECT_EQ(ticker.AfterCollect(clock.Now(), true), t0 + Seconds(0.010));
  EXPECT_EQ(ticker.overrun_steps(), 1u);
  EXPECT_EQ(ticker.restarts(), 0u);
  // A stall past the deadline: the clock restarts from now, no burst of steps.
  ticker.NextTick();
  clock.AdvanceSeconds(0.2);
  EXPECT_EQ(ticker.AfterCollect(clock.Now(), false), clock.Now());
  EXPECT_EQ(ticker.restarts(), 1u);
  EXPECT_EQ(ticker.late_steps(), 1u);
}

}  // namespace
}  // namespace palm::core
