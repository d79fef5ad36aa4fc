// ParticipantOptions::statistics on a Fast DDS participant: another participant (plain Fast DDS, on
// palm's loopback profile, in a domain of this test) discovers its _fastdds_statistics_* writers,
// as Fast DDS Monitor does; without it, none; and Participant::WatchStatistics reads the
// latencies. DDS traffic on 127.0.0.1 only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "palm/transport/transport.h"

namespace palm::transport {
namespace {

namespace dds = eprosima::fastdds::dds;

class WriterTopics : public dds::DomainParticipantListener {
 public:
  void on_publisher_discovery(dds::DomainParticipant*,
                              eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override {
    std::lock_guard lock(mutex_);
    topics_.insert(info.info.topicName().to_string());
  }
  std::set<std::string> StatisticsTopics() {
    std::lock_guard lock(mutex_);
    std::set<std::string> out;
    for (const auto& t : topics_) {
      if (t.rfind("_fastdds_statistics_", 0) == 0) out.insert(t);
    }
    return out;
  }
  bool Saw(const std::string& topic) {
    std::lock_guard lock(mutex_);
    return topics_.count(topic) != 0;
  }

 private:
  std::mutex mutex_;
  std::set<std::string> topics_;
};

// The statistics topics a participant of `statistics` announces, seen by a plain Fast DDS
// participant until it has seen palm's own writer (bounded: 10 s) and a moment more.
std::set<std::string> Announced(bool statistics, int domain) {
  ParticipantOptions o;
  o.backend = Backend::kFastDds;
  o.domain_id = domain;
  o.name = "palm_statistics_test";
  o.statistics = statistics;
  auto palm = Participant::Create(o);
  auto writer = palm->CreateWriter<msg::ObjectState>("palm/object/state", "palm.cycle.reliable");
  auto* factory = dds::DomainParticipantFactory::get_instance();
  dds::DomainParticipantQos qos;
  EXPECT_EQ(factory->get_participant_qos_from_profile("palm.participant.loopback", qos),
            eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
  WriterTopics seen;
  auto* observer = factory->create_participant(domain, qos, &seen);
  EXPECT_NE(observer, nullptr);
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!seen.Saw("palm/object/state") && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(seen.Saw("palm/object/state"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the rest of the same discovery
  auto topics = seen.StatisticsTopics();
  observer->set_listener(nullptr);
  factory->delete_participant(observer);
  return topics;
}

TEST(FastDdsStatistics, OnTheWritersAreAnnouncedOffNone) {
  const int domain = 150 + static_cast<int>(::getpid() % 70);
  const auto on = Announced(true, domain);
  EXPECT_GE(on.size(), 10u);
  EXPECT_EQ(on.count("_fastdds_statistics_history2history_latency"), 1u);
  EXPECT_EQ(on.count("_fastdds_statistics_network_latency"), 1u);
  EXPECT_EQ(on.count("_fastdds_statistics_publication_throughput"), 1u);
  EXPECT_EQ(on.count("_fastdds_statistics_physical_data"), 1u);
  const auto off = Announced(false, domain + 1);
  EXPECT_TRUE(off.empty()) << *off.begin();
}

// WatchStatistics: a participant reads the history-to-history latencies a reader with statistics
// on reports, each named from its discovery data (the writer's topic, partition and participant,
// the reader's participant). The writer stamps its samples at writing, so each latency is a
// delivery on this host: above 0 and below a second. Other backends watch nothing.
TEST(FastDdsStatistics, AWatcherGetsEachStreamsLatencyNamed) {
  const int domain = 150 + static_cast<int>((::getpid() + 35) % 70);
  auto make = [domain](const char* name, bool statistics) {
    ParticipantOptions o;
    o.backend = Backend::kFastDds;
    o.domain_id = domain;
    o.name = name;
    o.statistics = statistics;
    return Participant::Create(o);
  };
  auto watcher = make("palm_stats_watcher", false);
  std::mutex mutex;
  std::vector<StatisticsLatency> seen;  // under mutex
  ASSERT_TRUE(watcher->WatchStatistics([&](const StatisticsLatency& l) {
    std::lock_guard lock(mutex);
    if (l.topic == "palm/finger/state") seen.push_back(l);
  }));
  auto writer_p = make("palm_stats_writer", false);
  auto reader_p = make("palm_stats_reader", true);
  std::atomic<int> received{0};
  auto reader = reader_p->CreateReader<msg::FingerState>(
      "palm/finger/state", "palm.cycle.reliable",
      {.on_data = [&](const msg::FingerState&, const SampleInfo&) { ++received; }},
      {.partition = "palm_finger_*"});
  auto writer = writer_p->CreateWriter<msg::FingerState>("palm/finger/state", "palm.cycle.reliable",
                                                         {}, {.partition = "palm_finger_2"});
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(15);
  std::size_t named = 0;
  for (std::uint64_t k = 0; named < 20 && std::chrono::steady_clock::now() < end; ++k) {
    msg::FingerState s;
    s.finger_id = 2;
    s.step = k;
    ASSERT_TRUE(writer->Write(s));
    std::this_thread::sleep_for(std::chrono::milliseconds(5));  // a 200 Hz stream
    std::lock_guard lock(mutex);
    named = 0;
    for (const auto& l : seen) named += l.partition == "palm_finger_2" && !l.reader.empty() ? 1 : 0;
  }
  std::lock_guard lock(mutex);
  ASSERT_GE(named, 20u) << seen.size() << " latencies of palm/finger/state, " << received
                        << " samples received";
  for (const auto& l : seen) {
    if (l.reader.empty()) continue;  // a sample before the reader's participant was discovered
    EXPECT_EQ(l.partition, "palm_finger_2");
    EXPECT_EQ(l.writer, "palm_stats_writer");
    EXPECT_EQ(l.reader, "palm_stats_reader");
    EXPECT_GT(l.latency_s, 0.0);
    EXPECT_LT(l.latency_s, 1.0);
  }
  auto other = Participant::Create({.backend = Backend::kInMemory, .bus = MakeInMemoryBus()});
  EXPECT_FALSE(other->WatchStatistics([](const StatisticsLatency&) {}));
}

}  // namespace
}  // namespace palm::transport
