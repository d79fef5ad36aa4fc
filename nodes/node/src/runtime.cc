#include "palm/node/runtime.h"

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "palm/hand/descriptor.h"

namespace palm::node {

Runtime::Runtime(NodeOptions options, double period_s, std::function<bool()> stop,
                 std::shared_ptr<transport::InMemoryBus> bus)
    : o_(std::move(options)),
      period_(o_.period_s > 0 ? o_.period_s : period_s),
      deadline_(DeadlineFor(o_, period_)),
      stop_(std::move(stop)) {
  if (o_.period_s > 0 && std::abs(o_.period_s - period_s) > 1e-12) {
    // The physics and every controller run at the scenario's time step: a different --period
    // would make a realtime run go at the wrong speed.
    throw std::invalid_argument("--period " + std::to_string(o_.period_s) +
                                " differs from the scenario's time_step " +
                                std::to_string(period_s) +
                                " (set time_step in the scenario instead)");
  }
  if (o_.backend != transport::Backend::kInMemory) {
    // Before the participant, so that the middleware's threads inherit the policy. An in-memory
    // node shares its process with others (tests) and leaves its scheduling alone.
    // PALM_RT_PRIORITY (0..98) replaces the default of every node started in its environment.
    const char* env = std::getenv("PALM_RT_PRIORITY");
    // A lockstep run goes as fast as its chain allows: at SCHED_FIFO it would starve the host (a
    // node starting beside it waited 4 s), so only the realtime clock asks by default.
    const int fallback = env != nullptr                 ? std::clamp(std::atoi(env), 0, 98)
                         : o_.clock == Clock::kRealtime ? DefaultRealtimePriority(o_.name)
                                                        : 0;
    const int priority = o_.rt_priority >= 0 ? o_.rt_priority : fallback;
    realtime_ = ApplyRealtime(priority);
    Log("%s", realtime_.message.c_str());
  }
  participant_ = MakeParticipant(o_, std::move(bus));
  diagnostics_ = std::make_unique<Diagnostics>(*participant_, o_.name);
}

Runtime::~Runtime() = default;

void Runtime::Incompatible(const char* side, const char* topic,
                           const transport::IncompatibleQos& q) {
  ++counters_.incompatible_qos;
  Log("a %s on %s was refused a match for incompatible QoS: %s (%d so far)", side, topic,
      q.last_policy.c_str(), q.total);
}

void Runtime::CheckListeners(std::unique_lock<std::mutex>& lock) {
  if (participant_->listener_errors() <= listener_errors_seen_) return;
  listener_errors_seen_ = participant_->listener_errors();
  lock.unlock();
  try {
    participant_->RethrowListenerError();
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("a DDS listener failed: ") + e.what());
  }
  lock.lock();
}

void Runtime::CycleDone(core::TimePoint start) {
  loop_.Add(core::ToSeconds(std::chrono::steady_clock::now() - start));
}

void Runtime::Tick(std::uint64_t step) { diagnostics_->Tick(step, loop_, counters_); }

void Runtime::Report(std::uint64_t step) { diagnostics_->Publish(step, loop_, counters_); }

msg::NodeDiagnostics Runtime::Health(std::uint64_t step) const {
  msg::NodeDiagnostics d;
  d.node = o_.name;
  d.step = step;
  d.cycles = loop_.count();
  d.deadline_missed = counters_.deadline_missed;
  d.offered_deadline_missed = counters_.offered_deadline_missed;
  d.rejected_samples = counters_.rejected_total();
  d.incompatible_qos = counters_.incompatible_qos;
  d.listener_errors = participant_->listener_errors();
  d.live_fingers = counters_.live_fingers;
  loop_.Percentiles(&d.loop_time_p50_s, &d.loop_time_p99_s, &d.loop_time_max_s);
  return d;
}

Membership::Membership(Runtime& rt, std::function<void(const msg::FingerDescriptor&)> on_announce)
    : rt_(rt) {
  descriptors_ = rt_.Reader(
      topic::kFingerDescriptor,
      {.filter =
           [this, on_announce = std::move(on_announce)](const msg::FingerDescriptor& d) {
             // One validation for every node that keeps a finger set: a descriptor out of range
             // is refused here, counted, and never reaches the set.
             try {
               hand::ValidateDescriptor(d);
             } catch (const std::invalid_argument& e) {
               Refuse(rt_.counters(), "refused a descriptor: %s", e.what());
               return false;
             }
             inbox_.Announce(d);
             if (on_announce) on_announce(d);
             rt_.Notify();
             return false;
           },
       .on_instance_end =
           [this](const msg::FingerDescriptor& key, transport::InstanceEnd) {
             Remove(key.finger_id, "descriptor gone");
           }},
      {.deadline = false});
}

void Membership::Remove(std::uint32_t id, const char* why) {
  inbox_.Remove(id, why);
  rt_.Notify();
}

bool Membership::PassState(const msg::FingerState& s) {
  if (s.mode != msg::FingerMode::kLeaving) return true;
  Remove(s.finger_id, "finger leaving");
  return false;
}

}  // namespace palm::node
