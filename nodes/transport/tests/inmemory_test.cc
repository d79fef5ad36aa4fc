#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "palm/transport/transport.h"

namespace palm::transport {
namespace {

ParticipantOptions Options(std::shared_ptr<InMemoryBus> bus) {
  ParticipantOptions o;
  o.backend = Backend::kInMemory;
  o.qos_file = std::string(PALM_TEST_DEPLOY_DIR) + "/dds/palm_qos.xml";
  o.bus = std::move(bus);
  return o;
}

TEST(InMemory, DeliversSamplesAndMatches) {
  auto bus = MakeInMemoryBus();
  auto a = Participant::Create(Options(bus));
  auto b = Participant::Create(Options(bus));
  std::vector<msg::ObjectState> got;
  int reader_matched = 0;
  auto reader = b->CreateReader<msg::ObjectState>(
      "palm/object/state", "palm.cycle.reliable",
      {.on_data = [&](const msg::ObjectState& s, const SampleInfo&) { got.push_back(s); },
       .on_matched = [&](const MatchStatus& m) { reader_matched = m.current; }});
  auto writer = a->CreateWriter<msg::ObjectState>("palm/object/state", "palm.cycle.reliable");
  EXPECT_EQ(writer->matched(), 1);
  EXPECT_EQ(reader_matched, 1);
  msg::ObjectState s;
  s.step = 3;
  s.theta = 0.25;
  ASSERT_TRUE(writer->Write(s));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_EQ(got[0], s);
}

TEST(InMemory, TransientLocalReplaysEachInstanceToLateReaders) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  auto writer = p->CreateWriter<msg::FingerDescriptor>("palm/finger/descriptor", "palm.descriptor");
  for (std::uint32_t id : {1u, 2u, 1u}) {
    msg::FingerDescriptor d;
    d.finger_id = id;
    d.base_x = id * 0.1;
    d.host = "h" + std::to_string(id);
    EXPECT_TRUE(writer->Write(d));
  }
  std::vector<std::uint32_t> ids;
  auto reader = p->CreateReader<msg::FingerDescriptor>(
      "palm/finger/descriptor", "palm.descriptor",
      {.on_data = [&](const msg::FingerDescriptor& d, const SampleInfo&) {
        ids.push_back(d.finger_id);
      }});
  EXPECT_EQ(ids, (std::vector<std::uint32_t>{1, 2}));  // the last sample of each instance
}

TEST(InMemory, DisposeAndWriterLossEndInstances) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  std::vector<std::uint32_t> ended;
  auto reader = p->CreateReader<msg::FingerState>(
      "palm/finger/state", "palm.cycle.reliable",
      {.on_instance_end = [&](const msg::FingerState& key, InstanceEnd) {
        ended.push_back(key.finger_id);
      }});
  auto writer = p->CreateWriter<msg::FingerState>("palm/finger/state", "palm.cycle.reliable");
  msg::FingerState s;
  s.finger_id = 4;
  EXPECT_TRUE(writer->Write(s));
  s.finger_id = 5;
  EXPECT_TRUE(writer->Write(s));
  msg::FingerState key;
  key.finger_id = 4;
  EXPECT_TRUE(writer->Dispose(key));
  EXPECT_EQ(ended, (std::vector<std::uint32_t>{4}));
  writer.reset();
  EXPECT_EQ(ended, (std::vector<std::uint32_t>{4, 5}));
  EXPECT_EQ(reader->matched(), 0);
}

TEST(InMemory, IncompatibleDeadlineIsReportedAndNothingFlows) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  std::string reader_policy, writer_policy;
  int samples = 0;
  auto reader = p->CreateReader<msg::JointState>(
      "palm/finger/joint_state", "palm.cycle.reliable",
      {.on_data = [&](const msg::JointState&, const SampleInfo&) { ++samples; },
       .on_incompatible_qos = [&](const IncompatibleQos& q) { reader_policy = q.last_policy; }});
  auto writer = p->CreateWriter<msg::JointState>(
      "palm/finger/joint_state", "palm.test.no_deadline",
      {.on_incompatible_qos = [&](const IncompatibleQos& q) { writer_policy = q.last_policy; }});
  EXPECT_TRUE(writer->Write(msg::JointState{}));
  EXPECT_EQ(reader_policy, "DEADLINE");
  EXPECT_EQ(writer_policy, "DEADLINE");
  EXPECT_EQ(samples, 0);
}

TEST(InMemory, ListenerExceptionsAreKeptNotPropagated) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  auto reader = p->CreateReader<msg::WrenchCommand>(
      "palm/object/wrench", "palm.cycle.reliable",
      {.on_data = [](const msg::WrenchCommand&, const SampleInfo&) {
        throw std::runtime_error("bad sample");
      }});
  auto writer = p->CreateWriter<msg::WrenchCommand>("palm/object/wrench", "palm.cycle.reliable");
  EXPECT_TRUE(writer->Write(msg::WrenchCommand{}));
  EXPECT_TRUE(writer->Write(msg::WrenchCommand{}));
  EXPECT_EQ(p->listener_errors(), 2u);
  EXPECT_THROW(p->RethrowListenerError(), std::runtime_error);
  EXPECT_NO_THROW(p->RethrowListenerError());  // kept once
}

// EXCLUSIVE ownership: per instance, only the strongest live writer's samples; when it goes, the
// next one's, and the instance stays alive while a writer of it is left.
TEST(InMemory, ExclusiveOwnershipDeliversTheStrongestLiveWritersSamples) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> got;  // (finger, replica)
  std::vector<std::uint32_t> ended;
  auto reader = p->CreateReader<msg::FingerCommand>(
      "palm/finger/command", "palm.cycle.reliable.exclusive",
      {.on_data = [&](const msg::FingerCommand& c,
                      const SampleInfo&) { got.emplace_back(c.finger_id, c.replica); },
       .on_instance_end = [&](const msg::FingerCommand& key,
                              InstanceEnd) { ended.push_back(key.finger_id); }});
  auto weak = p->CreateWriter<msg::FingerCommand>(
      "palm/finger/command", "palm.cycle.reliable.exclusive", {}, {.ownership_strength = 10});
  auto strong = p->CreateWriter<msg::FingerCommand>(
      "palm/finger/command", "palm.cycle.reliable.exclusive", {}, {.ownership_strength = 20});
  EXPECT_EQ(weak->ownership_strength(), 10);
  EXPECT_EQ(strong->ownership_strength(), 20);
  auto write = [](auto& w, std::uint32_t finger) {
    EXPECT_TRUE(w->Write(
        {.finger_id = finger, .replica = static_cast<std::uint32_t>(w->ownership_strength())}));
  };
  write(weak, 0);    // no owner yet: 10 owns finger 0
  write(strong, 0);  // stronger: 20 takes finger 0
  write(weak, 0);    // dropped
  write(weak, 1);    // finger 1 has no other writer: 10's
  write(strong, 0);
  using P = std::pair<std::uint32_t, std::uint32_t>;
  EXPECT_EQ(got, (std::vector<P>{{0, 10}, {0, 20}, {1, 10}, {0, 20}}));
  EXPECT_TRUE(ended.empty());
  got.clear();
  strong.reset();  // the owner goes: finger 0 stays alive (10 writes it) and 10's samples come
  EXPECT_TRUE(ended.empty());
  write(weak, 0);
  EXPECT_EQ(got, (std::vector<P>{{0, 10}}));
  weak.reset();  // the last writer: the instances end
  EXPECT_EQ(ended, (std::vector<std::uint32_t>{0, 1}));
}

TEST(InMemory, AStrongerWriterThatMissedTheDeadlineLosesOwnership) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  std::vector<std::uint32_t> got;
  auto reader = p->CreateReader<msg::WrenchCommand>(
      "palm/object/wrench", "palm.cycle.reliable.exclusive",
      {.on_data = [&](const msg::WrenchCommand& w,
                      const SampleInfo&) { got.push_back(w.replica); }},
      {.deadline_s = 0.02});
  auto weak =
      p->CreateWriter<msg::WrenchCommand>("palm/object/wrench", "palm.cycle.reliable.exclusive", {},
                                          {.deadline_s = 0.02, .ownership_strength = 10});
  auto strong =
      p->CreateWriter<msg::WrenchCommand>("palm/object/wrench", "palm.cycle.reliable.exclusive", {},
                                          {.deadline_s = 0.02, .ownership_strength = 20});
  EXPECT_TRUE(strong->Write({.replica = 20}));
  EXPECT_TRUE(weak->Write({.replica = 10}));                   // dropped: 20 owns and is on time
  std::this_thread::sleep_for(std::chrono::milliseconds(40));  // 20 misses the 20 ms deadline
  EXPECT_TRUE(weak->Write({.replica = 10}));
  EXPECT_TRUE(strong->Write({.replica = 20}));  // back, and stronger: takes the instance again
  EXPECT_EQ(got, (std::vector<std::uint32_t>{20, 10, 20}));
}

TEST(InMemory, SharedAndExclusiveOwnershipDoNotMatch) {
  auto bus = MakeInMemoryBus();
  auto p = Participant::Create(Options(bus));
  std::string policy;
  int samples = 0;
  auto reader = p->CreateReader<msg::WrenchCommand>(
      "palm/object/wrench", "palm.cycle.reliable.exclusive",
      {.on_data = [&](const msg::WrenchCommand&, const SampleInfo&) { ++samples; },
       .on_incompatible_qos = [&](const IncompatibleQos& q) { policy = q.last_policy; }});
  auto writer = p->CreateWriter<msg::WrenchCommand>("palm/object/wrench", "palm.cycle.reliable");
  EXPECT_TRUE(writer->Write(msg::WrenchCommand{}));
  EXPECT_EQ(policy, "OWNERSHIP");
  EXPECT_EQ(samples, 0);
  EXPECT_EQ(writer->matched(), 0);
}

TEST(Backend, NamesRoundTripAndUnknownNamesAreRefused) {
  for (Backend b : {Backend::kFastDds, Backend::kCyclone, Backend::kInMemory}) {
    EXPECT_EQ(ParseBackend(ToString(b)), b);
  }
  EXPECT_THROW(ParseBackend("opensplice"), std::invalid_argument);
  ParticipantOptions o;
  o.domain_id = 999;
  EXPECT_THROW(Participant::Create(o), std::invalid_argument);
}

}  // namespace
}  // namespace palm::transport
