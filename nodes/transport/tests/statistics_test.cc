// ParticipantOptions::statistics on a Fast DDS participant: another participant (plain Fast DDS, on
// palm's loopback profile, in a domain of this test) discovers its _fastdds_statistics_* writers,
// as Fast DDS Monitor does; without it, none. DDS traffic on 127.0.0.1 only.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <mutex>
#include <set>
#include <string>
#include <thread>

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

}  // namespace
}  // namespace palm::transport
