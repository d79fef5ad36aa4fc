#include "palm/nodes/finger_node.h"

#include <unistd.h>

#include <optional>
#include <random>

#include "palm/policy/finger_policy.h"
#include "palm/common/latest.h"
#include "palm/policy/membership_policy.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/stages.h"
#include "palm/runtime/id_claim.h"
#include "palm/runtime/runtime.h"
#include "palm/plant/simulated_plant.h"

namespace palm::nodes {

// Threads: the node's loop runs every cycle; listeners (and a hardware plant's reader thread) only
// store an input under rt_.mutex() and wake the loop. That one mutex guards supervisor_ and
// contact_; everything else is the loop's own.
struct FingerNode::Impl {
  Impl(const FingerOptions& o, const hand::Scenario& s, std::unique_ptr<plant::Plant> p,
       std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus)
      : o_(o),
        clock_(o.clock != nullptr ? *o.clock : steady_clock_),
        stage_(s, o.id),
        rt_(o.node, s.time_step,
            [this, stop = std::move(stop)] { return claim_.yield() || stop(); }, std::move(bus)),
        supervisor_({.safe_after = o.safe_after,
                     .lockstep = rt_.lockstep(),
                     // Realtime: the world applies an actuation for up to one deadline after
                     // its step, so the hold must begin within it (half of it here).
                     .command_timeout_s = 0.5 * rt_.deadline(),
                     .hold_time_s = o.hold_time_s,
                     .release_time_s = o.release_time_s}),
        incarnation_(core::MakeIncarnation(node::NowNs(), std::random_device{}())),
        claim_(rt_, o.id, incarnation_),
        plant_(p ? std::move(p)
                 : std::make_unique<plant::SimulatedPlant>(rt_, o.id, incarnation_)) {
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
                            "refused a command of finger %u in finger %u's partition",
                            c.finger_id, o_.id);
               return false;
             },
         .on_sample =
             [this](const msg::FingerCommand& c) {
               supervisor_.OnCommand(c, clock_.Now());
             },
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

  int Run();
  bool Announce(msg::FingerDescriptor* descriptor);
  /// One cycle's answer: the state of a new joint state, the torques of a command (or of the
  /// hold); `object_step` the newest object step (a finger that estimates its contact).
  void Cycle(const core::FingerSupervisor::Decision& d, std::uint64_t object_step);
  void Leave();

  FingerOptions o_;
  const core::SteadyClock steady_clock_;
  const core::MonotonicClock& clock_;  // the supervision's (FingerOptions::clock)
  hand::FingerStage stage_;
  node::Runtime rt_;
  core::FingerSupervisor supervisor_;  // under rt_.mutex()
  std::uint64_t reannouncements_ = 0;
  std::string plant_why_;  // the plant's fault as of the last phase change
  core::StepCache<msg::FingerState> state_;
  core::StepCache<msg::FingerActuation> actuation_;
  bool actuation_commanded_ = false;  // actuation_ answers a command (not a hold, nor safe)
  const std::uint64_t incarnation_;
  node::IdClaim claim_;
  std::unique_ptr<plant::Plant> plant_;
  std::unique_ptr<transport::Writer<msg::FingerDescriptor>> descriptor_writer_;
  std::unique_ptr<transport::Writer<msg::FingerState>> state_writer_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  // A plant without contact sensing: the estimate and the object's pose (under rt_.mutex()).
  std::optional<hand::ContactEstimator> contact_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  // The newest object step seen (under rt_.mutex()): a hardware finger's state carries it (its
  // plant counts samples of its own, which are no step of the hand's), so that the coordinator,
  // which waits for the fingers' states of its wrench's step, takes this state as of the object
  // pose it sensed after.
  std::uint64_t object_step_ = 0;
};

// Configures the plant, claims the id and announces the finger; false when it must not run.
bool FingerNode::Impl::Announce(msg::FingerDescriptor* descriptor) {
  if (const plant::Status s = plant_->Configure(descriptor); s != plant::Status::kOk) {
    node::Log("error: the plant could not be configured: %s (%s)", plant::ToString(s),
              plant_->health().why.c_str());
    return false;
  }
  if (plant_->kind() != msg::FingerKind::kSimulated) {
    // The linkage came from the hardware: so does the workspace the coordinator plans in.
    try {
      hand::FillWorkspace(descriptor);
    } catch (const std::exception& e) {
      node::Log("error: the hardware's linkage gives no workspace: %s", e.what());
      return false;
    }
  }
  char host[64] = {};
  gethostname(host, sizeof host - 1);
  descriptor->host = host;
  descriptor->process = o_.process.empty() ? o_.node.name : o_.process;
  descriptor->kind = plant_->kind();
  descriptor->stamp_ns = node::NowNs();
  descriptor->incarnation = incarnation_;
  if (!claim_.Claim()) return false;  // refused: another process holds the id
  if (!descriptor_writer_->Write(*descriptor)) {
    node::Log("error: the descriptor of finger %u could not be written", o_.id);
    return false;
  }
  claim_.OnAnnounced();
  std::lock_guard lock(rt_.mutex());
  supervisor_.OnAnnounced(clock_.Now());
  return true;
}

int FingerNode::Impl::Run() {
  msg::FingerDescriptor descriptor = stage_.Descriptor();
  if (!Announce(&descriptor)) return claim_.refused() || !rt_.stopping() ? 1 : 0;
  const plant::Status activated = plant_->Activate(
      {.on_joints =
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

void FingerNode::Impl::Cycle(const core::FingerSupervisor::Decision& d, std::uint64_t object_step) {
  using core::FingerPhase;
  if (d.phase_changed) {
    switch (d.phase) {
      case FingerPhase::kCommanded: node::Log("commands back (plant healthy): acting on them again"); break;
      case FingerPhase::kHold:
        node::Log("commands lost (%u deadlines missed in a row): holding for %.2f s", d.misses_in_row,
                  o_.hold_time_s);
        break;
      case FingerPhase::kRelease:
        node::Log("commands still lost after %.2f s: releasing over %.2f s", o_.hold_time_s,
                  o_.release_time_s);
        break;
      case FingerPhase::kSafe: node::Log("going safe (plant fault: %s)", plant_why_.c_str()); break;
    }
  }
  if (!d.sense && !d.act) return;
  const auto start = rt_.CycleStart();
  // A repeated input (the world resending a step in lockstep) gets the same answer again.
  if (d.sense) {
    if (!state_.Holds(d.joints.step)) {
      msg::FingerState s = stage_.Sense(d.joints);
      s.incarnation = incarnation_;
      s.deadline_misses_in_row = d.misses_in_row;
      if (d.phase == FingerPhase::kSafe) s.mode = msg::FingerMode::kSafe;
      s.stamp_ns = node::NowNs();
      state_.Put(s);
    }
    msg::FingerState out = state_.value();
    if (contact_) out.step = object_step;
    (void)state_writer_->Write(out);  // a failure is counted (write_failures)
  }
  if (d.act) {
    // The same step answered again only from the same input: a command that comes back within the
    // step of a hold is acted on, not answered with the hold.
    if (!actuation_.Holds(d.joints.step) || actuation_commanded_ != d.use_command) {
      msg::FingerActuation a = d.phase == FingerPhase::kHold || d.phase == FingerPhase::kRelease
                                   ? stage_.Hold(d.joints, d.hold_scale)
                                   : stage_.Act(d.use_command ? &d.command : nullptr, d.joints);
      a.stamp_ns = node::NowNs();
      actuation_.Put(a);
      actuation_commanded_ = d.use_command;
    }
    // A write the plant did not take (its link timed out, it is in fault) is a failed write,
    // counted once here; it is no refused input.
    if (plant_->Write(actuation_.value()) != plant::Status::kOk) ++rt_.counters().write_failures;
  }
  rt_.counters().stage_rejected = stage_.rejected();
  rt_.CycleDone(start);
}

void FingerNode::Impl::Leave() {
  const std::uint64_t step = state_.value().step;
  for (const auto action : core::FingerSupervisor::LeaveSequence()) {
    switch (action) {
      case core::FingerSupervisor::LeaveAction::kZeroTorque: {
        msg::FingerActuation release;
        release.finger_id = o_.id;
        release.step = step;
        release.stamp_ns = node::NowNs();
        if (plant_->Write(release) != plant::Status::kOk) ++rt_.counters().write_failures;
        break;
      }
      case core::FingerSupervisor::LeaveAction::kAnnounceLeaving: {
        msg::FingerState leaving = state_.value();
        leaving.finger_id = o_.id;
        leaving.incarnation = incarnation_;
        leaving.mode = msg::FingerMode::kLeaving;
        leaving.stamp_ns = node::NowNs();
        (void)state_writer_->Write(leaving);  // counted on failure; the disposal follows
        break;
      }
      case core::FingerSupervisor::LeaveAction::kFinalDiagnostics: rt_.Report(step); break;
      case core::FingerSupervisor::LeaveAction::kDeactivatePlant:
        if (plant_->Deactivate() != plant::Status::kOk) ++rt_.counters().write_failures;
        break;
      case core::FingerSupervisor::LeaveAction::kDisposeState: {
        msg::FingerState key;
        key.finger_id = o_.id;
        (void)state_writer_->Dispose(key);  // counted on failure; the lease ends it then
        break;
      }
      case core::FingerSupervisor::LeaveAction::kDisposeDescriptor: {
        msg::FingerDescriptor key;
        key.finger_id = o_.id;
        (void)descriptor_writer_->Dispose(key);  // counted on failure; the lease ends it then
        break;
      }
    }
  }
  node::Log("finger %u left after %llu cycles", o_.id,
            static_cast<unsigned long long>(rt_.loop().count()));
}

FingerNode::FingerNode(const FingerOptions& o, const hand::Scenario& s,
                       std::unique_ptr<plant::Plant> plant, std::function<bool()> stop,
                       std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(o, s, std::move(plant), std::move(stop), std::move(bus))) {}
FingerNode::~FingerNode() = default;
int FingerNode::Run() { return impl_->Run(); }

}  // namespace palm::nodes
