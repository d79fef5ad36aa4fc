#include "palm/monitor/book.h"

#include <gtest/gtest.h>

namespace palm::monitor {
namespace {

constexpr char kCommand[] = "palm/finger/command";
constexpr char kState[] = "palm/finger/state";
constexpr char kDescriptor[] = "palm/finger/descriptor";
constexpr std::int64_t kMs = 1000000;

class BookTest : public ::testing::Test {
 protected:
  std::int64_t now_ = 1'700'000'000'000'000'000;
  Book book_{BookOptions{.gone_after_s = 1.0, .drop_after_s = 5.0, .clock_tolerance_s = 0.002},
             [this] { return now_; }};

  // `n` samples of `topic` for `finger` over one second, each received `latency_ms` after its
  // publish stamp.
  void Second(const char* topic, std::uint32_t finger, int n, double latency_ms,
              std::optional<std::uint32_t> replica = std::nullopt) {
    for (int k = 0; k < n; ++k) {
      now_ += 1000 * kMs / n;
      book_.OnSample(topic, finger, static_cast<std::uint64_t>(k),
                     now_ - static_cast<std::int64_t>(latency_ms * kMs), replica);
    }
  }
  static const StreamView* Find(const View& v, const std::string& topic, std::uint32_t finger) {
    for (const auto& s : v.streams) {
      if (s.topic == topic && s.finger == finger) return &s;
    }
    return nullptr;
  }
  static const FingerView* FindFinger(const View& v, std::uint32_t id) {
    for (const auto& f : v.fingers) {
      if (f.id == id) return &f;
    }
    return nullptr;
  }
};

TEST_F(BookTest, RateLatencyAndAgePerFingerAndStream) {
  book_.Snapshot();  // the window starts here
  book_.OnDescriptor(kDescriptor, 0, "hostA", "sim", 0, now_ - 1 * kMs);
  Second(kState, 0, 200, 1.5);
  now_ -= 1000 * kMs;  // finger 1's second is the same second, and late
  Second(kState, 1, 100, 12.0);
  now_ += 250 * kMs;
  const View v = book_.Snapshot();
  EXPECT_NEAR(v.window_s, 1.25, 1e-9);
  const StreamView* s0 = Find(v, kState, 0);
  const StreamView* s1 = Find(v, kState, 1);
  ASSERT_NE(s0, nullptr);
  ASSERT_NE(s1, nullptr);
  EXPECT_NEAR(s0->rate_hz, 200 / 1.25, 1e-9);
  EXPECT_NEAR(s1->rate_hz, 100 / 1.25, 1e-9);
  EXPECT_NEAR(s0->latency.p50_s, 0.0015, 1e-9);
  EXPECT_NEAR(s1->latency.p99_s, 0.012, 1e-9);
  EXPECT_EQ(s1->latency.samples, 100u);
  ASSERT_TRUE(s0->age_s.has_value());
  EXPECT_NEAR(*s0->age_s, 0.25, 1e-9);
  EXPECT_EQ(s0->sender, "palm_finger_0");
  EXPECT_FALSE(s0->gone);
  EXPECT_FALSE(s0->clock_ahead);
  EXPECT_EQ(book_.Total(kState), 300u);
  const FingerView* f0 = FindFinger(v, 0);
  ASSERT_NE(f0, nullptr);
  EXPECT_EQ(f0->host, "hostA");
  EXPECT_EQ(f0->streams.size(), 2u);                        // descriptor and state
  EXPECT_EQ(Find(v, kDescriptor, 0)->latency.samples, 0u);  // latched: no latency
  // The next window counts afresh.
  now_ += 1000 * kMs;
  const View next = book_.Snapshot();
  EXPECT_EQ(Find(next, kState, 0)->rate_hz, 0.0);
  EXPECT_EQ(Find(next, kState, 0)->latency.samples, 0u);
  EXPECT_EQ(Find(next, kState, 0)->samples, 200u);
}

TEST_F(BookTest, ADescriptorIsLatchedNoLatencyNeverSilent) {
  book_.OnDescriptor(kDescriptor, 4, "hostD", "sim", 0, now_ - 60'000 * kMs);  // written long ago
  Second(kState, 4, 10, 1.0);
  View v = book_.Snapshot();
  EXPECT_EQ(Find(v, kDescriptor, 4)->latency.samples, 0u);
  EXPECT_FALSE(Find(v, kDescriptor, 4)->clock_ahead);
  now_ += 500 * kMs;
  Second(kState, 4, 10, 1.0);
  Second(kState, 4, 10, 1.0);  // 2.5 s after the descriptor: its stream is not silent
  v = book_.Snapshot();
  EXPECT_FALSE(Find(v, kDescriptor, 4)->gone);
  EXPECT_FALSE(FindFinger(v, 4)->gone);
  book_.OnDescriptor(kDescriptor, 4, "hostD", "sim", 1, now_ + 10 * kMs);  // stamped ahead
  EXPECT_TRUE(FindFinger(book_.Snapshot(), 4)->clock_ahead);
}

TEST_F(BookTest, AFingerSilentIsGoneLosesItsOwnerAndIsDropped) {
  Second(kCommand, 2, 50, 1.0, 7u);
  Second(kState, 2, 50, 1.0);
  View v = book_.Snapshot();
  ASSERT_NE(FindFinger(v, 2), nullptr);
  EXPECT_FALSE(FindFinger(v, 2)->gone);
  ASSERT_TRUE(FindFinger(v, 2)->owner.has_value());
  EXPECT_EQ(*FindFinger(v, 2)->owner, 7u);
  now_ += 900 * kMs;  // within gone_after
  EXPECT_FALSE(FindFinger(book_.Snapshot(), 2)->gone);
  now_ += 200 * kMs;
  v = book_.Snapshot();
  ASSERT_NE(FindFinger(v, 2), nullptr);
  EXPECT_TRUE(FindFinger(v, 2)->gone);
  EXPECT_EQ(FindFinger(v, 2)->gone_reason, "silent");
  EXPECT_FALSE(FindFinger(v, 2)->owner.has_value());
  EXPECT_TRUE(Find(v, kCommand, 2)->gone);
  EXPECT_FALSE(Find(v, kCommand, 2)->owner.has_value());
  now_ += 5100 * kMs;  // beyond drop_after
  v = book_.Snapshot();
  EXPECT_EQ(FindFinger(v, 2), nullptr);
  EXPECT_EQ(Find(v, kCommand, 2), nullptr);
  // It comes back when it speaks again.
  Second(kState, 2, 10, 1.0);
  v = book_.Snapshot();
  ASSERT_NE(FindFinger(v, 2), nullptr);
  EXPECT_FALSE(FindFinger(v, 2)->gone);
}

TEST_F(BookTest, ADisposedDescriptorMarksTheFingerGoneAtOnceUntilItsNextDescriptor) {
  book_.OnDescriptor(kDescriptor, 1, "hostB", "sim", 0, now_);
  Second(kCommand, 1, 20, 1.0, 3u);
  book_.OnFingerEnd(kDescriptor, 1, End::kDisposed, /*descriptor=*/true);
  Second(kCommand, 1, 2, 1.0, 3u);  // in flight after the leave
  View v = book_.Snapshot();
  ASSERT_NE(FindFinger(v, 1), nullptr);
  EXPECT_TRUE(FindFinger(v, 1)->gone);
  EXPECT_EQ(FindFinger(v, 1)->gone_reason, "disposed");
  EXPECT_FALSE(FindFinger(v, 1)->owner.has_value());
  book_.OnDescriptor(kDescriptor, 1, "hostB", "sim", 0, now_);
  v = book_.Snapshot();
  EXPECT_FALSE(FindFinger(v, 1)->gone);
  book_.OnFingerEnd(kDescriptor, 1, End::kLeaseLost, true);
  EXPECT_EQ(FindFinger(book_.Snapshot(), 1)->gone_reason, "lease lost");
}

TEST_F(BookTest, StampsAheadOfReceiptFlagTheSendersClock) {
  book_.OnDescriptor(kDescriptor, 3, "hostC", "sim", 0, now_);
  Second(kState, 3, 10, 1.0);
  View v = book_.Snapshot();
  EXPECT_FALSE(Find(v, kState, 3)->clock_ahead);
  EXPECT_FALSE(FindFinger(v, 3)->clock_ahead);
  Second(kState, 3, 10, 1.0);
  Second(kState, 3, 1, -5.0);  // stamped 5 ms after its receipt
  v = book_.Snapshot();
  EXPECT_TRUE(Find(v, kState, 3)->clock_ahead);
  EXPECT_NEAR(Find(v, kState, 3)->ahead_s, 0.005, 1e-9);
  EXPECT_TRUE(FindFinger(v, 3)->clock_ahead);
  // Within the tolerance: not flagged. The coordinator's stream does not flag the finger's host.
  Second(kState, 3, 10, -1.0);
  Second(kCommand, 3, 10, -9.0);
  v = book_.Snapshot();
  EXPECT_FALSE(Find(v, kState, 3)->clock_ahead);
  EXPECT_TRUE(Find(v, kCommand, 3)->clock_ahead);
  EXPECT_EQ(Find(v, kCommand, 3)->sender, "palm_coordinator");
  EXPECT_FALSE(FindFinger(v, 3)->clock_ahead);
  // A node's diagnostics stamped ahead flag it.
  book_.OnNode("palm_planner", {}, now_ + 4 * kMs);
  v = book_.Snapshot();
  ASSERT_EQ(v.nodes.size(), 1u);
  EXPECT_TRUE(v.nodes[0].clock_ahead);
  EXPECT_NEAR(v.nodes[0].latency_s, -0.004, 1e-9);
}

TEST_F(BookTest, DeadlineMissesPerFingerAndOwnerChanges) {
  Second(kCommand, 0, 5, 1.0, 1u);
  Second(kCommand, 0, 5, 1.0, 2u);
  book_.OnDeadlineMissed(kCommand, 0u, 3);
  book_.OnDeadlineMissed(kCommand, 0u, 1);
  book_.OnDeadlineMissed(kState, std::nullopt, 2);  // the vendor did not name the instance
  book_.SetDeadlineWatched(kCommand, true);
  View v = book_.Snapshot();
  EXPECT_TRUE(Find(v, kCommand, 0)->deadline_watched);
  book_.SetDeadlineWatched(kCommand, false);  // its reader made again without one
  v = book_.Snapshot();
  EXPECT_FALSE(Find(v, kCommand, 0)->deadline_watched);
  EXPECT_EQ(Find(v, kCommand, 0)->deadline_missed, 4u);
  EXPECT_EQ(*Find(v, kCommand, 0)->owner, 2u);
  EXPECT_EQ(Find(v, kCommand, 0)->owner_changes, 1u);
  bool unnamed = false;
  for (const auto& s : v.streams)
    unnamed |= s.topic == kState && !s.finger && s.deadline_missed == 2;
  EXPECT_TRUE(unnamed);
}

TEST_F(BookTest, NodesGoneByLeaseOrSilenceAndDropped) {
  NodeHealth h;
  h.cycles = 10;
  h.loop_p99_s = 0.005;
  book_.OnNode("palm_world", h, now_ - kMs);
  book_.OnNode("palm_finger_0", h, now_ - kMs);
  book_.OnNodeEnd("palm_finger_0", End::kLeaseLost);
  View v = book_.Snapshot();
  ASSERT_EQ(v.nodes.size(), 2u);
  EXPECT_STREQ(v.nodes[1].loop_measures, "period");  // palm_world's loop waits for its tick
  EXPECT_STREQ(v.nodes[0].loop_measures, "compute");
  EXPECT_TRUE(v.nodes[0].gone);
  EXPECT_EQ(v.nodes[0].gone_reason, "lease lost");
  EXPECT_FALSE(v.nodes[1].gone);
  now_ += 1500 * kMs;
  v = book_.Snapshot();
  EXPECT_TRUE(v.nodes[1].gone);
  EXPECT_EQ(v.nodes[1].gone_reason, "silent");
  now_ += 6000 * kMs;
  EXPECT_TRUE(book_.Snapshot().nodes.empty());
}

TEST_F(BookTest, EachStreamAtTheNodesThatReadItAndInFastDdsStatistics) {
  Second(kState, 2, 100, 1.0);
  NodeHealth h;
  h.streams = {{.topic = kState,
                .finger = 2u,
                .samples = 200,
                .rate_hz = 199.5,
                .p50_s = 0.0004,
                .p99_s = 0.0009,
                .max_s = 0.002,
                .deadline_missed = 3},
               {.topic = "palm/object/state", .samples = 200, .rate_hz = 200.0}};
  book_.OnNode("palm_coordinator", h, now_ - kMs);
  book_.OnStatisticsLatency(kState, 2u, "palm_coordinator", 0.0003);
  book_.OnStatisticsLatency(kState, 2u, "palm_coordinator", 0.0005);
  book_.OnStatisticsLatency(kState, 7u, "palm_coordinator", 0.0005);  // a stream not read: skipped
  View v = book_.Snapshot();
  const StreamView* s = Find(v, kState, 2);
  ASSERT_NE(s, nullptr);
  ASSERT_EQ(s->receivers.size(), 1u);
  EXPECT_EQ(s->receivers[0].node, "palm_coordinator");
  EXPECT_DOUBLE_EQ(s->receivers[0].stream.rate_hz, 199.5);
  EXPECT_DOUBLE_EQ(s->receivers[0].stream.p99_s, 0.0009);
  EXPECT_EQ(s->receivers[0].stream.deadline_missed, 3u);
  ASSERT_EQ(s->statistics.size(), 1u);
  EXPECT_EQ(s->statistics[0].reader, "palm_coordinator");
  EXPECT_EQ(s->statistics[0].samples, 2u);
  EXPECT_NEAR(s->statistics[0].mean_s, 0.0004, 1e-12);
  EXPECT_DOUBLE_EQ(s->statistics[0].max_s, 0.0005);
  EXPECT_EQ(v.statistics_samples, 3u);
  const std::string json = ToJson(v, "fastdds", 7);
  EXPECT_NE(json.find("\"receivers\":[{\"node\":\"palm_coordinator\",\"samples\":200"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"fastdds_statistics\":[{\"reader\":\"palm_coordinator\",\"samples\":2"),
            std::string::npos)
      << json;
  const std::string text = ToText(v, "fastdds", 7);
  EXPECT_NE(text.find("at palm_coordinator"), std::string::npos) << text;
  EXPECT_NE(text.find("fastdds palm_coordinator"), std::string::npos) << text;
  // The next window has no statistics of its own; the node's report stands until it is gone.
  Second(kState, 2, 100, 1.0);
  book_.OnNode("palm_coordinator", h, now_ - kMs);
  v = book_.Snapshot();
  s = Find(v, kState, 2);
  ASSERT_NE(s, nullptr);
  EXPECT_TRUE(s->statistics.empty());
  EXPECT_EQ(s->receivers.size(), 1u);
  now_ += 1500 * kMs;  // the coordinator silent past gone_after: its reports no longer count
  book_.OnSample(kState, 2u, 0, now_);
  v = book_.Snapshot();
  EXPECT_TRUE(Find(v, kState, 2)->receivers.empty());
}

TEST_F(BookTest, JsonAndTextCarryTheView) {
  book_.OnDescriptor(kDescriptor, 0, "host\"q", "sim", 0, now_);
  Second(kCommand, 0, 10, 2.0, 4u);
  const View v = book_.Snapshot();
  const std::string json = ToJson(v, "cyclone", 7);
  EXPECT_EQ(json.front(), '{');
  EXPECT_EQ(json.back(), '}');
  EXPECT_NE(json.find("\"host\":\"host\\\"q\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"fingers\":[{\"id\":0"), std::string::npos) << json;
  EXPECT_NE(json.find("\"owner\":4"), std::string::npos) << json;
  EXPECT_NE(json.find("\"p50_ms\":2"), std::string::npos) << json;
  EXPECT_EQ(json.find('\n'), std::string::npos);
  const std::string text = ToText(v, "cyclone", 7);
  EXPECT_NE(text.find("owners (replica = ownership strength):  command 0: 4"), std::string::npos)
      << text;
  EXPECT_NE(text.find("finger 0 on host\"q sim"), std::string::npos) << text;
}

// Fingers of one finger host: each shows the host process that runs it, in the view, the JSON and
// the text; a finger process names itself.
TEST_F(BookTest, EachFingerShowsTheProcessThatRunsIt) {
  book_.OnDescriptor(kDescriptor, 2, "rig-b", "sim", 0, now_, "palm_fingers_2_3");
  book_.OnDescriptor(kDescriptor, 3, "rig-b", "sim", 0, now_, "palm_fingers_2_3");
  book_.OnDescriptor(kDescriptor, 0, "rig-a", "sim", 0, now_, "palm_finger_0");
  const View v = book_.Snapshot();
  ASSERT_NE(FindFinger(v, 2), nullptr);
  EXPECT_EQ(FindFinger(v, 2)->process, "palm_fingers_2_3");
  EXPECT_EQ(FindFinger(v, 3)->process, "palm_fingers_2_3");
  EXPECT_EQ(FindFinger(v, 0)->process, "palm_finger_0");
  const std::string json = ToJson(v, "cyclone", 7);
  EXPECT_NE(json.find("{\"id\":2,\"host\":\"rig-b\",\"process\":\"palm_fingers_2_3\""),
            std::string::npos)
      << json;
  const std::string text = ToText(v, "cyclone", 7);
  EXPECT_NE(text.find("finger 3 on rig-b in palm_fingers_2_3 sim"), std::string::npos) << text;
}

}  // namespace
}  // namespace palm::monitor
