// A node takes a per-finger sample only from its finger's partition (core::CheckOrigin through
// Runtime::Reader), on the in-memory transport: what is refused is counted, what is not is taken.
// And the warning of a node that talks unsecured beyond this host.

#include <gtest/gtest.h>

#include "palm/node/runtime.h"

namespace palm::node {
namespace {

NodeOptions InMemory(const char* name) {
  NodeOptions o;
  o.name = name;
  o.backend = transport::Backend::kInMemory;
  o.clock = Clock::kLockstep;
  return o;
}

TEST(Origin, APerFingerSampleIsTakenOnlyFromItsFingersPartition) {
  auto bus = transport::MakeInMemoryBus();
  Runtime hand(InMemory("palm_coordinator"), 0.005, [] { return false; }, bus);
  Runtime finger1(InMemory("palm_finger_1"), 0.005, [] { return false; }, bus);
  std::vector<std::uint32_t> taken;  // under hand.mutex()
  auto reader = hand.Reader(topic::kFingerState,
                            {.on_sample = [&](const msg::FingerState& s) { taken.push_back(s.finger_id); }});
  auto writer = finger1.Writer(topic::kFingerState, /*deadline=*/true, /*finger=*/1);
  ASSERT_GT(reader->matched(), 0);
  // Finger 1's writer (partition palm_finger_1): its own state, then finger 2's and a phantom 7's.
  ASSERT_TRUE(writer->Write({.finger_id = 1, .step = 1, .incarnation = 5}));
  ASSERT_TRUE(writer->Write({.finger_id = 2, .step = 1, .incarnation = 5}));
  ASSERT_TRUE(writer->Write({.finger_id = 7, .step = 1, .incarnation = 5}));
  std::lock_guard lock(hand.mutex());
  EXPECT_EQ(taken, std::vector<std::uint32_t>{1});
  EXPECT_EQ(hand.counters().refused_origin.load(), 2u);
  EXPECT_EQ(hand.counters().rejected.load(), 2u);
}

TEST(Origin, AnUnsecuredNodeBeyondThisHostSaysItsNetworkIsTrusted) {
  NodeOptions o;
  o.backend = transport::Backend::kCyclone;
  o.network = "loopback";
  EXPECT_EQ(TrustWarning(o), "");
  o.network = "shm";
  EXPECT_EQ(TrustWarning(o), "");
  for (const char* network : {"default", "udp"}) {
    o.network = network;
    const std::string w = TrustWarning(o);
    EXPECT_NE(w.find("DDS-Security is off"), std::string::npos) << w;
    EXPECT_NE(w.find("--security DIR"), std::string::npos) << w;
  }
  o.security_dir = "pki";
  EXPECT_EQ(TrustWarning(o), "");
}

}  // namespace
}  // namespace palm::node
