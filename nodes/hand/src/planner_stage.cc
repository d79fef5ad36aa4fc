#include <cmath>
#include <memory>

#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/planner/ilqg_planner.h"
#include "palm/planner/pd_planner.h"

namespace palm::hand {

struct PlannerStage::Impl {
  explicit Impl(const Scenario& s)
      : reference_settings(s.reference),
        params{s.world.object.mass, s.world.object.inertia, s.world.gravity, s.time_step},
        kind(s.planner == Scenario::PlannerChoice::kIlqg ? msg::PlannerKind::kIlqg
                                                         : msg::PlannerKind::kPd) {
    if (kind == msg::PlannerKind::kIlqg) {
      planner = std::make_unique<planner::IlqgPlanner>(params, s.ilqg);
      window = s.ilqg.horizon + 1;
    } else {
      planner = std::make_unique<planner::PdPlanner>(params, s.pd);
      window = 1;
    }
    reference.points.resize(static_cast<std::size_t>(window));
  }
  ReferenceSettings reference_settings;
  planner::ObjectParams params;
  msg::PlannerKind kind;
  std::unique_ptr<planner::Planner> planner;
  int window = 1;
  planner::Reference reference;
  std::uint64_t rejected = 0;
};

PlannerStage::PlannerStage(const Scenario& scenario) : impl_(std::make_unique<Impl>(scenario)) {}
PlannerStage::~PlannerStage() = default;

msg::WrenchCommand PlannerStage::Step(const msg::ObjectState& state,
                                      msg::ObjectReference* reference) {
  Impl& m = *impl_;
  const double t = static_cast<double>(state.step) * m.params.dt;
  for (int j = 0; j < m.window; ++j) {
    const ReferenceSample r = SampleReference(m.reference_settings, t + j * m.params.dt);
    planner::ReferencePoint& p = m.reference.points[static_cast<std::size_t>(j)];
    p.pose = r.pose;
    p.velocity = r.velocity;
    p.acceleration = r.acceleration;
  }
  planner::ObjectState s;
  s.pose = {state.x, state.y, state.theta};
  s.velocity = {state.vx, state.vy, state.omega};
  planner::Wrench w = planner::Wrench::Zero();
  const planner::PlannerStatus status = m.planner->Plan(s, m.reference, &w);
  if (status == planner::PlannerStatus::kInvalidInput) ++m.rejected;
  msg::WrenchCommand out;
  out.step = state.step;
  out.stamp_ns = state.stamp_ns;
  out.fx = w.x();
  out.fy = w.y();
  out.mz = w.z();
  out.planner = m.kind;
  out.iterations = static_cast<std::uint32_t>(m.planner->diagnostics().iterations);
  out.cost = m.planner->diagnostics().cost;
  out.solve_time_s = m.planner->diagnostics().solve_time_s;
  if (reference != nullptr) {
    const planner::ReferencePoint& r = m.reference.points.front();
    *reference = {};
    reference->step = state.step;
    reference->stamp_ns = state.stamp_ns;
    reference->x = r.pose.x();
    reference->y = r.pose.y();
    reference->theta = r.pose.z();
    reference->vx = r.velocity.x();
    reference->vy = r.velocity.y();
    reference->omega = r.velocity.z();
    reference->ax = r.acceleration.x();
    reference->ay = r.acceleration.y();
    reference->alpha = r.acceleration.z();
  }
  return out;
}

std::uint64_t PlannerStage::rejected() const {
  return impl_->rejected;
}

}  // namespace palm::hand
