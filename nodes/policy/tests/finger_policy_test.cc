// The finger's supervision: hold, then release, when its commands are lost, back when they return,
// safe on a fault of its own plant, the repeated step answered from cache, the leave sequence.
#include "palm/policy/finger_policy.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "palm/common/time.h"

namespace palm::core {
namespace {

msg::JointState Joints(std::uint64_t step) {
  msg::JointState js;
  js.finger_id = 1;
  js.step = step;
  return js;
}

msg::FingerCommand Command(std::uint64_t step) {
  msg::FingerCommand c;
  c.finger_id = 1;
  c.step = step;
  c.force = {0.5, -0.25};
  return c;
}

TEST(FingerPolicy, NothingIsDoneBeforeTheFirstJointState) {
  FingerSupervisor f({.safe_after = 3, .lockstep = false});
  f.OnCommand(Command(0));
  EXPECT_TRUE(f.HasWork());
  const auto d = f.Decide();
  EXPECT_FALSE(d.sense);
  EXPECT_FALSE(d.act);
  EXPECT_FALSE(f.HasWork()) << "the early command is consumed, not acted on later";
}

TEST(FingerPolicy, LostCommandsHoldThenReleaseAndEndWhenTheyReturn) {
  FakeClock clock;
  FingerSupervisor f(
      {.safe_after = 3, .lockstep = true, .hold_time_s = 2.0, .release_time_s = 1.0});
  f.OnJoints(Joints(10));
  f.OnCommand(Command(10), clock.Now());
  auto d = f.Decide(clock.Now());
  EXPECT_TRUE(d.sense && d.act && d.use_command);
  EXPECT_EQ(d.phase, FingerPhase::kCommanded);
  // Commands stop; the plant keeps stepping; three deadlines pass.
  for (int i = 0; i < 3; ++i) f.OnCommandDeadlineMissed();
  f.OnJoints(Joints(11));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kCommanded)
      << "one step after the last command: the chain may just be slow";
  EXPECT_FALSE(d.act) << "no fresh command and not lost: nothing is sent";
  f.OnJoints(Joints(12));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kHold);
  EXPECT_TRUE(d.phase_changed);
  EXPECT_TRUE(d.act);
  EXPECT_FALSE(d.use_command) << "holding: the finger's own behaviour, not the stale command";
  EXPECT_FALSE(d.safe) << "a loss of commands is not a fault of the finger";
  EXPECT_EQ(d.hold_scale, 1.0);
  EXPECT_EQ(d.misses_in_row, 3u);
  // The hold lasts hold_time_s, then the held force ramps down over release_time_s.
  clock.AdvanceSeconds(1.9);
  f.OnJoints(Joints(13));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kHold);
  EXPECT_FALSE(d.phase_changed);
  clock.AdvanceSeconds(0.6);  // 2.5 s after the loss: halfway through the release
  f.OnJoints(Joints(14));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kRelease);
  EXPECT_TRUE(d.phase_changed);
  EXPECT_NEAR(d.hold_scale, 0.5, 1e-9);
  clock.AdvanceSeconds(5.0);
  f.OnJoints(Joints(15));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kRelease);
  EXPECT_EQ(d.hold_scale, 0.0) << "released: no held force left, the finger stays where it is";
  // Commands return.
  f.OnCommand(Command(16), clock.Now());
  f.OnJoints(Joints(16));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kCommanded);
  EXPECT_TRUE(d.phase_changed);
  EXPECT_TRUE(d.use_command);
  // A second loss starts a new hold of the full time.
  for (int i = 0; i < 3; ++i) f.OnCommandDeadlineMissed();
  f.OnJoints(Joints(18));
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kHold);
  EXPECT_EQ(d.hold_scale, 1.0);
}

TEST(FingerPolicy, RealtimeCommandsAreLostWhenNoneComeEvenWithoutJointStates) {
  // Cut off from the coordinator and the world alike (the link down, both killed): no deadline
  // event is relied upon, no joint state comes, and the finger still knows it has lost them.
  FakeClock clock;
  FingerSupervisor f({.safe_after = 3,
                      .lockstep = false,
                      .command_timeout_s = 0.06,
                      .hold_time_s = 1.0,
                      .release_time_s = 0.5});
  f.OnJoints(Joints(1));
  f.OnCommand(Command(1), clock.Now());
  EXPECT_EQ(f.Decide(clock.Now()).phase, FingerPhase::kCommanded);
  clock.AdvanceSeconds(0.05);
  EXPECT_EQ(f.Decide(clock.Now()).phase, FingerPhase::kCommanded);
  clock.AdvanceSeconds(0.02);
  auto d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kHold);
  EXPECT_FALSE(d.act) << "no joint state to act on";
  clock.AdvanceSeconds(1.25);
  d = f.Decide(clock.Now());
  EXPECT_EQ(d.phase, FingerPhase::kRelease);
  EXPECT_NEAR(d.hold_scale, 0.5, 1e-9);
}

TEST(FingerPolicy, RealtimeMissedDeadlinesAreALossEvenWhenThePlantStalls) {
  FingerSupervisor f({.safe_after = 3, .lockstep = false});
  f.OnJoints(Joints(10));
  f.OnCommand(Command(10));
  f.Decide();
  for (int i = 0; i < 3; ++i) f.OnCommandDeadlineMissed();
  f.OnJoints(Joints(10));
  EXPECT_EQ(f.Decide().phase, FingerPhase::kHold);
}

TEST(FingerPolicy, ALockstepStallOfTheWholeSetIsNotALoss) {
  FingerSupervisor f({.safe_after = 3, .lockstep = true});
  f.OnJoints(Joints(10));
  f.OnCommand(Command(10));
  f.Decide();
  for (int i = 0; i < 50; ++i) f.OnCommandDeadlineMissed();
  f.OnJoints(Joints(11));  // the world stalled too: it is only one step further
  EXPECT_EQ(f.Decide().phase, FingerPhase::kCommanded);
}

TEST(FingerPolicy, APlantFaultSendsTheFingerSafeUntilItClears) {
  FingerSupervisor f({.safe_after = 3, .lockstep = false});
  f.OnJoints(Joints(1));
  f.OnCommand(Command(1));
  EXPECT_FALSE(f.Decide().safe);
  f.OnPlantHealth(false, "servo 2: overheating");
  f.OnJoints(Joints(2));
  f.OnCommand(Command(2));
  auto d = f.Decide();
  EXPECT_TRUE(d.safe);
  EXPECT_FALSE(d.use_command);
  EXPECT_EQ(f.plant_why(), "servo 2: overheating");
  f.OnPlantHealth(true, "");
  f.OnJoints(Joints(3));
  f.OnCommand(Command(3));
  d = f.Decide();
  EXPECT_FALSE(d.safe);
  EXPECT_TRUE(d.use_command);
}

TEST(FingerPolicy, LockstepActsOnlyOnTheJointStateOfTheCommandsStep) {
  FingerSupervisor f({.safe_after = 3, .lockstep = true});
  f.OnJoints(Joints(4));
  auto d = f.Decide();
  EXPECT_TRUE(d.sense);
  EXPECT_FALSE(d.act);
  f.OnCommand(Command(3));  // a late command of the previous step
  d = f.Decide();
  EXPECT_FALSE(d.act);
  f.OnCommand(Command(4));
  d = f.Decide();
  EXPECT_FALSE(d.sense) << "no new joint state";
  EXPECT_TRUE(d.act);
  EXPECT_EQ(d.joints.step, 4u);
}

TEST(FingerPolicy, ARepeatedStepIsAnsweredFromTheCache) {
  // The world resends step 6; the finger must answer exactly what it answered before, even though
  // its controller's state (warm start, mode) moved on.
  StepCache<msg::FingerActuation> cache;
  int computed = 0;
  auto answer = [&](std::uint64_t step) {
    if (!cache.Holds(step)) {
      msg::FingerActuation a;
      a.step = step;
      a.torque = {0.01 * ++computed, 0.0};
      cache.Put(a);
    }
    return cache.value();
  };
  const auto first = answer(6);
  const auto again = answer(6);
  EXPECT_EQ(computed, 1);
  EXPECT_EQ(first.torque, again.torque);
  EXPECT_NE(answer(7).torque, first.torque);
  EXPECT_EQ(computed, 2);
}

TEST(FingerPolicy, AFingerNoLongerCommandedAnnouncesItselfAgainUntilItIsTakenBack) {
  FakeClock clock;
  FingerSupervisor f({.safe_after = 3, .lockstep = false});
  f.OnAnnounced(clock.Now());
  clock.AdvanceSeconds(0.1);
  f.OnCommand(Command(0), clock.Now());
  for (int i = 0; i < 10; ++i) {  // commanded every period: never again
    clock.AdvanceSeconds(0.1);
    f.OnCommand(Command(static_cast<std::uint64_t>(i)), clock.Now());
    EXPECT_FALSE(f.ShouldReannounce(clock.Now()));
  }
  // Paused past its lease: the hand removed it and commands it no more.
  clock.AdvanceSeconds(0.29);
  EXPECT_FALSE(f.ShouldReannounce(clock.Now()));
  clock.AdvanceSeconds(0.02);
  ASSERT_TRUE(f.ShouldReannounce(clock.Now()));
  f.OnAnnounced(clock.Now());
  clock.AdvanceSeconds(0.4);
  EXPECT_FALSE(f.ShouldReannounce(clock.Now())) << "at most once per period";
  clock.AdvanceSeconds(0.1);
  ASSERT_TRUE(f.ShouldReannounce(clock.Now()));
  f.OnAnnounced(clock.Now());
  // Taken back: commands flow again.
  clock.AdvanceSeconds(0.05);
  f.OnCommand(Command(50), clock.Now());
  clock.AdvanceSeconds(0.6);
  f.OnCommand(Command(51), clock.Now());
  EXPECT_FALSE(f.ShouldReannounce(clock.Now()));
}

TEST(FingerPolicy, TheLeaveReleasesBeforeItAnnouncesAndDisposesLast) {
  const auto seq = FingerSupervisor::LeaveSequence();
  using A = FingerSupervisor::LeaveAction;
  auto at = [&](A a) { return std::find(seq.begin(), seq.end(), a) - seq.begin(); };
  ASSERT_EQ(seq.size(), 6u);
  EXPECT_LT(at(A::kZeroTorque), at(A::kAnnounceLeaving));
  EXPECT_LT(at(A::kAnnounceLeaving), at(A::kDeactivatePlant));
  EXPECT_LT(at(A::kDeactivatePlant), at(A::kDisposeState));
  EXPECT_EQ(seq.back(), A::kDisposeDescriptor);
}

}  // namespace
}  // namespace palm::core
