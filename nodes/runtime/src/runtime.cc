#include "palm/runtime/runtime.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "palm/common/json.h"

// Defined by the counting allocator of the node executables (nodes/runtime/src/alloc_count.cc);
// weak: a binary without it (a test linking palm_runtime) counts nothing.
extern "C" std::uint64_t palm_alloc_thread_count() __attribute__((weak));

namespace palm::node {
namespace {
bool AllocationsCounted() {
  return palm_alloc_thread_count != nullptr;
}
std::uint64_t ThreadAllocations() {
  return AllocationsCounted() ? palm_alloc_thread_count() : 0;
}
}  // namespace

Runtime::Runtime(NodeOptions options, double period_s, std::function<bool()> stop,
                 std::shared_ptr<transport::InMemoryBus> bus)
    : o_(std::move(options)),
      period_(o_.period_s > 0 ? o_.period_s : period_s),
      deadline_(DeadlineFor(o_, period_)),
      stop_(std::move(stop)) {
  if (o_.period_s > 0 && std::abs(o_.period_s - period_s) > 1e-12) {
    // The physics and every controller run at the scenario's time step: a different --period
    // would make a realtime run go at the wrong speed.
    throw std::invalid_argument(
        "--period " + std::to_string(o_.period_s) + " differs from the scenario's time_step " +
        std::to_string(period_s) + " (set time_step in the scenario instead)");
  }
  if (o_.backend != transport::Backend::kInMemory) {
    // Before the participant, so that the middleware's threads inherit the policy. An in-memory
    // node shares its process with others (tests) and leaves its scheduling alone.
    // PALM_RT_PRIORITY (0..98; -1: the default) replaces the default of every node started in its
    // environment.
    const char* env = std::getenv("PALM_RT_PRIORITY");
    // A lockstep run goes as fast as its chain allows: at SCHED_FIFO it would starve the host (a
    // node starting beside it waited 4 s), so only the realtime clock asks by default.
    const int from_env = env != nullptr ? std::clamp(std::atoi(env), -1, 98) : -1;  // -1: default
    const int fallback = from_env >= 0                  ? from_env
                         : o_.clock == Clock::kRealtime ? DefaultRealtimePriority(o_.name)
                                                        : 0;
    const int priority = o_.rt_priority >= 0 ? o_.rt_priority : fallback;
    realtime_ = ApplyRealtime(priority);
    Log("%s", realtime_.message.c_str());
    const long online = sysconf(_SC_NPROCESSORS_ONLN);
    const std::string bound =
        ApplyAffinity(ParseCpus(o_.cpus, o_.name, online > 0 ? static_cast<int>(online) : 1));
    if (!bound.empty()) Log("%s", bound.c_str());
  }
  participant_ = MakeParticipant(o_, std::move(bus));
  diagnostics_ =
      std::make_unique<Diagnostics>(*participant_, o_.name, &counters_.write_failures, &streams_);
}

Runtime::~Runtime() {
  // The node's totals over its life: deliveries and wake-ups per cycle are what the transport
  // costs. For people a log line; for machines (benchmarks, tests) the report, as JSON to
  // --report's file. An in-memory node shares its process, so its context switches are not its own.
  const std::string report = EndReport();
  const std::uint64_t cycles = loop_.count();
  const std::uint64_t received = counters_.received.load();
  Log("totals: %llu cycles, %llu samples received, %llu refused, %llu failed writes",
      static_cast<unsigned long long>(cycles), static_cast<unsigned long long>(received),
      static_cast<unsigned long long>(counters_.rejected_total()),
      static_cast<unsigned long long>(counters_.write_failures.load()));
  if (o_.report.empty()) return;
  // Written whole under another name, then renamed: a reader never sees half a report.
  const std::string partial = o_.report + ".partial";
  std::FILE* f = std::fopen(partial.c_str(), "w");
  const bool written =
      f != nullptr && std::fputs(report.c_str(), f) >= 0 && std::fputc('\n', f) != EOF;
  const bool closed = f != nullptr && std::fclose(f) == 0;
  if (!written || !closed || std::rename(partial.c_str(), o_.report.c_str()) != 0) {
    Log("error: cannot write the report to %s", o_.report.c_str());
  }
}

std::string Runtime::EndReport() const {
  const std::uint64_t cycles = loop_.count();
  const auto per_cycle = [cycles](double n) {
    return cycles > 0 ? n / static_cast<double>(cycles) : 0.0;
  };
  double p50 = 0, p99 = 0, max = 0;
  loop_.Percentiles(&p50, &p99, &max);
  core::JsonWriter j;
  j.BeginObject()
      .Field("node", o_.name)
      .Field("backend", transport::ToString(o_.backend))
      .Field("cycles", cycles)
      .Field("received", counters_.received.load())
      .Field("received_per_cycle", per_cycle(static_cast<double>(counters_.received.load())))
      .Field("rejected", counters_.rejected.load())
      .Field("stage_rejected", counters_.stage_rejected.load())
      .Field("rejected_total", counters_.rejected_total())
      .Field("write_failures", counters_.write_failures.load())
      .Field("deadline_missed", counters_.deadline_missed.load())
      .Field("offered_deadline_missed", counters_.offered_deadline_missed.load())
      .Field("incompatible_qos", counters_.incompatible_qos.load())
      .Field("listener_errors", participant_->listener_errors())
      .Field("loop_p50_s", p50)
      .Field("loop_p99_s", p99)
      .Field("loop_max_s", max);
  j.Key("refused_by").BeginObject();  // {topic: {reason: count}}
  for (const auto& [topic, reasons] : counters_.refusals()) {
    j.Key(topic).BeginObject();
    for (const auto& [why, n] : reasons) j.Field(why, n);
    j.EndObject();
  }
  j.EndObject();
  j.Key("events").BeginObject();  // the node's own events ({name: count})
  for (const auto& [name, n] : counters_.events()) j.Field(name, n);
  j.EndObject();
  if (o_.backend != transport::Backend::kInMemory) {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);  // every thread of the process, the middleware's too
    const long n = u.ru_nvcsw + u.ru_nivcsw;
    j.Field("context_switches", n)
        .Field("context_switches_per_cycle", per_cycle(static_cast<double>(n)));
    if (AllocationsCounted()) {
      j.Key("allocations")
          .BeginObject()
          .Field("warm_cycles", std::min(cycles, kWarmCycles))
          .Field("warm", warm_allocations_)
          .Field("steady_cycles", steady_cycles_)
          .Field("steady", steady_allocations_)
          .Field("steady_per_cycle", steady_cycles_ > 0 ? static_cast<double>(steady_allocations_) /
                                                              static_cast<double>(steady_cycles_)
                                                        : 0.0)
          .Field("most_in_one_cycle", most_allocations_)
          .EndObject();
    }
  }
  j.EndObject();
  return j.str();
}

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

Runtime::CycleMark Runtime::CycleStart() const {
  return {std::chrono::steady_clock::now(), ThreadAllocations()};
}

void Runtime::CycleDone(const CycleMark& start) {
  loop_.Add(core::ToSeconds(std::chrono::steady_clock::now() - start.time));
  if (!AllocationsCounted()) return;
  const std::uint64_t n = ThreadAllocations() - start.allocations;
  if (loop_.count() <= kWarmCycles) {
    warm_allocations_ += n;
    return;
  }
  steady_allocations_ += n;
  ++steady_cycles_;
  most_allocations_ = std::max(most_allocations_, n);
}

void Runtime::Tick(std::uint64_t step) {
  CheckStall();
  TickDiagnostics(step);
}

void Runtime::CheckStall() {
  // A loop that did not come round for half the participant lease (1 s in palm's profiles) was
  // stalled (a frozen process, a host stall): the peers may have removed this participant, so its
  // endpoints are announced again (see transport::Participant::Reannounce).
  const auto now = std::chrono::steady_clock::now();
  if (last_tick_ != core::TimePoint{} && now - last_tick_ > std::chrono::milliseconds(500)) {
    Log("loop stalled %.2f s: announcing this node's endpoints again",
        core::ToSeconds(now - last_tick_));
    participant_->Reannounce();
  } else if (participant_->ReannounceIfDue() && ++peer_reannouncements_ <= 10) {
    Log("endpoints announced again for peers that take this node in anew (a peer of another "
        "vendor found again, or this node back from a stall; %llu rounds)",
        static_cast<unsigned long long>(peer_reannouncements_));
  }
  last_tick_ = now;
}

void Runtime::TickDiagnostics(std::uint64_t step) {
  diagnostics_->Tick(step, loop_, counters_);
}

void Runtime::Report(std::uint64_t step) {
  diagnostics_->Publish(step, loop_, counters_);
}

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
  d.write_failures = counters_.write_failures;
  loop_.Percentiles(&d.loop_time_p50_s, &d.loop_time_p99_s, &d.loop_time_max_s);
  return d;
}

Membership::Membership(Runtime& rt, DescriptorCheck check, Hooks hooks,
                       core::MembershipSettings settings)
    : rt_(rt), check_(check), hooks_(std::move(hooks)), claims_(settings) {
  descriptors_ =
      rt_.Reader(topic::kFingerDescriptor,
                 {.filter =
                      [this](const msg::FingerDescriptor& d) {
                        // One validation for every node that keeps a finger set: a descriptor out
                        // of range is refused here, counted, and never reaches the set.
                        try {
                          check_(d);
                        } catch (const std::invalid_argument& e) {
                          Refuse(rt_.counters(), topics::kFingerDescriptor, Refusal::kBadDescriptor,
                                 "refused a descriptor: %s", e.what());
                          return false;
                        }
                        return true;
                      },
                  .on_valid = [this](const msg::FingerDescriptor& d) { Announce(d); },
                  .on_instance_end =
                      [this](const msg::FingerDescriptor& key, transport::InstanceEnd end) {
                        OnInstanceEnd(key.finger_id, end, "descriptor");
                      }},
                 {.deadline = false});
}

void Membership::Announce(const msg::FingerDescriptor& d) {
  const auto inc = static_cast<unsigned long long>(d.incarnation);
  {
    std::lock_guard lock(mutex_);
    const auto r =
        claims_.OnDescriptor(d.finger_id, d.incarnation, std::chrono::steady_clock::now());
    const auto holder = static_cast<unsigned long long>(r.holder);
    switch (r.verdict) {
      case core::FingerClaims::Announce::kNoIncarnation:
        Refuse(rt_.counters(), topics::kFingerDescriptor, Refusal::kNoIncarnation,
               "refused the descriptor of finger %u from %s: no incarnation", d.finger_id,
               d.host.c_str());
        return;
      case core::FingerClaims::Announce::kRefuse:
        Refuse(rt_.counters(), topics::kFingerDescriptor, Refusal::kIdHeld,
               "refused finger %u's descriptor of incarnation %llx (host %s): finger %u is live "
               "as incarnation %llx (heard %.3f s ago)",
               d.finger_id, inc, d.host.c_str(), d.finger_id, holder, r.holder_silent_s);
        return;
      case core::FingerClaims::Announce::kAdmit:
        Log("finger %u claimed by incarnation %llx on %s: admitted (nobody held it)", d.finger_id,
            inc, d.host.c_str());
        break;
      case core::FingerClaims::Announce::kTakeOver:
        Log("finger %u claimed by incarnation %llx on %s: admitted, its holder %llx silent for "
            "%.3f s",
            d.finger_id, inc, d.host.c_str(), holder, r.holder_silent_s);
        break;
      case core::FingerClaims::Announce::kRefresh:
        break;
    }
    inbox_.Announce(d);
  }
  if (hooks_.on_announce) hooks_.on_announce(d);
  rt_.Notify();
}

FingerInbox::Changes Membership::Take() {
  {
    std::lock_guard lock(mutex_);
    for (std::uint32_t id : claims_.Expire(std::chrono::steady_clock::now())) {
      inbox_.Remove(id, "disposed, and its incarnation silent since");
    }
  }
  return inbox_.Take();
}

void Membership::Forget(std::uint32_t id) {
  std::lock_guard lock(mutex_);
  claims_.Forget(id);
  inbox_.Forget(id);
}

void Membership::OnInstanceEnd(std::uint32_t id, transport::InstanceEnd end, const char* what) {
  bool removed = false;
  {
    std::lock_guard lock(mutex_);
    if (end == transport::InstanceEnd::kNoWriters) {
      if (!claims_.OnNoWriters(id)) return;
      removed = inbox_.Remove(id, (std::string(what) + " gone (no writer left)").c_str());
    } else {
      // Disposal carries no incarnation: a refused duplicate that leaves disposes the same
      // instance as the holder. The holder keeps the id while it is heard.
      if (!claims_.OnDisposed(id, std::chrono::steady_clock::now())) return;
      Log("finger %u: its %s was disposed; incarnation %llx keeps the id while it is heard", id,
          what, static_cast<unsigned long long>(claims_.Holder(id)));
      return;
    }
  }
  if (removed) {
    Removed(id);
  } else {
    rt_.Notify();
  }
}

void Membership::Remove(std::uint32_t id, const char* why) {
  if (inbox_.Remove(id, why)) {
    Removed(id);
  } else {
    rt_.Notify();
  }
}

void Membership::Removed(std::uint32_t id) {
  if (hooks_.on_remove) hooks_.on_remove(id);
  rt_.Notify();
}

bool Membership::PassState(const msg::FingerState& s) {
  const bool leaving = s.mode == msg::FingerMode::kLeaving;
  core::FingerClaims::Sample r;
  std::uint64_t holder = 0;
  {
    std::lock_guard lock(mutex_);
    r = claims_.OnSample(s.finger_id, s.incarnation, leaving, std::chrono::steady_clock::now());
    holder = claims_.Holder(s.finger_id);
  }
  switch (r) {
    case core::FingerClaims::Sample::kPass:
      return true;
    case core::FingerClaims::Sample::kNotMember:
      return !leaving;
    case core::FingerClaims::Sample::kLeave:
      Remove(s.finger_id, "finger leaving");
      return false;
    case core::FingerClaims::Sample::kOtherIncarnation:
      if (leaving) {
        Refuse(rt_.counters(), topics::kFingerState, Refusal::kOtherIncarnation,
               "refused a LEAVING state of finger %u from incarnation %llx: finger %u is held by "
               "incarnation %llx, which stays",
               s.finger_id, static_cast<unsigned long long>(s.incarnation), s.finger_id,
               static_cast<unsigned long long>(holder));
      } else {
        Refuse(rt_.counters(), topics::kFingerState, Refusal::kOtherIncarnation,
               "refused a state of finger %u from incarnation %llx: finger %u is held by "
               "incarnation %llx",
               s.finger_id, static_cast<unsigned long long>(s.incarnation), s.finger_id,
               static_cast<unsigned long long>(holder));
      }
      return false;
  }
  return false;
}

bool Membership::PassActuation(const msg::FingerActuation& a) {
  core::FingerClaims::Sample r;
  std::uint64_t holder = 0;
  {
    std::lock_guard lock(mutex_);
    r = claims_.OnSample(a.finger_id, a.incarnation, false, std::chrono::steady_clock::now());
    holder = claims_.Holder(a.finger_id);
  }
  if (r != core::FingerClaims::Sample::kOtherIncarnation) return true;
  Refuse(rt_.counters(), topics::kFingerActuation, Refusal::kOtherIncarnation,
         "refused an actuation of finger %u from incarnation %llx: finger %u is held by "
         "incarnation %llx",
         a.finger_id, static_cast<unsigned long long>(a.incarnation), a.finger_id,
         static_cast<unsigned long long>(holder));
  return false;
}

std::uint64_t Membership::Holder(std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  return claims_.Holder(id);
}

}  // namespace palm::node
