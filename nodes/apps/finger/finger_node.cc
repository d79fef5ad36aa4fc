#include "palm/nodes/finger_node.h"

#include <unistd.h>

#include <atomic>
#include <optional>
#include <random>

#include "palm/common/latest.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/stages.h"
#include "palm/plant/plant.h"
#include "palm/policy/finger_policy.h"
#include "palm/policy/membership_policy.h"
#include "palm/runtime/runtime.h"

namespace palm::nodes {
namespace {

/// A finger of palm_world: joint states and torques on palm's DDS topics.
class SimulatedPlant final : public plant::Plant {
 public:
  SimulatedPlant(node::Runtime& rt, std::uint32_t id, std::uint64_t incarnation)
      : rt_(rt), id_(id), incarnation_(incarnation) {}

  plant::Status Configure(msg::FingerDescriptor*) override {
    writer_ = rt_.Writer(node::topic::kFingerActuation, /*deadline=*/true, id_);
    return plant::Status::kOk;
  }
  plant::Status Activate(plant::Callbacks callbacks) override {
    if (!writer_) return plant::Status::kNotActive;
    reader_ = rt_.Reader(
        node::topic::kJointState,
        {.filter =
             [this](const msg::JointState& js) {
               if (js.finger_id == id_) return true;  // in its partition only its own belong
               node::Refuse(rt_.counters(),
                            "refused a joint state of finger %u in finger %u's partition",
                            js.finger_id, id_);
               return false;
             },
         // Finite and in range (checked by the runtime): the finger's (it locks itself).
         .on_valid = std::move(callbacks.on_joints),
         // Only this finger's own instance: another finger's joint states stopping (it left) are
         // not this finger's misses.
         .on_deadline_missed =
             [this](const msg::JointState* key) { return key == nullptr || key->finger_id == id_; }},
        {.finger = id_});  // its own partition: its own joint states only
    return plant::Status::kOk;
  }
  plant::Status Write(const msg::FingerActuation& a) override {
    if (!writer_) return plant::Status::kNotActive;
    msg::FingerActuation out = a;
    out.incarnation = incarnation_;  // the world takes only the holder's actuations
    // A failed write is counted by the runtime (NodeDiagnostics.write_failures).
    return writer_->Write(out) ? plant::Status::kOk : plant::Status::kTimeout;
  }
  plant::Status Deactivate() override {
    if (!writer_) return plant::Status::kNotActive;
    msg::FingerActuation key;
    key.finger_id = id_;
    const bool disposed = writer_->Dispose(key);  // a failure is counted by the runtime
    reader_.reset();
    if (!disposed) return plant::Status::kTimeout;
    return plant::Status::kOk;
  }
  plant::Health health() const override { return {}; }
  msg::FingerKind kind() const override { return msg::FingerKind::kSimulated; }
  bool senses_contact() const override { return true; }  // the world reports each contact

 private:
  node::Runtime& rt_;
  const std::uint32_t id_;
  const std::uint64_t incarnation_;
  std::unique_ptr<transport::Writer<msg::FingerActuation>> writer_;
  std::unique_ptr<transport::Reader<msg::JointState>> reader_;
};

}  // namespace

struct FingerNode::Impl {
  Impl(const FingerOptions& o, const hand::Scenario& s, std::unique_ptr<plant::Plant> p,
       std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus)
      : o_(o),
        stage_(s, o.id),
        rt_(o.node, s.time_step,
            [this, stop = std::move(stop)] { return yield_.load() || stop(); }, std::move(bus)),
        supervisor_({.safe_after = o.safe_after,
                     .lockstep = rt_.lockstep(),
                     // Realtime: the world applies an actuation for up to one deadline after
                     // its step, so the hold must begin within it (half of it here).
                     .command_timeout_s = 0.5 * rt_.deadline(),
                     .hold_time_s = o.hold_time_s,
                     .release_time_s = o.release_time_s}),
        incarnation_(core::MakeIncarnation(node::NowNs(), std::random_device{}())),
        plant_(p ? std::move(p) : std::make_unique<SimulatedPlant>(rt_, o.id, incarnation_)) {
    if (!plant_->senses_contact()) {
      const hand::FingerSpec* spec = s.Finger(o.id);
      contact_.emplace(sim::ObjectShape::FromConfig(s.world.object.shape),
                       spec != nullptr ? spec->radius : s.finger_defaults.radius, o.contact);
      object_reader_ = rt_.Reader(
          node::topic::kObjectState,
          // Non-finite and out-of-range poses are refused and counted by the runtime first.
          {.on_sample = [this](const msg::ObjectState& obj) {
            contact_->OnObject(obj, node::NowNs());
            object_step_.store(std::max(object_step_.load(), obj.step));
          }},
          {.deadline = false});
    }
    // Fencing: this process's claim on the id. Before announcing, the finger looks for another
    // live incarnation of its id on the descriptor topic (TRANSIENT_LOCAL: every live finger's is
    // delivered on match) and refuses to start if it finds one (ClaimId); while it is joining,
    // the later of two processes started together yields (core::OnOwnIdClaimed).
    claims_reader_ = rt_.Reader(
        node::topic::kFingerDescriptor,
        {.filter =
             [this](const msg::FingerDescriptor& d) {
               return d.finger_id == o_.id && d.incarnation != 0 && d.incarnation != incarnation_;
             },
         .on_valid = [this](const msg::FingerDescriptor& d) { OnOwnIdClaimed(d); }},
        {.deadline = false, .finger = o_.id});  // its own partition: its id's claims
    claims_since_ = std::chrono::steady_clock::now();
    descriptor_writer_ = rt_.Writer(node::topic::kFingerDescriptor, /*deadline=*/false, o_.id);
    state_writer_ = rt_.Writer(node::topic::kFingerState, /*deadline=*/true, o_.id);
    command_reader_ = rt_.Reader(
        node::topic::kFingerCommand,
        {.filter =
             [this](const msg::FingerCommand& c) {
               // In this finger's partition only its own commands belong.
               if (c.finger_id == o_.id) return true;
               node::Refuse(rt_.counters(), "refused a command of finger %u in finger %u's partition",
                            c.finger_id, o_.id);
               return false;
             },
         .on_sample =
             [this](const msg::FingerCommand& c) {
               supervisor_.OnCommand(c, std::chrono::steady_clock::now());
             },
         .after_sample = [this](const msg::FingerCommand&) { AnswerOrWake(); },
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
  /// On a listener thread, right after an input: the cycle's answer from the receive path when
  /// --answer-from-listener is on (no thread hand-off), else the loop is woken to give it.
  void AnswerOrWake();
  /// One cycle's answer, under cycle_mutex_. On the loop thread (not `from_listener`) it reports
  /// the diagnostics too; a listener's cycle makes no entity call beyond its writes.
  void Cycle(const core::FingerSupervisor::Decision& d, bool from_listener = false);
  void Leave();
  bool ClaimId();
  void OnOwnIdClaimed(const msg::FingerDescriptor& d);

  FingerOptions o_;
  // One cycle at a time, whichever thread gives it (the loop, or a listener answering from the
  // receive path); taken before rt_.mutex(), never while holding it.
  std::mutex cycle_mutex_;
  bool leaving_ = false;  // under cycle_mutex_: the leave sequence runs, no more answers
  bool active_ = false;   // under cycle_mutex_: the id claimed and the plant active (answers)
  // --answer-from-listener: cycles run on a listener, and inputs handed to the loop (a cycle ran).
  std::atomic<std::uint64_t> listener_answers_{0}, busy_answers_{0};
  hand::FingerStage stage_;
  std::atomic<bool> yield_{false};  // another process keeps this id: leave (exit status 1)
  bool refused_ = false;            // not started: another process held the id
  node::Runtime rt_;
  core::FingerSupervisor supervisor_;  // under rt_.mutex()
  std::uint64_t reannouncements_ = 0;
  core::StepCache<msg::FingerState> state_;
  core::StepCache<msg::FingerActuation> actuation_;
  const std::uint64_t incarnation_;
  // Under rt_.mutex(): another live incarnation of this id, as last seen.
  std::uint64_t other_incarnation_ = 0, other_logged_ = 0;
  std::string other_host_;
  std::chrono::steady_clock::time_point claims_since_, announced_at_{};
  std::unique_ptr<plant::Plant> plant_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> claims_reader_;
  std::unique_ptr<transport::Writer<msg::FingerDescriptor>> descriptor_writer_;
  std::unique_ptr<transport::Writer<msg::FingerState>> state_writer_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  // A plant without contact sensing: the estimate (under rt_.mutex()) and the object's pose.
  std::optional<hand::ContactEstimator> contact_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  // The newest object step seen: a hardware finger's state carries it (its plant counts samples
  // of its own, which are no step of the hand's), so that the coordinator, which waits for the
  // fingers' states of its wrench's step, takes this state as of the object pose it sensed after.
  std::atomic<std::uint64_t> object_step_{0};
};

int FingerNode::Impl::Run() {
  msg::FingerDescriptor descriptor = stage_.Descriptor();
  if (const plant::Status s = plant_->Configure(&descriptor); s != plant::Status::kOk) {
    node::Log("error: the plant could not be configured: %s (%s)", plant::ToString(s),
              plant_->health().why.c_str());
    return 1;
  }
  if (plant_->kind() != msg::FingerKind::kSimulated) {
    // The linkage came from the hardware: so does the workspace the coordinator plans in.
    try {
      hand::FillWorkspace(&descriptor);
    } catch (const std::exception& e) {
      node::Log("error: the hardware's linkage gives no workspace: %s", e.what());
      return 1;
    }
  }
  char host[64] = {};
  gethostname(host, sizeof host - 1);
  descriptor.host = host;
  descriptor.kind = plant_->kind();
  descriptor.stamp_ns = node::NowNs();
  descriptor.incarnation = incarnation_;
  if (!ClaimId()) return refused_ ? 1 : 0;  // refused: another process holds the id
  if (!descriptor_writer_->Write(descriptor)) {
    node::Log("error: the descriptor of finger %u could not be written", o_.id);
    return 1;
  }
  {
    std::lock_guard lock(rt_.mutex());
    supervisor_.OnAnnounced(std::chrono::steady_clock::now());
    announced_at_ = std::chrono::steady_clock::now();
  }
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
             // A hardware plant calls from its own reader thread, which must not write to the
             // plant itself: the loop answers those.
             if (plant_->kind() == msg::FingerKind::kSimulated) {
               AnswerOrWake();
             } else {
               rt_.Notify();
             }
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
  {
    std::lock_guard cycle(cycle_mutex_);
    active_ = true;
  }
  node::Log("finger %u up (%s, domain %d, deadline %.4f s, safe after %u misses%s)", o_.id,
            std::string(transport::ToString(rt_.options().backend)).c_str(),
            rt_.options().domain_id, rt_.deadline(), o_.safe_after,
            contact_ ? "; contact estimated from palm/object/state" : "");
  while (!rt_.stopping()) {
    core::FingerSupervisor::Decision d;
    bool reannounce = false;
    {
      std::unique_lock lock(rt_.mutex());
      rt_.WaitFor(lock, 0.05, [&] { return supervisor_.HasWork(); });
    }
    rt_.CheckStall();  // outside cycle_mutex_: a listener may wait for it while holding its reader
    {
      std::lock_guard cycle(cycle_mutex_);
      {
        std::unique_lock lock(rt_.mutex());
        const auto now = std::chrono::steady_clock::now();
        d = supervisor_.Decide(now);
        reannounce = supervisor_.ShouldReannounce(now);
        if (reannounce) supervisor_.OnAnnounced(now);
      }
      Cycle(d);
    }
    if (reannounce) {
      // Removed at its lease (paused, cut off) or not yet taken in: ask back in. Outside
      // cycle_mutex_ (the descriptor reaches this node's own claims reader too).
      descriptor.stamp_ns = node::NowNs();
      (void)descriptor_writer_->Write(descriptor);  // a failure is counted; the next round retries
      if (++reannouncements_ <= 3 || reannouncements_ % 100 == 0) {
        node::Log("no command for a while: announcing finger %u again (%llu times)", o_.id,
                  static_cast<unsigned long long>(reannouncements_));
      }
    }
  }
  {
    std::lock_guard cycle(cycle_mutex_);
    leaving_ = true;
  }
  Leave();
  if (o_.answer_from_listener) {
    node::Log("answers: %llu cycles on a listener, %llu inputs handed to the loop (a cycle was "
              "running)",
              static_cast<unsigned long long>(listener_answers_.load()),
              static_cast<unsigned long long>(busy_answers_.load()));
  }
  return yield_ ? 1 : 0;
}

void FingerNode::Impl::AnswerOrWake() {
  // The in-memory transport calls listeners on the writer's thread, synchronously: an answer from
  // there would run the next node's cycle inside the writer's, so its nodes are woken instead.
  if (!o_.answer_from_listener || rt_.options().backend == transport::Backend::kInMemory) {
    rt_.Notify();
    return;
  }
  // A listener never waits for a cycle: it runs on a middleware thread that may hold the reader's
  // lock and delivers every other reader's samples too, and the cycle it would wait for writes
  // through the same middleware. When the loop (or another listener) is in a cycle, the loop
  // answers this input next (the sample is stored: its wait predicate holds).
  std::unique_lock cycle(cycle_mutex_, std::try_to_lock);
  if (!cycle.owns_lock()) {
    ++busy_answers_;
    rt_.Notify();
    return;
  }
  // Not before the id is claimed and the plant active: a process refused its id (or still
  // looking for another holder) gives no answer to the commands it receives meanwhile.
  if (leaving_ || !active_ || rt_.stopping()) return;
  core::FingerSupervisor::Decision d;
  {
    std::lock_guard lock(rt_.mutex());
    if (!supervisor_.HasWork()) return;  // the loop took it first
    d = supervisor_.Decide(std::chrono::steady_clock::now());
  }
  ++listener_answers_;
  Cycle(d, /*from_listener=*/true);
}

// Waits up to kClaimWindow after the descriptor reader was made for another live incarnation of
// this id; false (with the reason on the log) when one holds it or the node must stop.
bool FingerNode::Impl::ClaimId() {
  // [s] discovery on one network takes 5-20 ms, mostly; a finger that joins must be used within a
  // second, so the window is short: a duplicate it misses yields after announcing (OnOwnIdClaimed)
  constexpr double kClaimWindow = 0.1;
  std::unique_lock lock(rt_.mutex());
  rt_.WaitUntil(lock, claims_since_ + core::Seconds(kClaimWindow),
                [&] { return other_incarnation_ != 0; });
  if (other_incarnation_ != 0) {
    node::Log("error: finger %u is already live (incarnation %llx on %s): not starting a second "
              "process with --id %u (this one: incarnation %llx)",
              o_.id, static_cast<unsigned long long>(other_incarnation_), other_host_.c_str(),
              o_.id, static_cast<unsigned long long>(incarnation_));
    refused_ = true;
    return false;
  }
  return !rt_.stopping();
}

// On the listener thread: a descriptor of this id with another incarnation.
void FingerNode::Impl::OnOwnIdClaimed(const msg::FingerDescriptor& d) {
  constexpr double kJoining = 3.0;  // [s] two processes started together see each other by then
  {
    std::lock_guard lock(rt_.mutex());
    const auto now = std::chrono::steady_clock::now();
    const double since =
        announced_at_ == std::chrono::steady_clock::time_point{} ? -1.0
                                                                 : core::ToSeconds(now - announced_at_);
    other_incarnation_ = d.incarnation;
    other_host_ = d.host;
    const auto verdict = core::OnOwnIdClaimed(incarnation_, d.incarnation, since, kJoining);
    if (verdict == core::SelfClaim::kYield && !yield_) {
      node::Log("error: finger %u is claimed by an earlier process too (incarnation %llx on %s); "
                "this one (incarnation %llx) gives the id up and leaves",
                o_.id, static_cast<unsigned long long>(d.incarnation), d.host.c_str(),
                static_cast<unsigned long long>(incarnation_));
      yield_ = true;
    } else if (verdict == core::SelfClaim::kKeep && other_logged_ != d.incarnation) {
      other_logged_ = d.incarnation;
      ++rt_.counters().rejected;
      node::Log("incarnation %llx on %s claims finger %u too: this finger (incarnation %llx) is "
                "in use and keeps running; the hand fences the other",
                static_cast<unsigned long long>(d.incarnation), d.host.c_str(), o_.id,
                static_cast<unsigned long long>(incarnation_));
    }
  }
  rt_.Notify();
}

void FingerNode::Impl::Cycle(const core::FingerSupervisor::Decision& d, bool from_listener) {
  using core::FingerPhase;
  if (d.phase_changed) {
    switch (d.phase) {
      case FingerPhase::kCommanded:
        node::Log("commands back (plant healthy): acting on them again");
        break;
      case FingerPhase::kHold:
        node::Log("commands lost (%u deadlines missed in a row): holding for %.2f s", d.misses_in_row,
                  o_.hold_time_s);
        break;
      case FingerPhase::kRelease:
        node::Log("commands still lost after %.2f s: releasing over %.2f s", o_.hold_time_s,
                  o_.release_time_s);
        break;
      case FingerPhase::kSafe:
        node::Log("going safe (plant fault: %s)", supervisor_.plant_why().c_str());
        break;
    }
  }
  const auto start = rt_.CycleStart();
  // A repeated input (the world resending a step in lockstep) gets the same answer again.
  if (d.sense) {
    if (!state_.Holds(d.joints.step)) {
      msg::FingerState s = stage_.Sense(d.joints);
      s.incarnation = incarnation_;
      s.deadline_misses_in_row = d.misses_in_row;
      if (d.phase == core::FingerPhase::kSafe) s.mode = msg::FingerMode::kSafe;
      s.stamp_ns = node::NowNs();
      state_.Put(s);
    }
    if (contact_) {
      msg::FingerState out = state_.value();
      out.step = object_step_.load();
      (void)state_writer_->Write(out);  // a failure is counted (write_failures)
    } else {
      (void)state_writer_->Write(state_.value());
    }
  }
  if (d.act) {
    if (!actuation_.Holds(d.joints.step)) {
      msg::FingerActuation a =
          d.phase == core::FingerPhase::kHold || d.phase == core::FingerPhase::kRelease
              ? stage_.Hold(d.joints, d.hold_scale)
              : stage_.Act(d.use_command ? &d.command : nullptr, d.joints);
      a.stamp_ns = node::NowNs();
      actuation_.Put(a);
    }
    // A failed write is no refused input: the simulated plant's is counted in write_failures, a
    // hardware plant's shows in its health.
    (void)plant_->Write(actuation_.value());
  }
  rt_.counters().stage_rejected = stage_.rejected();
  if (d.sense || d.act) rt_.CycleDone(start);
  if (!from_listener) rt_.TickDiagnostics(d.joints.step);  // the loop comes round every 50 ms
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
        plant_->Write(release);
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
      case core::FingerSupervisor::LeaveAction::kDeactivatePlant: plant_->Deactivate(); break;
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
