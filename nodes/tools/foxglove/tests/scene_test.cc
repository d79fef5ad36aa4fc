#include "palm/foxglove/scene.h"

#include <gtest/gtest.h>

#include "palm/hand/descriptor.h"
#include "palm/hand/scenario.h"

namespace palm::foxglove {
namespace {

std::size_t Count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto at = s.find(what); at != std::string::npos; at = s.find(what, at + 1)) ++n;
  return n;
}

TEST(HandScene, DrawsTheObjectFingersWorkspacesAndContactForces) {
  hand::Scenario scenario;  // defaults: a 5 cm disc
  HandScene scene(scenario.world.object.shape);
  hand::FingerSpec spec;
  spec.id = 2;
  spec.base_position = {0.0, -0.12};
  const msg::FingerDescriptor d = hand::MakeDescriptor(spec);
  ASSERT_TRUE(scene.OnDescriptor(d));
  msg::ObjectState o;
  o.step = 42;
  o.x = 0.01;
  o.y = -0.002;
  o.theta = 0.5;
  scene.OnObject(o);
  msg::JointState j;
  j.finger_id = 2;
  j.step = 42;
  j.position = {1.2, 0.3};
  j.endpoint = {0.03, -0.05};
  j.in_contact = true;
  j.contact_force = {0.0, 2.0};
  scene.OnJoints(j);
  const std::string s = scene.Update(1'500'000'000);
  EXPECT_NE(s.find(R"("id":"object")"), std::string::npos);
  EXPECT_NE(s.find(R"("id":"finger/2")"), std::string::npos);
  EXPECT_NE(s.find(R"({"key":"step","value":"42"})"), std::string::npos);
  EXPECT_NE(s.find(R"({"key":"x","value":"0.01")"), std::string::npos);
  EXPECT_NE(s.find(R"("timestamp":{"sec":1,"nsec":500000000})"), std::string::npos);
  // The contact force: an arrow of 2 cm pointing +y (yaw pi/2) from the endpoint.
  EXPECT_NE(s.find(R"("shaft_length":0.02)"), std::string::npos);
  EXPECT_EQ(Count(s, "\"shaft_length\""), 1u);
  // Object outline and workspace (loops), linkage and its effector link (strips).
  EXPECT_EQ(Count(s, "{\"type\":1"), 2u);
  EXPECT_EQ(Count(s, "{\"type\":0"), 2u);

  // No state yet: no mode. A state's mode in the finger's metadata (FingerMode's number).
  EXPECT_EQ(Count(s, R"("key":"mode")"), 0u);
  msg::FingerState st;
  st.finger_id = 2;
  st.mode = msg::FingerMode::kHold;
  scene.OnState(st);
  EXPECT_NE(scene.Update(0).find(R"({"key":"mode","value":"7"})"), std::string::npos);

  // Out of contact: no arrow. Gone: deleted once.
  j.in_contact = false;
  scene.OnJoints(j);
  EXPECT_EQ(Count(scene.Update(0), "\"shaft_length\""), 0u);
  scene.OnFingerGone(2);
  const std::string gone = scene.Update(0);
  EXPECT_NE(gone.find(R"("deletions":[{"timestamp":{"sec":0,"nsec":0},"type":0,"id":"finger/2"}])"),
            std::string::npos);
  EXPECT_EQ(gone.find(R"("id":"finger/2","lifetime")"), std::string::npos);
  EXPECT_EQ(Count(scene.Update(0), "finger/2"), 0u);
}

TEST(HandScene, AnInvalidDescriptorIsRefusedNotFatal) {
  hand::Scenario scenario;
  HandScene scene(scenario.world.object.shape);
  hand::FingerSpec spec;
  msg::FingerDescriptor d = hand::MakeDescriptor(spec);
  d.link_lengths = {-1, 0, 0, 0, 0};
  EXPECT_FALSE(scene.OnDescriptor(d));
  msg::JointState j;
  j.finger_id = d.finger_id;
  scene.OnJoints(j);
  const std::string s = scene.Update(0);
  EXPECT_NE(s.find("\"id\":\"finger/0\""), std::string::npos);  // drawn from its states
}

}  // namespace
}  // namespace palm::foxglove
