#include "palm/nodes/planner_node.h"

#include "palm/common/latest.h"
#include "palm/hand/stages.h"
#include "palm/runtime/runtime.h"
#include "palm/runtime/standby.h"

namespace palm::nodes {

struct PlannerNode::Impl {
  Impl(const node::NodeOptions& o, const hand::Scenario& s, std::function<bool()> stop,
       std::shared_ptr<transport::InMemoryBus> bus)
      : stage_(s), rt_(o, s.time_step, std::move(stop), std::move(bus)) {
    wrench_writer_ = rt_.Writer(node::topic::kWrench);
    standby_.Watch(rt_, node::topic::kWrench);
    reference_writer_ = rt_.Writer(node::topic::kObjectReference);
    object_reader_ =
        rt_.Reader(node::topic::kObjectState,
                   {.on_sample = [this](const msg::ObjectState& st) { object_.Put(st); }});
    // The coordinator's grasp feasibility (the newest step kept): its step k-1 paces reference k.
    feasibility_reader_ = rt_.Reader(node::topic::kGraspFeasibility,
                                     {.on_sample =
                                          [this](const msg::GraspFeasibility& f) {
                                            if (!has_feasibility_ || f.step >= feasibility_.step) {
                                              feasibility_ = f;
                                              has_feasibility_ = true;
                                            }
                                          }},
                                     {.deadline = false});
  }

  // Lockstep: once the coordinator has answered, the feasibility of the step before is waited
  // for (bounded by the stall limit), so that the reference is paced exactly as in process. A wait
  // that runs out (a coordinator gone or behind) is not repeated until its answers come in time
  // again. Call under rt_.mutex().
  const msg::GraspFeasibility* FeasibilityFor(std::unique_lock<std::mutex>& lock,
                                              std::uint64_t step) {
    const auto arrived = [&] { return feasibility_.step + 1 >= step; };
    if (rt_.lockstep() && has_feasibility_ && step >= 1) {
      if (arrived()) {
        feasibility_behind_ = false;
      } else if (!feasibility_behind_ && !rt_.WaitFor(lock, rt_.lockstep_stall(), arrived) &&
                 !rt_.stopping()) {
        feasibility_behind_ = true;
        node::Log("step %llu: went on without the grasp feasibility of step %llu (have %llu)",
                  static_cast<unsigned long long>(step), static_cast<unsigned long long>(step - 1),
                  static_cast<unsigned long long>(feasibility_.step));
      }
    }
    if (!has_feasibility_) return nullptr;
    used_feasibility_ = feasibility_;
    return &used_feasibility_;
  }

  int Run() {
    node::Log("up (%s, domain %d)", std::string(transport::ToString(rt_.options().backend)).c_str(),
              rt_.options().domain_id);
    if (standby_.enabled()) {
      node::Log("replica %d: hot standby, writes after %u warm cycles", standby_.replica(),
                node::Standby::kWarmCycles);
    }
    std::uint64_t step = 0;
    while (!rt_.stopping()) {
      standby_.OnWake();
      msg::ObjectState object;
      const msg::GraspFeasibility* feasibility = nullptr;
      {
        std::unique_lock lock(rt_.mutex());
        rt_.WaitFor(lock, standby_.IdleWait(0.05), [&] { return object_.fresh(); });
        if (!object_.TakeFresh(&object)) {
          lock.unlock();
          rt_.Tick(step);
          continue;
        }
        if (!wrench_.Holds(object.step)) feasibility = FeasibilityFor(lock, object.step);
      }
      const auto start = rt_.CycleStart();
      // A repeated state (the world resending a step in lockstep) gets the same answer again.
      if (!wrench_.Holds(object.step)) {
        msg::ObjectReference reference;
        msg::WrenchCommand w = stage_.Step(object, feasibility, &reference);
        w.stamp_ns = reference.stamp_ns = node::NowNs();
        w.replica = static_cast<std::uint32_t>(wrench_writer_->ownership_strength());
        wrench_.Put(w);
        reference_ = reference;
      }
      // Every replica computes; only a warm one writes (and the strongest live one's wrench acts).
      if (standby_.MayWrite()) {
        // A failed write is counted (NodeDiagnostics.write_failures); the next step writes anew.
        (void)wrench_writer_->Write(wrench_.value());
        (void)reference_writer_->Write(reference_);
      }
      step = object.step;
      rt_.counters().stage_rejected = stage_.rejected();
      rt_.CycleDone(start);
      rt_.Tick(step);
    }
    rt_.Report(step);
    const hand::ReferencePauses p = stage_.pauses();
    node::Log("reference pauses %llu (%.3f s paused, %.3f s slowed)",
              static_cast<unsigned long long>(p.count), p.paused_s, p.slowed_s);
    node::Log("stopping after %llu cycles", static_cast<unsigned long long>(rt_.loop().count()));
    return 0;
  }

  hand::PlannerStage stage_;
  node::Runtime rt_;
  node::Standby standby_{rt_};
  core::Latest<msg::ObjectState> object_;  // under rt_.mutex()
  core::StepCache<msg::WrenchCommand> wrench_;
  msg::ObjectReference reference_;
  std::unique_ptr<transport::Writer<msg::WrenchCommand>> wrench_writer_;
  std::unique_ptr<transport::Writer<msg::ObjectReference>> reference_writer_;
  msg::GraspFeasibility feasibility_;       // under rt_.mutex()
  bool has_feasibility_ = false;            // under rt_.mutex()
  bool feasibility_behind_ = false;         // a wait for it ran out (the loop's)
  msg::GraspFeasibility used_feasibility_;  // the loop's copy
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  std::unique_ptr<transport::Reader<msg::GraspFeasibility>> feasibility_reader_;
};

PlannerNode::PlannerNode(const node::NodeOptions& o, const hand::Scenario& s,
                         std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(o, s, std::move(stop), std::move(bus))) {}
PlannerNode::~PlannerNode() = default;
int PlannerNode::Run() {
  return impl_->Run();
}

}  // namespace palm::nodes
