#include "palm/policy/standby_policy.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <vector>

namespace palm::core {
namespace {

constexpr double kPeriod = 0.005;

// Runs `n` healthy cycles of one period each while another replica serves the stream; returns
// how many were written.
int Cycles(StandbyGate& gate, FakeClock& clock, int n) {
  int written = 0;
  for (int i = 0; i < n; ++i) {
    clock.AdvanceSeconds(kPeriod);
    gate.OnOtherReplica(clock.Now());
    gate.OnWake(clock.Now());
    const TimePoint inputs = clock.Now();
    clock.AdvanceSeconds(0.001);  // the computation
    written += gate.OnCycle(inputs, clock.Now()).write ? 1 : 0;
  }
  return written;
}

TEST(StandbyGate, AStartingReplicaWritesOnlyAfterItsWarmUp) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 5, .min_warm_s = 0.0, .stall_s = 0.05});
  EXPECT_FALSE(gate.warm());
  EXPECT_EQ(Cycles(gate, clock, 4), 0);
  clock.AdvanceSeconds(kPeriod);
  gate.OnWake(clock.Now());
  const auto d = gate.OnCycle(clock.Now(), clock.Now());
  EXPECT_TRUE(d.write);
  EXPECT_TRUE(d.became_warm);
  EXPECT_EQ(Cycles(gate, clock, 10), 10);
  EXPECT_EQ(gate.stalls(), 0u);
}

TEST(StandbyGate, AFrozenLoopWarmsUpAgainBeforeItWrites) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 3, .min_warm_s = 0.0, .stall_s = 0.05});
  EXPECT_EQ(Cycles(gate, clock, 10), 8);
  clock.AdvanceSeconds(2.0);                           // SIGSTOP ... SIGCONT
  EXPECT_NEAR(gate.OnWake(clock.Now()), 2.001, 1e-9);  // since the last wake-up
  EXPECT_FALSE(gate.warm());
  EXPECT_EQ(gate.stalls(), 1u);
  // The first cycles after the stall compute (the replica stays warm-able) but write nothing.
  EXPECT_EQ(Cycles(gate, clock, 2), 0);
  EXPECT_EQ(Cycles(gate, clock, 5), 5);
}

TEST(StandbyGate, QuietInputsAreNotAStall) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 1, .min_warm_s = 0.0, .stall_s = 0.05});
  EXPECT_EQ(Cycles(gate, clock, 3), 3);
  // No input for a second, but the loop wakes up every max_idle_wait_s: still warm.
  for (int i = 0; i < 40; ++i) {
    clock.AdvanceSeconds(gate.max_idle_wait_s());
    EXPECT_EQ(gate.OnWake(clock.Now()), 0.0);
  }
  EXPECT_TRUE(gate.warm());
  EXPECT_EQ(Cycles(gate, clock, 1), 1);
}

TEST(StandbyGate, ACycleThatStalledIsNotWrittenAndMakesTheReplicaCold) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 2, .min_warm_s = 0.0, .stall_s = 0.05});
  EXPECT_EQ(Cycles(gate, clock, 4), 3);
  const TimePoint inputs = clock.Now();
  clock.AdvanceSeconds(0.3);  // frozen inside the cycle: its outputs come from old inputs
  const auto d = gate.OnCycle(inputs, clock.Now());
  EXPECT_FALSE(d.write);
  EXPECT_TRUE(d.stalled);
  EXPECT_FALSE(gate.warm());
  EXPECT_EQ(Cycles(gate, clock, 3), 2);
}

// A burst of inputs queued while the process was frozen is computed in a few ms: the warm-up
// also lasts min_warm_s, so the first output written comes from inputs that arrived after it.
TEST(StandbyGate, AWarmUpLastsAtLeastItsMinimumTimeWhateverTheBurstOfInputs) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 5, .min_warm_s = 0.025, .stall_s = 0.05});
  int written = 0;
  for (int i = 0; i < 20; ++i) {  // 20 cycles 0.2 ms apart
    clock.AdvanceSeconds(0.0002);
    gate.OnOtherReplica(clock.Now());
    gate.OnWake(clock.Now());
    written += gate.OnCycle(clock.Now(), clock.Now()).write ? 1 : 0;
  }
  EXPECT_EQ(written, 0);
  EXPECT_EQ(Cycles(gate, clock, 5), 2);  // cycles 6 ms apart: from 25 ms after the first on
}

// One host stall froze every replica: nobody serves the stream, so a cold replica writes once it
// has listened for listen_s instead of waiting out its warm-up.
TEST(StandbyGate, AColdReplicaThatHearsNoOtherWritesAfterListening) {
  FakeClock clock;
  StandbyGate gate({.warm_cycles = 5, .min_warm_s = 0.025, .stall_s = 0.05, .listen_s = 0.01});
  EXPECT_EQ(Cycles(gate, clock, 10), 5);  // warm after 5 cycles and 25 ms
  gate.OnOtherReplica(clock.Now());       // (its own samples do not count; another's did)
  clock.AdvanceSeconds(0.2);              // every replica frozen
  EXPECT_GT(gate.OnWake(clock.Now()), 0.0);
  std::vector<bool> written;
  for (int i = 0; i < 4; ++i) {  // nobody else's samples come
    clock.AdvanceSeconds(kPeriod);
    gate.OnWake(clock.Now());
    const auto d = gate.OnCycle(clock.Now(), clock.Now());
    written.push_back(d.write);
    EXPECT_EQ(d.write, d.alone);
  }
  // Cycles at 0, 5, 10, 15 ms of the cold period: written from 10 ms on.
  EXPECT_EQ(written, (std::vector<bool>{false, false, true, true}));
}

TEST(StandbyGate, RefusesSettingsThatMeanNothing) {
  EXPECT_THROW(StandbyGate({.warm_cycles = 0, .stall_s = 0.05}), std::invalid_argument);
  EXPECT_THROW(StandbyGate({.warm_cycles = 1, .stall_s = 0.0}), std::invalid_argument);
  EXPECT_THROW(StandbyGate({.warm_cycles = 1, .min_warm_s = -1.0, .stall_s = 0.05}),
               std::invalid_argument);
}

}  // namespace
}  // namespace palm::core
