// A finger host on the in-memory transport, in one process (no DDS): each of its fingers is a
// participant of its own, fingers join and leave the running host without the others
// restarting, and each writes its own report.

#include "palm/nodes/finger_host.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "palm/hand/scenario.h"
#include "palm/transport/topics.h"
#include "palm/transport/transport.h"
#include "support/json.h"
#include "support/process.h"

namespace palm {
namespace {

using namespace std::chrono_literals;
using ::palm::testing::Json;
using ::palm::testing::WaitUntil;

const std::string kConfig = std::string(PALM_SOURCE_DIR) + "/deploy/scenarios/hold_4f.yaml";

// What the rest of the hand sees of the host: descriptors (with their incarnations and
// disposals), finger states (LEAVING ones too) and the participants' names.
class Peer {
 public:
  explicit Peer(std::shared_ptr<transport::InMemoryBus> bus) {
    transport::ParticipantOptions po;
    po.backend = transport::Backend::kInMemory;
    po.bus = std::move(bus);
    po.name = "test";
    p_ = transport::Participant::Create(po);
    descriptors_ = p_->CreateReader<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile,
        {.on_data =
             [this](const msg::FingerDescriptor& d, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               incarnations_[d.finger_id].insert(d.incarnation);
             },
         .on_instance_end =
             [this](const msg::FingerDescriptor& key, transport::InstanceEnd) {
               std::lock_guard lock(mutex_);
               ++disposed_[key.finger_id];
             }},
        {.partition = topics::kEveryFingerPartition});
    states_ = p_->CreateReader<msg::FingerState>(
        topics::kFingerState, topics::kMonitorProfile,
        {.on_data =
             [this](const msg::FingerState& s, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               if (s.mode == msg::FingerMode::kLeaving) ++leaving_[s.finger_id];
               answered_[s.finger_id] = std::max(answered_[s.finger_id], s.step);
             }},
        {.partition = topics::kEveryFingerPartition});
  }
  /// Writes a joint state of `step` to finger `id` (its partition), once its plant reads them.
  void Joints(std::uint32_t id, std::uint64_t step) {
    auto& w = joints_[id];
    if (!w) {
      w = p_->CreateWriter<msg::JointState>(topics::kJointState, topics::kCycleReliable, {},
                                            {.partition = topics::FingerPartition(id)});
    }
    ASSERT_TRUE(WaitUntil([&] { return w->matched() >= 1; }, 10s)) << "finger " << id << "'s plant";
    msg::JointState js;
    js.finger_id = id;
    js.step = step;
    js.position = {0.6, 2.4};
    js.endpoint = {0.05, 0.1};
    ASSERT_TRUE(w->Write(js));
  }
  std::set<std::uint64_t> incarnations(std::uint32_t id) {
    std::lock_guard lock(mutex_);
    return incarnations_[id];
  }
  int disposed(std::uint32_t id) {
    std::lock_guard lock(mutex_);
    return disposed_[id];
  }
  int leaving(std::uint32_t id) {
    std::lock_guard lock(mutex_);
    return leaving_[id];
  }
  std::uint64_t answered(std::uint32_t id) {
    std::lock_guard lock(mutex_);
    return answered_[id];
  }
  /// True once finger `id` answered a joint state of `step` written now.
  bool Answers(std::uint32_t id, std::uint64_t step) {
    Joints(id, step);
    return WaitUntil([&] { return answered(id) >= step; }, 10s);
  }

 private:
  std::unique_ptr<transport::Participant> p_;
  std::mutex mutex_;
  std::map<std::uint32_t, std::set<std::uint64_t>> incarnations_;
  std::map<std::uint32_t, int> disposed_, leaving_;
  std::map<std::uint32_t, std::uint64_t> answered_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptors_;
  std::unique_ptr<transport::Reader<msg::FingerState>> states_;
  std::map<std::uint32_t, std::unique_ptr<transport::Writer<msg::JointState>>> joints_;
};

class HostUnderTest {
 public:
  explicit HostUnderTest(std::vector<std::uint32_t> first)
      : scenario_(hand::LoadScenario(kConfig)),
        bus_(transport::MakeInMemoryBus()),
        report_(::palm::testing::MakeTempDir("palm_finger_host") + "/finger.json"),
        list_(std::move(first)) {
    peer_ = std::make_unique<Peer>(bus_);
    nodes::FingerHostOptions h;
    h.finger.node.config = kConfig;
    h.finger.node.backend = transport::Backend::kInMemory;
    h.finger.node.clock = node::Clock::kLockstep;
    h.finger.node.report = report_;
    h.name = "finger_host_test";
    h.keep_running = true;
    host_ = std::make_unique<nodes::FingerHost>(
        h, scenario_,
        [this] {
          std::lock_guard lock(mutex_);
          if (bad_list_) throw std::invalid_argument("host.yaml: fingers: a bad list");
          return list_;
        },
        nodes::SimulatedPlants, [this] { return reload_.exchange(false); },
        [this] { return stop_.load(); }, bus_);
    thread_ = std::thread([this] { rc_ = host_->Run(); });
  }
  ~HostUnderTest() { End(); }
  Peer& peer() { return *peer_; }
  /// Gives the host a new list and asks it to re-read it; waits until it runs `expect`.
  bool Reload(std::vector<std::uint32_t> list, bool bad = false) {
    std::vector<std::uint32_t> expect = bad ? host_->running() : list;
    {
      std::lock_guard lock(mutex_);
      if (bad) {
        bad_list_ = true;
      } else {
        list_ = std::move(list);
        bad_list_ = false;
      }
    }
    reload_ = true;
    return WaitUntil([&] { return !reload_ && host_->running() == expect; }, 10s);
  }
  std::vector<std::uint32_t> running() const { return host_->running(); }
  int End() {
    if (host_) {
      stop_ = true;
      thread_.join();
      host_.reset();
    }
    return rc_;
  }
  Json Report(std::uint32_t id) const { return Json::ReadFile(report_ + "." + std::to_string(id)); }

 private:
  hand::Scenario scenario_;
  std::shared_ptr<transport::InMemoryBus> bus_;
  std::string report_;
  std::unique_ptr<Peer> peer_;
  std::mutex mutex_;
  std::vector<std::uint32_t> list_;
  bool bad_list_ = false;
  std::atomic<bool> reload_{false}, stop_{false};
  std::unique_ptr<nodes::FingerHost> host_;
  std::thread thread_;
  int rc_ = -1;
};

TEST(FingerHost, EachFingerIsAParticipantOfItsOwnWithItsOwnIncarnation) {
  HostUnderTest host({0, 1, 2});
  ASSERT_TRUE(WaitUntil(
      [&] {
        return host.running() == std::vector<std::uint32_t>{0, 1, 2};
      },
      10s));
  for (std::uint32_t id : {0u, 1u, 2u}) {
    ASSERT_TRUE(WaitUntil([&] { return !host.peer().incarnations(id).empty(); }, 10s)) << id;
    ASSERT_TRUE(host.peer().Answers(id, 1)) << "finger " << id << " answers its own joint states";
  }
  std::set<std::uint64_t> all;
  for (std::uint32_t id : {0u, 1u, 2u}) {
    ASSERT_EQ(host.peer().incarnations(id).size(), 1u) << id;
    all.insert(*host.peer().incarnations(id).begin());
  }
  EXPECT_EQ(all.size(), 3u) << "two fingers of the host share an incarnation";
  EXPECT_EQ(host.End(), 0);
  for (std::uint32_t id : {0u, 1u, 2u}) {
    const Json r = host.Report(id);
    EXPECT_EQ(r["node"].AsString(), "palm_finger_" + std::to_string(id));
    EXPECT_GE(r["cycles"].AsCount(), 1u) << id;
    EXPECT_EQ(host.peer().leaving(id), 1) << "finger " << id << " left as a finger process does";
    EXPECT_EQ(host.peer().disposed(id), 1) << id;
  }
}

TEST(FingerHost, FingersJoinAndLeaveARunningHostAndTheOthersRunOn) {
  HostUnderTest host({0, 1});
  for (std::uint32_t id : {0u, 1u}) ASSERT_TRUE(host.peer().Answers(id, 1)) << id;
  const auto incarnation0 = host.peer().incarnations(0);

  ASSERT_TRUE(host.Reload({0, 1, 2})) << "finger 2 joins";
  ASSERT_TRUE(host.peer().Answers(2, 1));
  ASSERT_TRUE(host.Reload({0, 2})) << "finger 1 leaves";
  ASSERT_TRUE(WaitUntil([&] { return host.peer().disposed(1) == 1; }, 10s));
  EXPECT_EQ(host.peer().leaving(1), 1) << "finger 1 said it was leaving";
  ASSERT_TRUE(host.Reload({}, /*bad=*/true)) << "a bad list changes nothing";
  EXPECT_EQ(host.running(), (std::vector<std::uint32_t>{0, 2}));

  for (std::uint32_t id : {0u, 2u}) ASSERT_TRUE(host.peer().Answers(id, 2)) << id;
  EXPECT_EQ(host.peer().incarnations(0), incarnation0) << "finger 0 was restarted";
  EXPECT_EQ(host.peer().disposed(0), 0);
  EXPECT_EQ(host.peer().leaving(0), 0);

  ASSERT_TRUE(host.Reload({0, 1, 2})) << "finger 1 joins again";
  ASSERT_TRUE(host.peer().Answers(1, 3));
  EXPECT_EQ(host.peer().incarnations(1).size(), 2u) << "finger 1 came back as a new incarnation";
  EXPECT_EQ(host.End(), 0);
  EXPECT_EQ(host.Report(0)["rejected_total"].AsCount(), 0u);
}

TEST(FingerHost, AFingerListFileIsCheckedKeyByKey) {
  const std::string dir = ::palm::testing::MakeTempDir("palm_finger_list");
  auto write = [&](const std::string& text) {
    const std::string path = dir + "/host.yaml";
    std::ofstream(path) << text;
    return path;
  };
  EXPECT_EQ(nodes::LoadFingerList(write("fingers: [3, 0, 7]\n")),
            (std::vector<std::uint32_t>{3, 0, 7}));
  EXPECT_TRUE(nodes::LoadFingerList(write("fingers: []\n")).empty());
  auto error = [&](const std::string& text) {
    try {
      nodes::LoadFingerList(write(text));
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_NE(error("fingers: [1, 1]\n").find("fingers: finger 1 is listed twice"),
            std::string::npos);
  EXPECT_NE(error("fingers: [70000]\n").find("not in 0..65535"), std::string::npos);
  EXPECT_NE(error("fingers: [a]\n").find("fingers: expected finger ids"), std::string::npos);
  EXPECT_NE(error("fingers: 3\n").find("expected a list"), std::string::npos);
  EXPECT_NE(error("fingers: [1]\nplant: x\n").find("plant"), std::string::npos);
  EXPECT_NE(error("{\n").find("not YAML"), std::string::npos);
  EXPECT_EQ(nodes::ParseFingerIds("--id", "0,1,2,3"), (std::vector<std::uint32_t>{0, 1, 2, 3}));
  EXPECT_THROW(nodes::ParseFingerIds("--id", "0,1,1"), std::invalid_argument);
  EXPECT_THROW(nodes::ParseFingerIds("--id", "0,,1"), std::invalid_argument);
  EXPECT_THROW(nodes::ParseFingerIds("--id", "-1"), std::invalid_argument);
}

}  // namespace
}  // namespace palm
