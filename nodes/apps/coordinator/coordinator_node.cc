#include "palm/nodes/coordinator_node.h"

#include <vector>

#include "palm/common/latest.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/stages.h"
#include "palm/policy/coordinator_policy.h"
#include "palm/runtime/runtime.h"
#include "palm/runtime/standby.h"

namespace palm::nodes {

struct CoordinatorNode::Impl {
  Impl(const node::NodeOptions& o, const hand::Scenario& s, std::function<bool()> stop,
       std::shared_ptr<transport::InMemoryBus> bus)
      : stage_(s), rt_(o, s.time_step, std::move(stop), std::move(bus)) {
    command_writers_ = std::make_unique<node::PerFingerWriters<msg::FingerCommand>>(
        rt_, node::topic::kFingerCommand);
    standby_.Watch(rt_, node::topic::kFingerCommand);
    feasibility_writer_ = rt_.Writer(node::topic::kGraspFeasibility, /*deadline=*/false);
    state_reader_ = rt_.Reader(
        node::topic::kFingerState,
        {.filter = [this](const msg::FingerState& st) { return membership_.PassState(st); },
         .on_sample =
             [this](const msg::FingerState& st) {
               switch (book_.OnState(st)) {
                 case core::FingerStateBook::Accepted::kNoSuchFinger:
                   node::Refuse(rt_.counters(), topics::kFingerState, node::Refusal::kNoSuchFinger,
                                "refused a state of finger %u: no such finger", st.finger_id);
                   break;
                 case core::FingerStateBook::Accepted::kBackIn:
                   node::Log("finger %u back in", st.finger_id);
                   break;
                 case core::FingerStateBook::Accepted::kAccepted:
                   break;
               }
             },
         .on_instance_end =
             [this](const msg::FingerState& key, transport::InstanceEnd end) {
               membership_.OnInstanceEnd(key.finger_id, end, "state");
             },
         .on_deadline_missed =
             [this](const msg::FingerState* key) {
               if (key == nullptr) return true;
               if (!book_.IsKnown(key->finger_id)) return false;  // it left: gone, not late
               // Lockstep decides nothing on the wall clock: a late state is waited for (a stalled
               // host changes no step), a dead finger leaves at its lease (Membership).
               if (!rt_.lockstep() &&
                   book_.OnDeadlineMissed(key->finger_id, std::chrono::steady_clock::now())) {
                 node::Log("finger %u stale (state deadline missed): out of the distribution",
                           key->finger_id);
               }
               return true;
             }});
    object_reader_ =
        rt_.Reader(node::topic::kObjectState,
                   {.on_sample = [this](const msg::ObjectState& st) { object_.Put(st); }});
    wrench_reader_ =
        rt_.Reader(node::topic::kWrench,
                   {.on_sample = [this](const msg::WrenchCommand& w) { wrench_.Put(w); }});
  }

  int Run();
  void Cycle(const msg::WrenchCommand& wrench);
  void ApplyMembership();

  hand::CoordinatorStage stage_;
  node::Runtime rt_;
  node::Standby standby_{rt_};
  // Under rt_.mutex():
  // A finger just stale is still waited for (StaleGraceSeconds), as the world waits for it.
  core::FingerStateBook book_{core::Seconds(core::StaleGraceSeconds(rt_.period(), rt_.deadline()))};
  core::Latest<msg::ObjectState> object_;
  core::Latest<msg::WrenchCommand> wrench_;
  // The loop's own:
  core::WrenchSequencer sequencer_;
  std::vector<msg::FingerState> states_;
  std::vector<msg::FingerCommand> commands_;
  // DDS entities last: destroyed first, so no listener runs on members already gone. The states
  // of an announced finger are kept from its announcement on.
  node::Membership membership_{rt_,
                               &hand::ValidateDescriptor,
                               {.on_announce =
                                    [this](const msg::FingerDescriptor& d) {
                                      std::lock_guard lock(rt_.mutex());
                                      book_.Announce(d.finger_id);
                                    },
                                .on_remove =
                                    [this](std::uint32_t id) {
                                      std::lock_guard lock(rt_.mutex());
                                      book_.Depart(id);
                                    }}};
  // One per finger, each in the finger's partition: a finger receives its own commands only.
  std::unique_ptr<node::PerFingerWriters<msg::FingerCommand>> command_writers_;
  std::unique_ptr<transport::Writer<msg::GraspFeasibility>> feasibility_writer_;
  msg::GraspFeasibility feasibility_;
  std::unique_ptr<transport::Reader<msg::FingerState>> state_reader_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  std::unique_ptr<transport::Reader<msg::WrenchCommand>> wrench_reader_;
};

int CoordinatorNode::Impl::Run() {
  node::Log("up (%s, domain %d, %s, deadline %.4f s)",
            std::string(transport::ToString(rt_.options().backend)).c_str(),
            rt_.options().domain_id, rt_.lockstep() ? "lockstep" : "realtime", rt_.deadline());
  if (standby_.enabled()) {
    node::Log("replica %d: hot standby, writes after %u warm cycles", standby_.replica(),
              node::Standby::kWarmCycles);
  }
  while (!rt_.stopping()) {
    standby_.OnWake();
    msg::WrenchCommand wrench;
    bool fresh = false;
    {
      std::unique_lock lock(rt_.mutex());
      rt_.WaitFor(lock, standby_.IdleWait(0.05), [&] { return wrench_.fresh(); });
      fresh = wrench_.TakeFresh(&wrench);
    }
    if (!fresh) {
      ApplyMembership();
      rt_.Tick(sequencer_.done());
      continue;
    }
    Cycle(wrench);
  }
  rt_.Report(sequencer_.done());
  node::Log("stopping after %llu cycles", static_cast<unsigned long long>(rt_.loop().count()));
  return 0;
}

void CoordinatorNode::Impl::Cycle(const msg::WrenchCommand& wrench) {
  const auto action = sequencer_.OnWrench(wrench.step);
  if (action == core::WrenchSequencer::Action::kIgnore) return;
  const bool again = action == core::WrenchSequencer::Action::kAgain;
  const auto start = rt_.CycleStart();
  ApplyMembership();
  msg::ObjectState object;
  {
    std::unique_lock lock(rt_.mutex());
    if (again && object_.has() &&
        core::WrenchSequencer::Outdated(wrench.step, object_.value().step)) {
      return;
    }
    if (!again) {
      // Everything of this step, or what has come within the bound: in lockstep the stall limit
      // (a finger that dies departs at its lease and is not waited for from then on), half a
      // period in realtime (then the newest states are used).
      const double bound = rt_.lockstep() ? rt_.lockstep_stall() : 0.5 * rt_.period();
      const auto outdated = [&] {
        return object_.has() && core::WrenchSequencer::Outdated(wrench.step, object_.value().step);
      };
      const bool complete = rt_.WaitFor(lock, bound, [&] {
        return outdated() || (object_.has() && object_.value().step == wrench.step &&
                              book_.StatesComplete(wrench.step, sequencer_.first(),
                                                   std::chrono::steady_clock::now()));
      });
      // Lockstep: a wrench of a step the world has left (a coordinator started mid-run sees an
      // old one first) is not answered; the wrench of the world's step follows.
      if (rt_.lockstep() && outdated()) return;
      if (!complete && rt_.lockstep() && !rt_.stopping()) {
        rt_.counters().CountEvent("lockstep_went_on");
        node::Log(
            "step %llu: went on after %.3f s without the object state (have %llu)%s or the "
            "states of fingers:%s",
            static_cast<unsigned long long>(wrench.step), bound,
            static_cast<unsigned long long>(object_.value().step), object_.has() ? "" : " (none)",
            book_.Missing(wrench.step, std::chrono::steady_clock::now()).c_str());
      }
    }
    if (!object_.has()) return;
    object = object_.value();
    book_.Usable(wrench.step, object.step, rt_.lockstep(), &states_);
    rt_.counters().live_fingers = static_cast<std::uint32_t>(book_.size());
  }
  // A repeated step over the same fingers gets the same commands again; with another finger set
  // it is solved anew.
  if (!again || !core::WrenchSequencer::SameFingers(states_, commands_)) {
    commands_.clear();
    stage_.Step(wrench, object, states_, &commands_);
    const std::int64_t stamp = node::NowNs();
    // Every finger's writer has the node's one strength: read it once a cycle.
    const auto replica =
        commands_.empty()
            ? 0u
            : static_cast<std::uint32_t>(
                  command_writers_->For(commands_.front().finger_id).ownership_strength());
    for (auto& c : commands_) {
      c.stamp_ns = stamp;
      c.replica = replica;
    }
    feasibility_ = stage_.Feasibility();
    feasibility_.stamp_ns = stamp;
    feasibility_.replica = static_cast<std::uint32_t>(feasibility_writer_->ownership_strength());
  }
  // Every replica computes; only a warm one writes (and the strongest live one's commands act).
  // The feasibility after the commands (the world waits for those): the planner waits for it
  // before its next step in lockstep.
  if (standby_.MayWrite()) {
    // A failed write is counted (NodeDiagnostics.write_failures); the next cycle writes anew.
    for (const auto& c : commands_) (void)command_writers_->Write(c);
    (void)feasibility_writer_->Write(feasibility_);
  }
  rt_.counters().stage_rejected = stage_.rejected();
  sequencer_.Done(wrench.step);
  rt_.CycleDone(start);
  rt_.Tick(wrench.step);
}

// The stage's finger set changes on this thread only, between cycles.
void CoordinatorNode::Impl::ApplyMembership() {
  const auto [upsert, remove] = membership_.Take();
  {
    std::lock_guard lock(rt_.mutex());
    for (std::uint32_t id : remove) book_.Remove(id);
  }
  for (std::uint32_t id : remove) {
    stage_.RemoveFinger(id);
    msg::FingerCommand key;
    key.finger_id = id;
    (void)command_writers_->Dispose(key);  // counted on failure; the finger is gone anyway
  }
  for (const auto& [id, d] : upsert) {
    const bool valid = stage_.UpsertFinger(d);  // validates the descriptor
    std::lock_guard lock(rt_.mutex());
    if (!valid) {  // the stage counts its refusal (stage_rejected)
      node::Log("refused descriptor of finger %u", id);
      if (!book_.IsKnown(id)) {
        book_.ForgetUnknown(id);
        membership_.Forget(id);
      }
      continue;
    }
    if (!book_.IsKnown(id)) {
      node::Log("finger %u in (incarnation %llx on %s)", id,
                static_cast<unsigned long long>(d.incarnation), d.host.c_str());
    }
    book_.MarkKnown(id);
  }
  rt_.counters().stage_rejected = stage_.rejected();  // in the next report, before any cycle
}

CoordinatorNode::CoordinatorNode(const node::NodeOptions& o, const hand::Scenario& s,
                                 std::function<bool()> stop,
                                 std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(o, s, std::move(stop), std::move(bus))) {}
CoordinatorNode::~CoordinatorNode() = default;
int CoordinatorNode::Run() {
  return impl_->Run();
}

}  // namespace palm::nodes
