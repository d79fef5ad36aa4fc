#include "palm/hand/hand_loop.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace palm::hand {

namespace {
const Scenario& Validated(const Scenario& s) {
  s.Validate();
  return s;
}
double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}
}  // namespace

HandLoop::HandLoop(const Scenario& scenario, std::ostream* csv)
    : scenario_(Validated(scenario)),
      steps_total_(
          static_cast<std::uint64_t>(std::llround(scenario.duration / scenario.time_step))),
      world_(scenario_),
      planner_(scenario_),
      coordinator_(scenario_),
      recorder_(scenario_, csv) {}

HandLoop::~HandLoop() = default;

bool HandLoop::done() const {
  return world_.step() >= steps_total_;
}

void HandLoop::ApplyEvents(double t) {
  for (const FingerSpec& f : scenario_.fingers) {
    const bool live = fingers_.count(f.id) > 0;
    const bool gone = std::find(left_.begin(), left_.end(), f.id) != left_.end();
    if (!live && !gone && t >= f.join_time - 1e-12 && t < f.leave_time) {
      auto stage = std::make_unique<FingerStage>(scenario_, f.id);
      const msg::FingerDescriptor d = stage->Descriptor();
      if (world_.AddFinger(d) && coordinator_.UpsertFinger(d)) fingers_[f.id] = std::move(stage);
    } else if (live && t >= f.leave_time - 1e-12) {
      coordinator_.RemoveFinger(f.id);
      world_.RemoveFinger(f.id);
      fingers_.erase(f.id);
      left_.push_back(f.id);
    }
  }
}

void HandLoop::Step() {
  using Clock = std::chrono::steady_clock;
  StepTimes times;
  ApplyEvents(static_cast<double>(world_.step()) * scenario_.time_step);

  // 1. world
  const msg::ObjectState object = world_.Object();
  joints_.clear();
  for (const auto& [id, stage] : fingers_) joints_.push_back(world_.Joints(id));
  // 2. fingers sense
  auto t0 = Clock::now();
  states_.clear();
  std::size_t i = 0;
  for (auto& [id, stage] : fingers_) states_.push_back(stage->Sense(joints_[i++]));
  times.finger = Seconds(t0, Clock::now());
  // 3. planner
  t0 = Clock::now();
  msg::ObjectReference reference;
  // The coordinator's feasibility of the step before (none before its first step).
  const msg::WrenchCommand wrench =
      planner_.Step(object, has_feasibility_ ? &feasibility_ : nullptr, &reference);
  times.planner = Seconds(t0, Clock::now());
  // 4. coordinator
  t0 = Clock::now();
  coordinator_.Step(wrench, object, states_, &commands_);
  feasibility_ = coordinator_.Feasibility();
  has_feasibility_ = true;
  times.coordinator = Seconds(t0, Clock::now());
  // 5. fingers act
  t0 = Clock::now();
  std::vector<msg::FingerActuation> actuations;
  actuations.reserve(fingers_.size());
  i = 0;
  for (auto& [id, stage] : fingers_) {
    const auto it =
        std::find_if(commands_.begin(), commands_.end(),
                     [id = id](const msg::FingerCommand& c) { return c.finger_id == id; });
    actuations.push_back(stage->Act(it != commands_.end() ? &*it : nullptr, joints_[i++]));
  }
  times.finger += Seconds(t0, Clock::now());
  // 6. world
  t0 = Clock::now();
  if (delay_ > 0) {
    for (msg::FingerActuation& a : actuations) {
      std::deque<msg::FingerActuation>& q = in_flight_[a.finger_id];
      q.push_back(a);
      if (q.size() > delay_) {
        a = q.front();
        q.pop_front();
      } else {
        a.torque = {0.0, 0.0};
      }
      a.step = world_.step();
    }
  }
  for (const msg::FingerActuation& a : actuations) (void)world_.Apply(a);
  world_.Step();
  times.world = Seconds(t0, Clock::now());

  StepSample sample;
  sample.object = &object;
  sample.reference = &reference;
  sample.wrench = &wrench;
  sample.commands = commands_;
  sample.fingers = states_;
  sample.world = &world_.Report();
  sample.feasibility = &feasibility_;
  sample.times = times;
  recorder_.Record(sample);
}

void HandLoop::Run() {
  while (!done()) Step();
}

RunSummary HandLoop::Summary() const {
  std::uint64_t rejected = world_.rejected() + planner_.rejected() + coordinator_.rejected();
  for (const auto& [id, stage] : fingers_) rejected += stage->rejected();
  RunSummary summary = recorder_.Summarize(rejected);
  summary.counters = world_.limits();
  return summary;
}

}  // namespace palm::hand
