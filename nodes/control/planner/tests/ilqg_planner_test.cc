#include "palm/planner/ilqg_planner.h"

#include <gtest/gtest.h>

#include <cmath>

#include "circle_reference.h"
#include "palm/bench/measure.h"  // counts every heap allocation of this binary

namespace palm::planner {
namespace {

using testing::CircleReference;

TEST(IlqgPlannerTest, HoldsObjectAtRestWithGravityCompensation) {
  ObjectParams p;
  IlqgPlanner planner(p, IlqgPlannerSettings{});
  Reference ref;
  ref.points.push_back({});
  Wrench u;
  const PlannerStatus s = planner.Plan(ObjectState{}, ref, &u);
  EXPECT_EQ(s, PlannerStatus::kOk);
  EXPECT_NEAR((u - Wrench(0.0, p.mass * p.gravity, 0.0)).norm(), 0.0, 1e-6);
}

TEST(IlqgPlannerTest, ReducesCostAndPushesTowardReference) {
  ObjectParams p;
  IlqgPlanner planner(p, IlqgPlannerSettings{});
  Reference ref;
  ReferencePoint target;  // note: `{}` for an Eigen member would leave it uninitialised
  target.pose = {0.02, -0.01, 0.2};
  ref.points.push_back(target);
  Wrench u;
  planner.Plan(ObjectState{}, ref, &u);
  EXPECT_LT(planner.last_result().cost, planner.last_result().initial_cost);
  EXPECT_GT(u.x(), 0.0);
  EXPECT_LT(u.y(), p.mass * p.gravity);
  EXPECT_GT(u.z(), 0.0);
}

// Closed loop on the model itself: tracks a moving circle, few iterations when warm-started,
// and Plan() allocates nothing.
TEST(IlqgPlannerTest, ClosedLoopTrackingWarmStartedAndAllocationFree) {
  ObjectParams p;
  IlqgPlannerSettings settings;
  IlqgPlanner planner(p, settings);
  ObjectDynamics plant(p);
  ObjectVector s = ObjectVector::Zero();
  s[0] = 0.03;  // start off the reference
  std::vector<Reference> refs;
  const int steps = 600;
  for (int k = 0; k < steps; ++k) refs.push_back(CircleReference(k * p.dt, settings.horizon, p.dt));
  int iterations = 0;
  double last_error = 0.0;
  std::uint64_t allocations = 0;
  Wrench u;
  for (int k = 0; k < steps; ++k) {
    ObjectState st;
    st.pose = s.head<3>();
    st.velocity = s.tail<3>();
    const std::uint64_t before = palm::bench::Allocations();
    const PlannerStatus status = planner.Plan(st, refs[k], &u);
    if (k >= 5) allocations += palm::bench::Allocations() - before;  // after the warm-up
    ASSERT_NE(status, PlannerStatus::kInvalidInput);
    ASSERT_NE(status, PlannerStatus::kSolverFailed);
    if (k > 0) iterations += planner.diagnostics().iterations;
    EXPECT_GE(planner.diagnostics().solve_time_s, 0.0);
    ObjectVector next;
    plant.Step(s, u, &next);
    s = next;
    last_error = (s.head<2>() - refs[k].points[1].pose.head<2>()).norm();
  }
  EXPECT_EQ(allocations, 0u);
  EXPECT_LT(last_error, 2e-3);                                    // metres
  EXPECT_LE(static_cast<double>(iterations) / (steps - 1), 3.0);  // paper: ~2 on average
}

TEST(IlqgPlannerTest, HorizonIsConfigurable) {
  IlqgPlannerSettings s;
  s.horizon = 25;
  IlqgPlanner planner(ObjectParams{}, s);
  EXPECT_EQ(planner.solver().horizon(), 25);
  s.horizon = 0;
  EXPECT_THROW(IlqgPlanner(ObjectParams{}, s), std::invalid_argument);
}

TEST(IlqgPlannerTest, InvalidInputIsAStatusNotAnException) {
  ObjectParams p;
  IlqgPlanner planner(p, IlqgPlannerSettings{});
  ObjectState st;
  st.velocity.y() = INFINITY;
  Reference ref;
  ref.points.push_back({});
  Wrench u;
  EXPECT_EQ(planner.Plan(st, ref, &u), PlannerStatus::kInvalidInput);
  EXPECT_NEAR(u.y(), p.mass * p.gravity, 1e-12);
  EXPECT_EQ(planner.Plan(ObjectState{}, Reference{}, &u), PlannerStatus::kInvalidInput);
}

}  // namespace
}  // namespace palm::planner
