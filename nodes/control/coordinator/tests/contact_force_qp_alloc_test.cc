// ContactForceQp::Solve() with the active-set solver performs no heap allocation after
// construction. palm/bench/measure.h replaces malloc and operator new for this whole binary and
// counts every allocation (C libraries such as NLopt included).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "palm/bench/measure.h"
#include "palm/coordinator/contact_force_qp.h"
#include "ring_contacts.h"

namespace palm::coordinator {
namespace {

// Solves a varying wrench over changing finger sets; returns the allocations inside Solve().
std::uint64_t AllocationsOfSolves(ContactForceQp* qp) {
  std::vector<std::vector<ContactInput>> sets;
  for (int n = 1; n <= kMaxFingers; ++n) {
    sets.push_back(RingContacts(n, INFINITY));
    sets.push_back(RingContacts(n, 2.0 + 0.5 * n));
  }
  std::vector<Eigen::Vector2d> f(kMaxFingers);
  std::uint64_t allocations = 0;
  for (int k = 0; k < 400; ++k) {
    const auto& c = sets[static_cast<std::size_t>(k) % sets.size()];
    const double t = 0.01 * k;
    const Eigen::Vector3d w(3.0 * std::sin(t), 9.81 + 4.0 * std::cos(t), 0.05 * std::sin(3 * t));
    const std::uint64_t before = palm::bench::Allocations();
    const QpResult r = qp->Solve(w, c, f);
    allocations += palm::bench::Allocations() - before;
    EXPECT_NE(r.status, QpStatus::kSolverFailed) << k;
  }
  return allocations;
}

TEST(ContactForceQpAllocationTest, ActiveSetSolveAllocatesNothing) {
  for (const double lambda : {1e-5, 0.0}) {
    for (const double mu : {std::numeric_limits<double>::infinity(), 0.7}) {
      ContactForceQpSettings s;
      s.regularization = lambda;
      s.friction_coefficient = mu;
      s.min_normal_force = 0.2;
      ContactForceQp qp(s);
      EXPECT_EQ(AllocationsOfSolves(&qp), 0u) << "lambda " << lambda << " mu " << mu;
    }
  }
}

// The counter works: NLopt's SLSQP allocates its workspace inside every solve.
TEST(ContactForceQpAllocationTest, SlsqpSolveAllocatesAndIsCounted) {
  if (PALM_ALLOC_COUNT_NEW_ONLY) GTEST_SKIP() << "under a sanitizer NLopt's malloc is not counted";
  ContactForceQpSettings s;
  s.solver = QpSolver::kSlsqp;
  ContactForceQp qp(s);
  EXPECT_GT(AllocationsOfSolves(&qp), 0u);
}

}  // namespace
}  // namespace palm::coordinator
