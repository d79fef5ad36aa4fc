// The runtime's listener skeleton wakes the node's loop only when a sample completes what the loop
// waits for: on the in-memory transport (listeners run on the writer's thread), the loop thread's
// own evaluations of its predicate are counted while samples that complete nothing arrive.

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "palm/runtime/runtime.h"

namespace palm::node {
namespace {

NodeOptions InMemory(const char* name) {
  NodeOptions o;
  o.name = name;
  o.backend = transport::Backend::kInMemory;
  o.clock = Clock::kLockstep;
  return o;
}

TEST(RuntimeWake, ASampleThatCompletesNothingDoesNotWakeTheLoop) {
  auto bus = transport::MakeInMemoryBus();
  Runtime reader_rt(
      InMemory("palm_wake_reader"), 0.005, [] { return false; }, bus);
  Runtime writer_rt(
      InMemory("palm_wake_writer"), 0.005, [] { return false; }, bus);
  int received = 0;  // under reader_rt.mutex()
  auto reader = reader_rt.Reader(topic::kObjectState,
                                 {.on_sample = [&](const msg::ObjectState&) { ++received; }});
  auto writer = writer_rt.Writer(topic::kObjectState);
  ASSERT_GT(reader->matched(), 0);

  constexpr int kIdle = 20;  // samples that leave the predicate false
  std::atomic<int> loop_evaluations{0};
  std::atomic<bool> waiting{false};
  bool done = false;
  std::thread loop([&] {
    const auto me = std::this_thread::get_id();
    std::unique_lock lock(reader_rt.mutex());
    waiting = true;
    done = reader_rt.WaitFor(lock, 30.0, [&] {
      if (std::this_thread::get_id() == me) ++loop_evaluations;
      return received > kIdle;
    });
  });
  // The loop has registered its wait once it evaluated its predicate under the lock and let go.
  for (int i = 0; i < 3000 && loop_evaluations.load() == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ASSERT_TRUE(waiting.load());
  ASSERT_EQ(loop_evaluations.load(), 1);
  msg::ObjectState s;
  for (int i = 0; i < kIdle; ++i) {
    s.step = static_cast<std::uint64_t>(i + 1);
    ASSERT_TRUE(writer->Write(s));  // delivered synchronously: the listener ran before it returns
    // Time for a woken loop to run (a loop woken on every sample would evaluate its predicate
    // about once per sample here); the assertion below does not depend on it for the runtime
    // that wakes only on completion.
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  const int after_idle = loop_evaluations.load();
  s.step = kIdle + 1;
  ASSERT_TRUE(writer->Write(s));  // completes the predicate: this one wakes the loop
  loop.join();
  EXPECT_TRUE(done);
  // Waking on every sample would have evaluated the predicate on the loop thread kIdle + 2 times;
  // a spurious wake-up of the condition variable may add one.
  EXPECT_LE(after_idle, 2) << "samples that completed nothing woke the loop";
  EXPECT_LE(loop_evaluations.load(), 3);
  EXPECT_EQ(reader_rt.counters().received.load(), static_cast<std::uint64_t>(kIdle + 1));
}

}  // namespace
}  // namespace palm::node
