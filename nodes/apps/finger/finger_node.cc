// palm_finger's node: its construction (plant, readers, writers) and its loop.

#include "palm/nodes/finger_node.h"

#include <random>

#include "finger_node_impl.h"
#include "palm/plant/simulated_plant.h"
#include "palm/policy/membership_policy.h"

namespace palm::nodes {

FingerNode::Impl::Impl(const FingerOptions& o, const hand::Scenario& s,
                       std::unique_ptr<plant::Plant> p, std::function<bool()> stop,
                       std::shared_ptr<transport::InMemoryBus> bus)
    : o_(o),
      clock_(o.clock != nullptr ? *o.clock : steady_clock_),
      stage_(s, o.id),
      rt_(
          o.node, s.time_step, [this, stop = std::move(stop)] { return claim_.yield() || stop(); },
          std::move(bus)),
      supervisor_({.safe_after = o.safe_after,
                   .lockstep = rt_.lockstep(),
                   // Realtime: the world applies an actuation for up to one deadline after
                   // its step, so the hold must begin within it (half of it here).
                   .command_timeout_s = 0.5 * rt_.deadline(),
                   .hold_time_s = o.hold_time_s,
                   .release_time_s = o.release_time_s}),
      incarnation_(core::MakeIncarnation(node::NowNs(), std::random_device{}())),
      claim_(rt_, o.id, incarnation_),
      plant_(p ? std::move(p) : std::make_unique<plant::SimulatedPlant>(rt_, o.id, incarnation_)) {
  if (!plant_->senses_contact()) {
    const hand::FingerSpec* spec = s.Finger(o.id);
    contact_.emplace(sim::ObjectShape::FromConfig(s.world.object.shape),
                     spec != nullptr ? spec->radius : s.finger_defaults.radius, o.contact);
    object_reader_ = rt_.Reader(
        node::topic::kObjectState,
        // Non-finite and out-of-range poses are refused and counted by the runtime first.
        {.on_sample =
             [this](const msg::ObjectState& obj) {
               contact_->OnObject(obj, node::NowNs());
               object_step_ = std::max(object_step_, obj.step);
             }},
        {.deadline = false});
  }
  descriptor_writer_ = rt_.Writer(node::topic::kFingerDescriptor, /*deadline=*/false, o_.id);
  state_writer_ = rt_.Writer(node::topic::kFingerState, /*deadline=*/true, o_.id);
  command_reader_ = rt_.Reader(
      node::topic::kFingerCommand,
      {.filter =
           [this](const msg::FingerCommand& c) {
             // In this finger's partition only its own commands belong.
             if (c.finger_id == o_.id) return true;
             node::Refuse(rt_.counters(), topics::kFingerCommand, node::Refusal::kOtherPartition,
                          "refused a command of finger %u in finger %u's partition", c.finger_id,
                          o_.id);
             return false;
           },
       .on_sample = [this](const msg::FingerCommand& c) { supervisor_.OnCommand(c, clock_.Now()); },
       .on_deadline_missed =
           [this](const msg::FingerCommand* key) {
             // One event per missed period of this finger's own instance; another finger's
             // instance is not this finger's miss.
             if (key == nullptr || key->finger_id != o_.id) return false;
             supervisor_.OnCommandDeadlineMissed();
             return true;
           }},
      {.finger = o_.id});  // its own partition: its own commands only
}

int FingerNode::Impl::Run() {
  msg::FingerDescriptor descriptor = stage_.Descriptor();
  if (!Announce(&descriptor)) return claim_.refused() || !rt_.stopping() ? 1 : 0;
  const plant::Status activated =
      plant_->Activate({.on_joints =
                            [this](const msg::JointState& js) {
                              {
                                std::lock_guard lock(rt_.mutex());
                                if (contact_) {
                                  msg::JointState estimated = js;
                                  contact_->Estimate(&estimated, node::NowNs());
                                  supervisor_.OnJoints(estimated);
                                } else {
                                  supervisor_.OnJoints(js);
                                }
                              }
                              rt_.Notify();
                            },
                        .on_health =
                            [this](const plant::Health& h) {
                              {
                                std::lock_guard lock(rt_.mutex());
                                supervisor_.OnPlantHealth(h.ok, h.why);
                              }
                              rt_.Notify();
                            }});
  if (activated != plant::Status::kOk) {
    node::Log("error: the plant could not be activated: %s", plant::ToString(activated));
    return 1;
  }
  node::Log("finger %u up (%s, domain %d, deadline %.4f s, safe after %u misses%s)", o_.id,
            std::string(transport::ToString(rt_.options().backend)).c_str(),
            rt_.options().domain_id, rt_.deadline(), o_.safe_after,
            contact_ ? "; contact estimated from palm/object/state" : "");
  while (!rt_.stopping()) {
    core::FingerSupervisor::Decision d;
    bool reannounce = false;
    std::uint64_t object_step = 0;
    {
      std::unique_lock lock(rt_.mutex());
      rt_.WaitFor(lock, 0.05, [&] { return supervisor_.HasWork(); });
      const auto now = clock_.Now();
      d = supervisor_.Decide(now);
      reannounce = supervisor_.ShouldReannounce(now);
      if (reannounce) supervisor_.OnAnnounced(now);
      object_step = object_step_;
      if (d.phase_changed) plant_why_ = supervisor_.plant_why();
    }
    Cycle(d, object_step);
    rt_.Tick(d.joints.step);  // diagnostics once a second; a stall re-announces the endpoints
    if (reannounce) {
      // Removed at its lease (paused, cut off) or not yet taken in: ask back in.
      descriptor.stamp_ns = node::NowNs();
      (void)descriptor_writer_->Write(descriptor);  // a failure is counted; the next round retries
      rt_.counters().CountEvent("reannouncements");
      if (++reannouncements_ <= 3 || reannouncements_ % 100 == 0) {
        node::Log("no command for a while: announcing finger %u again (%llu times)", o_.id,
                  static_cast<unsigned long long>(reannouncements_));
      }
    }
  }
  Leave();
  return claim_.yield() ? 1 : 0;
}

FingerNode::FingerNode(const FingerOptions& o, const hand::Scenario& s,
                       std::unique_ptr<plant::Plant> plant, std::function<bool()> stop,
                       std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(o, s, std::move(plant), std::move(stop), std::move(bus))) {}
FingerNode::~FingerNode() = default;
int FingerNode::Run() {
  return impl_->Run();
}

}  // namespace palm::nodes
