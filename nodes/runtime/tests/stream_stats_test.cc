// A node's input streams in its diagnostics (NodeDiagnostics.stream_*): StreamStats' windows,
// quantiles, deadline misses and its bounded table; then a node runtime on the in-memory transport
// whose published diagnostics carry each stream's rate and latency, read by another participant.

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <thread>

#include "palm/runtime/runtime.h"
#include "palm/transport/topics.h"

namespace palm::node {
namespace {

// The entry of (topic, finger) in d, or -1.
int EntryOf(const msg::NodeDiagnostics& d, const std::string& topic, std::int32_t finger) {
  for (std::uint32_t i = 0; i < d.streams; ++i) {
    if (topics::StreamTopicName(d.stream_topic[i]) == topic && d.stream_finger[i] == finger) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

TEST(StreamStats, ReportsEachStreamsRateLatencyAndMissesPerWindow) {
  StreamStats s;
  for (int k = 1; k <= 100; ++k) s.OnSample(topics::kFingerState, 2, 1e-3 * k);  // 1..100 ms
  for (int k = 0; k < 10; ++k) s.OnSample(topics::kObjectState, -1, 0.004);
  s.OnSample(topics::kObjectState, -1, std::nan(""));  // no stamp: counted, no latency
  s.OnDeadlineMissed(topics::kFingerState, 2, 3);
  msg::NodeDiagnostics d;
  s.Report(0.5, &d);
  ASSERT_EQ(d.streams, 2u);
  const int state = EntryOf(d, topics::kFingerState, 2);
  const int object = EntryOf(d, topics::kObjectState, -1);
  ASSERT_GE(state, 0);
  ASSERT_GE(object, 0);
  EXPECT_EQ(d.stream_samples[state], 100u);
  EXPECT_DOUBLE_EQ(d.stream_rate_hz[state], 200.0);
  EXPECT_NEAR(d.stream_latency_p50_s[state], 0.050, 1e-12);  // nearest rank: the 50th of 100
  EXPECT_NEAR(d.stream_latency_p99_s[state], 0.099, 1e-12);
  EXPECT_NEAR(d.stream_latency_max_s[state], 0.100, 1e-12);
  EXPECT_EQ(d.stream_deadline_missed[state], 3u);
  EXPECT_EQ(d.stream_samples[object], 11u);
  EXPECT_DOUBLE_EQ(d.stream_rate_hz[object], 22.0);
  EXPECT_DOUBLE_EQ(d.stream_latency_max_s[object], 0.004);
  EXPECT_EQ(d.stream_finger[object], -1);
  EXPECT_EQ(d.stream_samples[2], 0u);  // unused entries are zero

  // The next window starts empty; the misses count on from the start.
  s.OnSample(topics::kFingerState, 2, 0.002);
  s.Report(1.0, &d);
  ASSERT_EQ(d.streams, 2u);
  EXPECT_EQ(d.stream_samples[EntryOf(d, topics::kFingerState, 2)], 1u);
  EXPECT_DOUBLE_EQ(d.stream_latency_max_s[EntryOf(d, topics::kFingerState, 2)], 0.002);
  EXPECT_EQ(d.stream_deadline_missed[EntryOf(d, topics::kFingerState, 2)], 3u);
  EXPECT_EQ(d.stream_samples[EntryOf(d, topics::kObjectState, -1)], 0u);
  EXPECT_DOUBLE_EQ(d.stream_latency_max_s[EntryOf(d, topics::kObjectState, -1)], 0.0);
}

TEST(StreamStats, KeepsTheNewestLatenciesAndTheWindowsMaximum) {
  StreamStats s;
  s.OnSample(topics::kJointState, 0, 0.5);  // the maximum, then pushed out of the ring
  for (std::size_t k = 0; k < StreamStats::kLatencies; ++k)
    s.OnSample(topics::kJointState, 0, 0.001);
  msg::NodeDiagnostics d;
  s.Report(1.0, &d);
  EXPECT_EQ(d.stream_samples[0], StreamStats::kLatencies + 1);
  EXPECT_DOUBLE_EQ(d.stream_latency_p99_s[0], 0.001);
  EXPECT_DOUBLE_EQ(d.stream_latency_max_s[0], 0.5);
}

TEST(StreamStats, ASilentStreamMakesRoomAndAFullTableListsTheFirstHeard) {
  StreamStats s;
  for (std::int32_t f = 0; f < static_cast<std::int32_t>(msg::kMaxStreams) + 4; ++f) {
    s.OnSample(topics::kFingerActuation, f, 0.001);
  }
  msg::NodeDiagnostics d;
  s.Report(1.0, &d);
  ASSERT_EQ(d.streams, msg::kMaxStreams);
  EXPECT_EQ(EntryOf(d, topics::kFingerActuation, static_cast<std::int32_t>(msg::kMaxStreams)), -1);
  // Every stream but finger 0's goes silent: after kSilentReports reports only it is left.
  for (int r = 1; r < StreamStats::kSilentReports; ++r) {
    s.OnSample(topics::kFingerActuation, 0, 0.001);
    s.Report(1.0, &d);
    ASSERT_EQ(d.streams, msg::kMaxStreams) << "report " << r;
  }
  s.OnSample(topics::kFingerActuation, 0, 0.001);
  s.Report(1.0, &d);
  ASSERT_EQ(d.streams, 1u);
  EXPECT_EQ(EntryOf(d, topics::kFingerActuation, 0), 0);
  // Room again: a new stream is listed.
  s.OnSample(topics::kFingerActuation, 40, 0.001);
  s.Report(1.0, &d);
  EXPECT_EQ(d.streams, 2u);
  EXPECT_GE(EntryOf(d, topics::kFingerActuation, 40), 0);
}

NodeOptions InMemory(const char* name) {
  NodeOptions o;
  o.name = name;
  o.backend = transport::Backend::kInMemory;
  o.clock = Clock::kLockstep;
  return o;
}

TEST(StreamStats, ANodesDiagnosticsCarryItsStreamsRateAndLatency) {
  auto bus = transport::MakeInMemoryBus();
  Runtime node(
      InMemory("palm_streams_reader"), 0.005, [] { return false; }, bus);
  Runtime sender(
      InMemory("palm_streams_writer"), 0.005, [] { return false; }, bus);
  auto watcher = transport::Participant::Create(
      {.backend = transport::Backend::kInMemory, .name = "palm_streams_watcher", .bus = bus});
  std::mutex mutex;
  std::optional<msg::NodeDiagnostics> report;
  auto reports = watcher->CreateReader<msg::NodeDiagnostics>(
      topics::kDiagnostics, topics::kDiagnosticsProfile,
      {.on_data = [&](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
        std::lock_guard lock(mutex);
        if (d.node == "palm_streams_reader") report = d;
      }});
  auto states = node.Reader(topic::kFingerState, {.on_sample = [](const msg::FingerState&) {}});
  auto objects = node.Reader(topic::kObjectState, {.on_sample = [](const msg::ObjectState&) {}});
  PerFingerWriters<msg::FingerState> state_writers(sender, topic::kFingerState);
  auto object_writer = sender.Writer(topic::kObjectState);

  // Finger 0's states stamped 20 ms before they are written, finger 2's now; 30 object states.
  for (int k = 0; k < 30; ++k) {
    for (std::uint32_t id : {0u, 2u}) {
      msg::FingerState s;
      s.finger_id = id;
      s.step = static_cast<std::uint64_t>(k);
      s.stamp_ns = NowNs() - (id == 0 ? 20'000'000 : 0);
      ASSERT_TRUE(state_writers.Write(s));
    }
    msg::ObjectState o;
    o.step = static_cast<std::uint64_t>(k);
    o.stamp_ns = NowNs();
    ASSERT_TRUE(object_writer->Write(o));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(100));  // the window: at least 0.1 s
  node.Report(30);
  std::lock_guard lock(mutex);
  ASSERT_TRUE(report.has_value());
  const msg::NodeDiagnostics& d = *report;
  ASSERT_EQ(d.streams, 3u);
  const int f0 = EntryOf(d, topics::kFingerState, 0), f2 = EntryOf(d, topics::kFingerState, 2),
            o = EntryOf(d, topics::kObjectState, -1);
  ASSERT_GE(f0, 0);
  ASSERT_GE(f2, 0);
  ASSERT_GE(o, 0);
  for (int e : {f0, f2, o}) {
    EXPECT_EQ(d.stream_samples[e], 30u) << topics::StreamTopicName(d.stream_topic[e]);
    EXPECT_GT(d.stream_rate_hz[e], 0.0);
    EXPECT_LE(d.stream_rate_hz[e], 30.0 / 0.1);
    EXPECT_LE(d.stream_latency_p50_s[e], d.stream_latency_p99_s[e]);
    EXPECT_LE(d.stream_latency_p99_s[e], d.stream_latency_max_s[e]);
  }
  EXPECT_GE(d.stream_latency_p50_s[f0], 0.020);  // its stamp 20 ms early
  EXPECT_LT(d.stream_latency_p50_s[f0], 1.0);
  EXPECT_GE(d.stream_latency_p50_s[f2], 0.0);
  EXPECT_LT(d.stream_latency_p50_s[f2], d.stream_latency_p50_s[f0]);
}

}  // namespace
}  // namespace palm::node
