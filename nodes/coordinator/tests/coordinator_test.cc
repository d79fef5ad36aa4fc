#include "palm/coordinator/coordinator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace palm::coordinator {
namespace {

constexpr double kR = 0.03;

FingerInput Touching(int id, double theta, const Workspace* ws, double mass = 0.0) {
  FingerInput f;
  f.id = id;
  f.contact_normal = {std::cos(theta), std::sin(theta)};
  f.contact_point = kR * f.contact_normal;
  f.position = f.contact_point;
  f.in_contact = true;
  f.workspace = ws;
  f.mass = mass;
  return f;
}

TEST(CoordinatorTest, ChangingFingerSetsKeepTheWrench) {
  // Workspaces centred on the contacts: the field does not break contact.
  std::vector<CircleWorkspace> ws;
  for (int i = 0; i < 4; ++i) {
    const double th = i * M_PI / 2;
    ws.emplace_back(Eigen::Vector2d(kR * std::cos(th), kR * std::sin(th)), 0.05);
  }
  Coordinator coordinator;
  std::vector<FingerCommand> out(kMaxFingers);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  std::vector<FingerInput> fingers = {Touching(10, 0.0, &ws[0]), Touching(20, M_PI, &ws[2]),
                                      Touching(30, -M_PI / 2, &ws[3])};
  for (int step = 0; step < 3; ++step) {
    in.fingers = fingers;
    ASSERT_EQ(coordinator.Step(in, out), CoordinatorStatus::kOk) << step;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < fingers.size(); ++i) {
      EXPECT_EQ(out[i].id, fingers[i].id);
      EXPECT_EQ(out[i].mode, FingerMode::kContact);
      sum += out[i].force;
    }
    EXPECT_LT((sum - in.wrench.head<2>()).norm(), 0.01);
    EXPECT_EQ(coordinator.diagnostics().contacts, static_cast<int>(fingers.size()));
    // Next step: one finger leaves, a new one (free, approaching) joins, order changes.
    if (step == 0) fingers = {Touching(30, -M_PI / 2, &ws[3]), Touching(10, 0.0, &ws[0])};
    if (step == 1) fingers.push_back(Touching(40, M_PI / 2, &ws[1]));
  }
  // A free finger approaches (pulled toward the object), with gravity compensation.
  FingerInput free;
  free.id = 99;
  free.position = {0.0, -0.07};
  free.workspace = &ws[3];
  free.mass = 0.1;
  fingers = {Touching(10, 0.0, &ws[0]), Touching(20, M_PI, &ws[2]), free};
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_EQ(out[2].mode, FingerMode::kApproach);
  EXPECT_GT(out[2].field_force.y(), 0.0);
  EXPECT_NEAR(out[2].force.y() - out[2].field_force.y(), 0.1 * 9.81, 1e-12);
}

TEST(CoordinatorTest, BreaksNearTheWorkspaceEdgeAndRedistributes) {
  CircleWorkspace centred(Eigen::Vector2d(kR, 0.0), 0.05);
  CircleWorkspace opposite(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  // This finger's workspace centre is 4.5 cm away: near its edge, the field pushes it off.
  CircleWorkspace far(Eigen::Vector2d(0.0, kR + 0.045), 0.05);
  Coordinator coordinator;
  std::vector<FingerCommand> out(kMaxFingers);
  std::vector<FingerInput> fingers = {Touching(1, 0.0, &centred), Touching(2, M_PI, &opposite),
                                      Touching(3, -M_PI / 2, &bottom), Touching(4, M_PI / 2, &far)};
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_EQ(out[3].mode, FingerMode::kBreak);
  EXPECT_GT(out[3].force.dot(fingers[3].contact_normal), 0.0);  // moving off the surface
  EXPECT_EQ(coordinator.diagnostics().qp_solves, 2);
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(out[i].mode, FingerMode::kContact);
    sum += out[i].contact_force;
  }
  EXPECT_LT((sum - in.wrench.head<2>()).norm(), 0.01);
  // Break hold: still touching next step, but kept out of the QP.
  coordinator.Step(in, out);
  EXPECT_EQ(out[3].mode, FingerMode::kBreak);
  EXPECT_EQ(coordinator.diagnostics().qp_solves, 1);
}

TEST(CoordinatorTest, ReturnToWorkspaceAndInvalidFingers) {
  CircleWorkspace ws(Eigen::Vector2d::Zero(), 0.05);
  Coordinator coordinator;
  std::vector<FingerCommand> out(4);
  FingerInput outside;
  outside.id = 5;
  outside.position = {0.1, 0.0};
  outside.workspace = &ws;
  FingerInput broken;
  broken.id = 6;
  broken.position = {NAN, 0.0};
  broken.workspace = &ws;
  const std::vector<FingerInput> fingers = {outside, broken};
  CoordinatorInput in;
  in.object_pose = {0.0, 0.1, 0.0};
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_EQ(out[0].mode, FingerMode::kReturnToWorkspace);
  EXPECT_LT(out[0].force.x(), 0.0);
  EXPECT_EQ(out[1].mode, FingerMode::kInvalid);
  EXPECT_EQ(out[1].force, Eigen::Vector2d::Zero());
  EXPECT_EQ(coordinator.diagnostics().invalid_fingers, 1);
  std::vector<FingerCommand> small(1);
  EXPECT_EQ(coordinator.Step(in, small), CoordinatorStatus::kInvalidInput);
}

TEST(CoordinatorTest, UsesTheShapeForContactTargets) {
  const auto disc = sim::ObjectShape::FromRadii({0.0, 2.0, 4.0}, {kR, kR, kR});
  CircleWorkspace ws(Eigen::Vector2d(0.0, 0.1), 0.05);
  Coordinator coordinator(CoordinatorSettings{}, &disc);
  FingerInput f;
  f.id = 1;
  f.position = {0.03, 0.09};
  f.workspace = &ws;
  const std::vector<FingerInput> fingers = {f};
  std::vector<FingerCommand> out(1);
  CoordinatorInput in;
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_NEAR(std::remainder(out[0].target_theta - M_PI / 2, 2 * M_PI), 0.0, 1e-3);
  EXPECT_EQ(out[0].mode, FingerMode::kApproach);
  EXPECT_LT(out[0].field_force.y(), 0.0);  // toward the top of the object, below the finger
}

}  // namespace
}  // namespace palm::coordinator
