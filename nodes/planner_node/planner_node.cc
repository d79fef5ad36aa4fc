#include "palm/nodes/planner_node.h"

#include "palm/core/latest.h"
#include "palm/hand/stages.h"
#include "palm/node/runtime.h"
#include "palm/node/standby.h"

namespace palm::nodes {

struct PlannerNode::Impl {
  Impl(const node::NodeOptions& o, const hand::Scenario& s, std::function<bool()> stop,
       std::shared_ptr<transport::InMemoryBus> bus)
      : stage_(s), rt_(o, s.time_step, std::move(stop), std::move(bus)) {
    wrench_writer_ = rt_.Writer(node::topic::kWrench);
    standby_.Watch(rt_, node::topic::kWrench);
    reference_writer_ = rt_.Writer(node::topic::kObjectReference);
    object_reader_ = rt_.Reader(node::topic::kObjectState,
                                {.on_sample = [this](const msg::ObjectState& st) { object_.Put(st); }});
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
      {
        std::unique_lock lock(rt_.mutex());
        rt_.WaitFor(lock, standby_.IdleWait(0.05), [&] { return object_.fresh(); });
        if (!object_.TakeFresh(&object)) {
          lock.unlock();
          rt_.Tick(step);
          continue;
        }
      }
      const auto start = rt_.CycleStart();
      // A repeated state (the world resending a step in lockstep) gets the same answer again.
      if (!wrench_.Holds(object.step)) {
        msg::ObjectReference reference;
        msg::WrenchCommand w = stage_.Step(object, &reference);
        w.stamp_ns = reference.stamp_ns = node::NowNs();
        w.replica = static_cast<std::uint32_t>(wrench_writer_->ownership_strength());
        wrench_.Put(w);
        reference_ = reference;
      }
      // Every replica computes; only a warm one writes (and the strongest live one's wrench acts).
      if (standby_.MayWrite()) {
        wrench_writer_->Write(wrench_.value());
        reference_writer_->Write(reference_);
      }
      step = object.step;
      rt_.counters().stage_rejected = stage_.rejected();
      rt_.CycleDone(start);
      rt_.Tick(step);
    }
    rt_.Report(step);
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
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
};

PlannerNode::PlannerNode(const node::NodeOptions& o, const hand::Scenario& s,
                         std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(o, s, std::move(stop), std::move(bus))) {}
PlannerNode::~PlannerNode() = default;
int PlannerNode::Run() { return impl_->Run(); }

}  // namespace palm::nodes
