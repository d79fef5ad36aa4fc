#include "palm/coordinator/coordinator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <span>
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

// Settings for the regrasp tests: no push-off (F_s = 0), so the field never wins a break and only
// the gait rules under test break contact.
CoordinatorSettings GaitSettings() {
  CoordinatorSettings s;
  s.field.k_s = 0.0;
  return s;
}

Eigen::Vector2d Sum(std::span<const FingerCommand> out, std::size_t n) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    if (out[i].mode == FingerMode::kContact) sum += out[i].contact_force;
  }
  return sum;
}

TEST(CoordinatorRegraspTest, EdgeBreakOnlyWhenTheOthersCarryTheWrench) {
  // Contacts at the right, left and bottom, mu = 0.1; the side fingers are bounded to 5 N, so
  // together they lift at most 2 * 0.1 * 5 = 1 N of the wrench (0, 9.81, 0).
  CoordinatorSettings settings = GaitSettings();
  settings.qp.friction_coefficient = 0.1;
  settings.edge_margin = 0.01;
  settings.min_holding_contacts = 2;
  CircleWorkspace right(Eigen::Vector2d(kR, 0.0), 0.05);
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  // 4.5 cm from the contact at the bottom or right: 5 mm inside the edge, within the margin.
  CircleWorkspace bottom_edge(Eigen::Vector2d(0.0, -kR - 0.045), 0.05);
  CircleWorkspace right_edge(Eigen::Vector2d(kR + 0.045, 0.0), 0.05);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  std::vector<FingerCommand> out(kMaxFingers);
  {
    // Only the bottom contact can push up: its break is undone and it keeps holding.
    Coordinator coordinator(settings);
    std::vector<FingerInput> fingers = {Touching(1, 0.0, &right), Touching(2, M_PI, &left),
                                        Touching(3, -M_PI / 2, &bottom_edge)};
    fingers[0].max_force = fingers[1].max_force = 5.0;
    in.fingers = fingers;
    EXPECT_EQ(coordinator.Step(in, out), CoordinatorStatus::kOk);
    EXPECT_EQ(out[2].mode, FingerMode::kContact);
    EXPECT_EQ(coordinator.diagnostics().qp_solves, 1);       // no break: the QP once
    EXPECT_GE(coordinator.diagnostics().closure_solves, 1);  // the break tested and refused
    EXPECT_EQ(coordinator.diagnostics().breaks, 0);
    EXPECT_LT((Sum(out, 3) - in.wrench.head<2>()).norm(), 1e-3);
    EXPECT_GT(out[2].contact_force.y(), 9.81 - 1.0 - 1e-3);
  }
  {
    // The right contact at its edge carries nothing needed: it breaks, the others hold.
    Coordinator coordinator(settings);
    const std::vector<FingerInput> fingers = {
        Touching(1, 0.0, &right_edge), Touching(2, M_PI, &left), Touching(3, -M_PI / 2, &bottom)};
    in.fingers = fingers;
    EXPECT_EQ(coordinator.Step(in, out), CoordinatorStatus::kOk);
    EXPECT_EQ(out[0].mode, FingerMode::kBreak);
    EXPECT_EQ(out[1].mode, FingerMode::kContact);
    EXPECT_EQ(out[2].mode, FingerMode::kContact);
    EXPECT_EQ(coordinator.diagnostics().breaks, 1);
    EXPECT_LT((Sum(out, 3) - in.wrench.head<2>()).norm(), 1e-3);
  }
  {
    // With min_holding_contacts = 3 not even the right one may go.
    settings.min_holding_contacts = 3;
    Coordinator coordinator(settings);
    const std::vector<FingerInput> fingers = {
        Touching(1, 0.0, &right_edge), Touching(2, M_PI, &left), Touching(3, -M_PI / 2, &bottom)};
    in.fingers = fingers;
    coordinator.Step(in, out);
    EXPECT_EQ(out[0].mode, FingerMode::kContact);
    EXPECT_EQ(coordinator.diagnostics().qp_solves, 1);
  }
}

TEST(CoordinatorRegraspTest, LiftOffPushesAlongTheOutwardNormal) {
  CoordinatorSettings settings = GaitSettings();
  settings.edge_margin = 0.01;
  settings.lift_off_force = 2.0;
  settings.break_hold_steps = 3;
  CircleWorkspace right(Eigen::Vector2d(kR, 0.0), 0.05);
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  CircleWorkspace top_edge(Eigen::Vector2d(0.0, kR + 0.045), 0.05);
  const double theta = M_PI / 2;
  const double mass = 0.05;
  const std::vector<FingerInput> fingers = {Touching(1, 0.0, &right), Touching(2, M_PI, &left),
                                            Touching(3, -M_PI / 2, &bottom),
                                            Touching(4, theta, &top_edge, mass)};
  Coordinator coordinator(settings);
  std::vector<FingerCommand> out(kMaxFingers);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.fingers = fingers;
  // The step it breaks and the hold steps after, while the world still reports it touching:
  // exactly lift_off_force along the outward normal (0, 1), plus its weight.
  for (int step = 0; step < 3; ++step) {
    coordinator.Step(in, out);
    EXPECT_EQ(out[3].mode, FingerMode::kBreak) << step;
    EXPECT_NEAR(out[3].force.x(), 0.0, 1e-12) << step;
    EXPECT_NEAR(out[3].force.y(), 2.0 + mass * 9.81, 1e-12) << step;
    EXPECT_LT((Sum(out, 4) - in.wrench.head<2>()).norm(), 1e-3) << step;
  }
}

TEST(CoordinatorRegraspTest, TravelLimitBreaksTheFarthestSettledContactFirst) {
  const auto disc = sim::ObjectShape::FromRadii({0.0, 2.0, 4.0}, {kR, kR, kR});
  CoordinatorSettings settings = GaitSettings();
  settings.travel_limit = 0.005;
  settings.min_holding_contacts = 3;
  settings.settle_steps = 5;
  // Contacts at 0, pi/2, pi, -pi/2; the targets (the surface points toward the workspace
  // centres) are 0.3 rad (9 mm) behind for finger 2 and 0.5 rad (15 mm) for finger 3, both past
  // the 5 mm limit; fingers 1 and 4 are on their targets.
  const double contact[4] = {0.0, M_PI / 2, M_PI, -M_PI / 2};
  const double lag[4] = {0.0, 0.3, 0.5, 0.0};
  std::vector<CircleWorkspace> ws;
  for (int i = 0; i < 4; ++i) {
    const double a = contact[i] - lag[i];
    ws.emplace_back(Eigen::Vector2d(2 * kR * std::cos(a), 2 * kR * std::sin(a)), 0.05);
  }
  std::vector<FingerInput> fingers;
  for (int i = 0; i < 4; ++i) fingers.push_back(Touching(i + 1, contact[i], &ws[i]));
  Coordinator coordinator(settings, &disc);
  std::vector<FingerCommand> out(kMaxFingers);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.fingers = fingers;
  // Just touched down: exempt for settle_steps steps.
  for (int step = 0; step < 5; ++step) {
    coordinator.Step(in, out);
    for (int i = 0; i < 4; ++i) EXPECT_EQ(out[i].mode, FingerMode::kContact) << step << " " << i;
  }
  // Settled: only one may break (three must hold), the one farthest past its limit.
  coordinator.Step(in, out);
  EXPECT_EQ(out[0].mode, FingerMode::kContact);
  EXPECT_EQ(out[1].mode, FingerMode::kContact);
  EXPECT_EQ(out[2].mode, FingerMode::kBreak);
  EXPECT_EQ(out[3].mode, FingerMode::kContact);
  EXPECT_LT((Sum(out, 4) - in.wrench.head<2>()).norm(), 1e-3);
}

// A finger without a contact sensor (servos, a board) estimates its contact; an estimate that
// just began may be a finger hovering at the surface, so it lets no other finger go until it has
// lasted estimated_contact_steps. A sensed (simulated) contact counts at once.
TEST(CoordinatorRegraspTest, AnEstimatedContactHoldsTheObjectUpOnlyOnceSettled) {
  CoordinatorSettings settings = GaitSettings();
  settings.edge_margin = 0.01;
  settings.min_holding_contacts = 3;
  settings.settle_steps = 5;
  settings.estimated_contact_steps = 3;
  CircleWorkspace right_edge(Eigen::Vector2d(kR + 0.045, 0.0), 0.05);  // finger 1 at its edge
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  CircleWorkspace top(Eigen::Vector2d(0.0, kR), 0.05);
  for (const bool estimated : {false, true}) {
    Coordinator coordinator(settings);
    std::vector<FingerCommand> out(kMaxFingers);
    CoordinatorInput in;
    in.wrench = {0.0, 9.81, 0.0};
    FingerInput approaching = Touching(4, M_PI / 2, &top);
    approaching.in_contact = false;
    approaching.position = {0.0, kR + 0.01};
    std::vector<FingerInput> fingers = {Touching(1, 0.0, &right_edge), Touching(2, M_PI, &left),
                                        Touching(3, -M_PI / 2, &bottom), approaching};
    // Three settled contacts: finger 1 wants to go, but three must stay.
    for (int step = 0; step < 8; ++step) {
      in.fingers = fingers;
      coordinator.Step(in, out);
      ASSERT_EQ(out[0].mode, FingerMode::kContact) << step;
    }
    // Finger 4 touches down.
    fingers[3] = Touching(4, M_PI / 2, &top);
    fingers[3].contact_estimated = estimated;
    int broke_after = -1;
    for (int step = 0; step < 10 && broke_after < 0; ++step) {
      in.fingers = fingers;
      coordinator.Step(in, out);
      ASSERT_EQ(out[3].mode, FingerMode::kContact) << step;
      if (out[0].mode == FingerMode::kBreak) broke_after = step;
    }
    EXPECT_EQ(broke_after, estimated ? settings.estimated_contact_steps : 0)
        << "estimated " << estimated;
    EXPECT_LT((Sum(out, 4) - in.wrench.head<2>()).norm(), 1e-3);
  }
}

TEST(CoordinatorRegraspTest, ClearanceRemovesTheInwardDriveOfAReturningFinger) {
  const auto disc = sim::ObjectShape::FromRadii({0.0, 2.0, 4.0}, {kR, kR, kR});
  // The workspace is across the object: eq. 17 alone would spring the finger through it.
  CircleWorkspace ws(Eigen::Vector2d(-0.1, 0.02), 0.05);
  FingerInput f;
  f.id = 1;
  f.position = {kR + 0.002, 0.0};  // 2 mm off the surface, outward normal (1, 0)
  f.workspace = &ws;
  const std::vector<FingerInput> fingers = {f};
  std::vector<FingerCommand> out(1);
  CoordinatorInput in;
  in.fingers = fingers;
  CoordinatorSettings settings = GaitSettings();
  const double k_k = settings.field.k_k;
  {
    Coordinator coordinator(settings, &disc);
    coordinator.Step(in, out);
    EXPECT_EQ(out[0].mode, FingerMode::kReturnToWorkspace);
    EXPECT_NEAR(out[0].force.x(), k_k * (-0.1 - f.position.x()), 1e-9);
    EXPECT_NEAR(out[0].force.y(), k_k * 0.02, 1e-9);
  }
  settings.clearance = 0.01;
  {
    Coordinator coordinator(settings, &disc);
    coordinator.Step(in, out);
    EXPECT_EQ(out[0].mode, FingerMode::kReturnToWorkspace);
    EXPECT_NEAR(out[0].force.x(), 0.0, 1e-9);  // the inward part is gone
    EXPECT_NEAR(out[0].force.y(), k_k * 0.02, 1e-9);
  }
  // Beyond the clearance the spring acts unchanged.
  std::vector<FingerInput> far = fingers;
  far[0].position = {kR + 0.02, 0.0};
  in.fingers = far;
  Coordinator coordinator(settings, &disc);
  coordinator.Step(in, out);
  EXPECT_NEAR(out[0].force.x(), k_k * (-0.1 - far[0].position.x()), 1e-9);
}

// --- Breaking in time: the time to the limit and the force-closure break decision ----------------

TEST(TimeToLimitTest, ATranslatingContactReachesACircularEdgeAtDistanceOverSpeed) {
  const CircleWorkspace ws(Eigen::Vector2d::Zero(), 0.05);
  const Eigen::Vector3d pose(0.0, 0.0, 0.0);
  // 1 cm right of the centre, moving right at 0.1 m/s: reaches 2 mm inside the 5 cm edge after
  // (0.05 - 0.002 - 0.01) / 0.1 = 0.38 s.
  EXPECT_NEAR(TimeToLimit(ws, {0.01, 0.0}, pose, {0.1, 0.0, 0.0}, 0.002, 1.0), 0.38, 1e-8);
  // Moving left: 0.058 / 0.1 = 0.58 s to the far side.
  EXPECT_NEAR(TimeToLimit(ws, {0.01, 0.0}, pose, {-0.1, 0.0, 0.0}, 0.002, 1.0), 0.58, 1e-8);
  // Not within a 0.3 s horizon; at rest never; within the margin already: 0.
  EXPECT_TRUE(std::isinf(TimeToLimit(ws, {0.01, 0.0}, pose, {0.1, 0.0, 0.0}, 0.002, 0.3)));
  EXPECT_TRUE(std::isinf(TimeToLimit(ws, {0.01, 0.0}, pose, {0.0, 0.0, 0.0}, 0.002, 1.0)));
  EXPECT_EQ(TimeToLimit(ws, {0.049, 0.0}, pose, {0.0, 0.0, 0.0}, 0.002, 1.0), 0.0);
}

TEST(TimeToLimitTest, ARotatingContactReachesTheEdgeAtTheAngleOfTheLawOfCosines) {
  // The object's centre 3 cm right of the workspace centre, the contact 1 cm from the object's
  // centre on its left (angle pi), turning at 2 rad/s. Its distance from the workspace centre is
  // sqrt(d^2 + rho^2 + 2 d rho cos(phi)); it reaches 3.5 cm (5 mm inside the 4 cm edge) where
  // cos(phi) = (0.035^2 - 0.03^2 - 0.01^2) / (2 * 0.03 * 0.01) = 0.375, at phi = 2 pi -
  // acos(0.375).
  const CircleWorkspace ws(Eigen::Vector2d::Zero(), 0.04);
  const Eigen::Vector3d pose(0.03, 0.0, 0.0);
  const double expected = (M_PI - std::acos(0.375)) / 2.0;
  EXPECT_NEAR(TimeToLimit(ws, {0.02, 0.0}, pose, {0.0, 0.0, 2.0}, 0.005, 2.0), expected, 1e-8);
  // The other way round reaches it as soon, by symmetry.
  EXPECT_NEAR(TimeToLimit(ws, {0.02, 0.0}, pose, {0.0, 0.0, -2.0}, 0.005, 2.0), expected, 1e-8);
}

// Contacts on a 3 cm disc at the top (pi/2) and lower left and right (210 and 330 degrees), and
// optionally the bottom; friction 0.5. The wrench holds 0.5 kg up.
struct ClosureGrasp {
  std::vector<CircleWorkspace> ws;
  std::vector<FingerInput> fingers;
  ClosureGrasp(bool bottom, int at_edge) {
    const double angles[4] = {M_PI / 2, 7 * M_PI / 6, 11 * M_PI / 6, -M_PI / 2};
    const int n = bottom ? 4 : 3;
    ws.reserve(4);
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector2d c(std::cos(angles[i]), std::sin(angles[i]));
      // Finger `at_edge`: its contact 5 mm inside its workspace's edge (within edge_margin).
      ws.emplace_back(i == at_edge ? Eigen::Vector2d((kR + 0.045) * c) : Eigen::Vector2d(kR * c),
                      0.05);
    }
    for (int i = 0; i < n; ++i) fingers.push_back(Touching(i + 1, angles[i], &ws[i]));
  }
};

CoordinatorSettings ClosureSettingsForTest() {
  CoordinatorSettings s = GaitSettings();
  s.qp.friction_coefficient = 0.5;
  s.qp.min_normal_force = 0.5;
  s.edge_margin = 0.01;
  s.min_holding_contacts = 0;  // force closure alone decides
  return s;
}

TEST(CoordinatorClosureTest, AFingerMayBreakOnlyIfTheOthersStillHoldTheGrasp) {
  CoordinatorInput in;
  in.wrench = {0.0, 0.5 * 9.81, 0.0};
  std::vector<FingerCommand> out(kMaxFingers);
  {
    // Three fingers, the lower left one at its edge: without it the top finger (pushing down,
    // at most 0.4 of its push sideways with the margin) and the lower right one cannot hold the
    // object up (its push would have to point at least 68 degrees up, its cone allows 52): refused.
    ClosureGrasp g(false, 1);
    Coordinator coordinator(ClosureSettingsForTest());
    in.fingers = g.fingers;
    EXPECT_EQ(coordinator.Step(in, out), CoordinatorStatus::kOk);
    EXPECT_EQ(out[1].mode, FingerMode::kContact);
    EXPECT_EQ(coordinator.diagnostics().breaks, 0);
    const GraspFeasibility& f = coordinator.feasibility();
    ASSERT_EQ(f.contact_count, 3);
    EXPECT_FALSE(f.contacts[1].may_break);
    EXPECT_FALSE(f.contacts[2].may_break);  // the same for the lower right one
    EXPECT_TRUE(f.contacts[0].may_break);   // the two lower ones hold it without the top one
    EXPECT_TRUE(f.regrasp_possible);
    EXPECT_LT((Sum(out, 3) - in.wrench.head<2>()).norm(), 1e-3);
  }
  {
    // Four fingers (the bottom one too): the lower left one may go, and does.
    ClosureGrasp g(true, 1);
    Coordinator coordinator(ClosureSettingsForTest());
    in.fingers = g.fingers;
    EXPECT_EQ(coordinator.Step(in, out), CoordinatorStatus::kOk);
    EXPECT_EQ(out[1].mode, FingerMode::kBreak);
    EXPECT_EQ(coordinator.diagnostics().breaks, 1);
    EXPECT_EQ(coordinator.feasibility().contact_count, 3);
    EXPECT_LT((Sum(out, 4) - in.wrench.head<2>()).norm(), 1e-3);
  }
  {
    // min_holding_contacts is a lower bound on top of closure: with 4 the same break is refused.
    ClosureGrasp g(true, 1);
    CoordinatorSettings s = ClosureSettingsForTest();
    s.min_holding_contacts = 4;
    Coordinator coordinator(s);
    in.fingers = g.fingers;
    coordinator.Step(in, out);
    EXPECT_EQ(out[1].mode, FingerMode::kContact);
    EXPECT_FALSE(coordinator.feasibility().regrasp_possible);
  }
}

TEST(CoordinatorClosureTest, ABlockedContactNearingItsLimitSlowsThenPausesTheReference) {
  // Three fingers, three must hold: none may break. The object turns at 1 rad/s; the contact at
  // the right has its workspace edge ahead of it (counter-clockwise motion carries it up).
  CoordinatorSettings s = GaitSettings();
  s.min_holding_contacts = 3;
  s.slow_distance = 0.01;
  s.pause_fraction = 0.1;
  s.reach_margin = 0.002;
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.object_velocity = {0.0, 0.0, 1.0};
  std::vector<FingerCommand> out(kMaxFingers);
  auto run = [&](double inside) {  // the right contact `inside` m from its edge
    CircleWorkspace right(Eigen::Vector2d(kR, -(0.05 - inside)), 0.05);
    const std::vector<FingerInput> fingers = {Touching(1, 0.0, &right), Touching(2, M_PI, &left),
                                              Touching(3, -M_PI / 2, &bottom)};
    in.fingers = fingers;
    Coordinator coordinator(s);
    coordinator.Step(in, out);
    return coordinator.feasibility();
  };
  // 2 cm inside: more than slow_distance from its limit: full speed; its time to the limit is
  // about (0.02 - 0.002) / (1 rad/s * 3 cm).
  GraspFeasibility f = run(0.02);
  EXPECT_FALSE(f.regrasp_possible);
  EXPECT_EQ(f.speed_scale, 1.0);
  EXPECT_FALSE(f.pause);
  EXPECT_NEAR(f.contacts[0].distance, 0.018, 1e-9);
  EXPECT_NEAR(f.contacts[0].time_to_limit, 0.6, 0.05);
  // 7 mm inside: 5 mm from its limit, half of slow_distance: half speed.
  f = run(0.007);
  EXPECT_NEAR(f.speed_scale, 0.5, 1e-9);
  EXPECT_FALSE(f.pause);
  // 2.5 mm inside: 0.5 mm from its limit, below pause_fraction: paused.
  f = run(0.0025);
  EXPECT_EQ(f.speed_scale, 0.0);
  EXPECT_TRUE(f.pause);
}

TEST(CoordinatorClosureTest, APauseHoldsUntilAFingerJoinsThenTheBlockedFingerBreaks) {
  CoordinatorSettings s = GaitSettings();
  s.min_holding_contacts = 3;
  s.edge_margin = 0.01;
  CircleWorkspace right(Eigen::Vector2d(kR, -0.0475), 0.05);  // 2.5 mm inside: at its limit
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  CircleWorkspace top(Eigen::Vector2d(0.0, kR), 0.05);
  Coordinator coordinator(s);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.object_velocity = {0.0, 0.0, 1.0};
  std::vector<FingerCommand> out(kMaxFingers);
  std::vector<FingerInput> fingers = {Touching(1, 0.0, &right), Touching(2, M_PI, &left),
                                      Touching(3, -M_PI / 2, &bottom)};
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_TRUE(coordinator.feasibility().pause);
  // The object stops (the planner holds it): still paused, the finger still may not go.
  in.object_velocity.setZero();
  for (int step = 0; step < 5; ++step) {
    coordinator.Step(in, out);
    EXPECT_TRUE(coordinator.feasibility().pause) << step;
    EXPECT_EQ(out[0].mode, FingerMode::kContact) << step;
  }
  // A fourth finger touches down: the blocked finger may go, breaks, and the pause ends.
  fingers.push_back(Touching(4, M_PI / 2, &top));
  in.fingers = fingers;
  coordinator.Step(in, out);
  EXPECT_EQ(out[0].mode, FingerMode::kBreak);
  EXPECT_FALSE(coordinator.feasibility().pause);
  EXPECT_EQ(coordinator.feasibility().speed_scale, 1.0);
  EXPECT_LT((Sum(out, 4) - in.wrench.head<2>()).norm(), 1e-3);
}

TEST(CoordinatorClosureTest, AContactDueBeforeItsLimitBreaksEarly) {
  // Four fingers, two must hold; the object turns at 1 rad/s and carries the right contact up
  // toward its edge. It breaks once its time to the limit is within break_lead_time (the others
  // free to regrasp: no wait), before it is within edge_margin.
  CoordinatorSettings s = GaitSettings();
  s.min_holding_contacts = 2;
  s.edge_margin = 0.001;
  s.break_lead_time = 0.2;
  CircleWorkspace left(Eigen::Vector2d(-kR, 0.0), 0.05);
  CircleWorkspace bottom(Eigen::Vector2d(0.0, -kR), 0.05);
  CircleWorkspace top(Eigen::Vector2d(0.0, kR), 0.05);
  CoordinatorInput in;
  in.wrench = {0.0, 9.81, 0.0};
  in.object_velocity = {0.0, 0.0, 1.0};
  std::vector<FingerCommand> out(kMaxFingers);
  for (const double inside : {0.02, 0.006}) {  // time to the limit about 0.6 s, then 0.13 s
    CircleWorkspace right(Eigen::Vector2d(kR, -(0.05 - inside)), 0.05);
    const std::vector<FingerInput> fingers = {Touching(1, 0.0, &right), Touching(2, M_PI, &left),
                                              Touching(3, -M_PI / 2, &bottom),
                                              Touching(4, M_PI / 2, &top)};
    in.fingers = fingers;
    Coordinator coordinator(s);
    coordinator.Step(in, out);
    EXPECT_EQ(out[0].mode, inside > 0.01 ? FingerMode::kContact : FingerMode::kBreak) << inside;
  }
}

}  // namespace
}  // namespace palm::coordinator
