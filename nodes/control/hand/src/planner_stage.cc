#include <algorithm>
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
  // The reference's phase (the time it is sampled at) is the run's time less `lag`; it advances
  // at `rate` per second of run (1: lag stays 0 exactly, the phase is the run's time).
  bool started = false;
  std::uint64_t last_step = 0;
  double lag = 0.0;
  double rate = 1.0;
  double last_rate = 1.0;  // the rate of the step before (for the acceleration)
  ReferencePauses pauses;
};

PlannerStage::PlannerStage(const Scenario& scenario) : impl_(std::make_unique<Impl>(scenario)) {}
PlannerStage::~PlannerStage() = default;

msg::WrenchCommand PlannerStage::Step(const msg::ObjectState& state,
                                      const msg::GraspFeasibility* feasibility,
                                      msg::ObjectReference* reference) {
  Impl& m = *impl_;
  const double dt = m.params.dt;
  const double t = static_cast<double>(state.step) * dt;
  if (!m.started) {
    m.started = true;
    m.last_step = state.step;
  } else if (state.step > m.last_step) {
    // The rate the coordinator allows (paused: 0), reached at a bounded rate of change; the
    // phase advances by it over the steps since the last.
    double target = 1.0;
    if (feasibility != nullptr) {
      const bool finite = std::isfinite(feasibility->speed_scale);
      if (!finite) ++m.rejected;
      target =
          feasibility->pause ? 0.0 : std::clamp(finite ? feasibility->speed_scale : 1.0, 0.0, 1.0);
    }
    const double steps = static_cast<double>(state.step - m.last_step);
    const double ramp = m.reference_settings.pause_ramp_time;
    const double max_change = ramp > 0.0 ? steps * dt / ramp : 1.0;
    m.last_rate = m.rate;
    m.rate = std::clamp(target, m.rate - max_change, m.rate + max_change);
    if (m.rate <= 0.0) {
      if (m.last_rate > 0.0) ++m.pauses.count;
      m.pauses.paused_s += steps * dt;
    } else if (m.rate < 1.0) {
      m.pauses.slowed_s += steps * dt;
    }
    if (m.rate < 1.0) m.lag += steps * dt * (1.0 - m.rate);
    m.last_step = state.step;
  }
  const double phase = t - m.lag;
  // Sampled at the phase, with the velocity and acceleration of the time-warped reference.
  const double rate_change = (m.rate - m.last_rate) / dt;
  for (int j = 0; j < m.window; ++j) {
    const ReferenceSample r = SampleReference(m.reference_settings, phase + j * dt * m.rate);
    planner::ReferencePoint& p = m.reference.points[static_cast<std::size_t>(j)];
    p.pose = r.pose;
    p.velocity = m.rate * r.velocity;
    p.acceleration = m.rate * m.rate * r.acceleration + rate_change * r.velocity;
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

ReferencePauses PlannerStage::pauses() const {
  return impl_->pauses;
}

}  // namespace palm::hand
