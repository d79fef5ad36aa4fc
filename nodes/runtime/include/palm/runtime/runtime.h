#pragma once

// The node runtime every palm executable uses: its participant, its topics as typed constants, the
// listener skeleton ("check, refuse and count, lock, store, notify"), counters, loop statistics,
// diagnostics and the stop request, written once. A node is then flags, wiring and a loop over the
// policies of palm_policy.

#include <condition_variable>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <mutex>

#include "palm/common/time.h"
#include "palm/policy/membership_policy.h"
#include "palm/policy/ranges.h"
#include "palm/runtime/node.h"
#include "palm/runtime/realtime.h"
#include "palm/transport/topics.h"

namespace palm::node {

/// A topic with its message type and the QoS profile of its endpoints, fixed together: a writer or
/// reader of the wrong type for a topic does not compile. `profile` null: the node's per-cycle
/// profile (reliable, or best-effort with --best-effort in realtime); `what` names a sample in log
/// lines ("refused a <what> ..."). `exclusive`: a hot-standby stream (EXCLUSIVE ownership): every
/// endpoint on it uses the ".exclusive" variant of its profile, and writers the node's --replica
/// strength.
template <class M>
struct Topic {
  const char* name;
  const char* profile;
  const char* what;    // a sample, with its article: "an actuation"
  const char* values;  // what its checked values are: "torque", "values"
  bool exclusive = false;
  // A per-finger stream (topics::IsPerFingerTopic): each finger's samples in its own partition.
  bool per_finger = false;
  // The type's own validation replaces the runtime's finite and range checks, in the filter of a
  // reader that uses the values (a finger descriptor: hand::ValidateDescriptor in Membership, NaN
  // saying "not set"; a reader of its id and incarnation only needs none).
  bool validated_by_filter = false;
};

namespace topic {
// The topic table, one entry per topic, kept as written.
// clang-format off
inline constexpr Topic<msg::ObjectState> kObjectState{topics::kObjectState, nullptr,
                                                      "an object state", "values"};
inline constexpr Topic<msg::ObjectReference> kObjectReference{topics::kObjectReference, nullptr,
                                                              "a reference", "values"};
inline constexpr Topic<msg::WrenchCommand> kWrench{topics::kWrench, nullptr, "a wrench", "values",
                                                   /*exclusive=*/true};
inline constexpr Topic<msg::FingerDescriptor> kFingerDescriptor{
    topics::kFingerDescriptor, topics::kDescriptorProfile, "a descriptor", "values",
    /*exclusive=*/false, /*per_finger=*/true, /*validated_by_filter=*/true};
inline constexpr Topic<msg::FingerCommand> kFingerCommand{topics::kFingerCommand, nullptr,
                                                          "a command", "values", /*exclusive=*/true,
                                                          /*per_finger=*/true};
inline constexpr Topic<msg::FingerState> kFingerState{topics::kFingerState, nullptr,
                                                      "a finger state", "values",
                                                      /*exclusive=*/false, /*per_finger=*/true};
inline constexpr Topic<msg::FingerActuation> kFingerActuation{
    topics::kFingerActuation, nullptr, "an actuation", "torque", /*exclusive=*/false,
    /*per_finger=*/true};
inline constexpr Topic<msg::JointState> kJointState{topics::kJointState, nullptr, "a joint state",
                                                    "values", /*exclusive=*/false,
                                                    /*per_finger=*/true};
inline constexpr Topic<msg::GraspFeasibility> kGraspFeasibility{
    topics::kGraspFeasibility, nullptr, "a grasp feasibility", "values", /*exclusive=*/true};
// clang-format on
}  // namespace topic

/// How a reader is made.
struct ReadAs {
  bool deadline = true;           // request the per-cycle DEADLINE (per-cycle streams)
  const char* profile = nullptr;  // replaces the topic's profile (e.g. topics::kMonitorProfile)
  // A per-finger topic: this finger's partition only (its own samples); -1: every finger's.
  std::int64_t finger = -1;
};

/// What a node does with a stream's samples and events.
template <class M>
struct Handlers {
  /// Runs first, on the listener thread without the node's lock, and only decides: false drops the
  /// sample (another finger's instance; a sample refused and counted with Refuse). A sample it
  /// passes is checked next (every value finite, every field in its physical range) and only then
  /// handled, by on_sample or on_valid: a filter never handles a sample itself.
  std::function<bool(const M&)> filter;
  /// A valid sample (passed by the filter, every value finite and in range), under the node's
  /// lock: it stores the sample; the node's loop is woken after when its wait's predicate holds.
  /// Listeners only store and wake: every node computes on its own loop thread.
  std::function<void(const M&)> on_sample;
  /// A valid sample, as on_sample but without the node's lock (after on_sample when both are
  /// set): for a handler that takes locks of its own (the membership's claims) or none.
  std::function<void(const M&)> on_valid;
  /// The instance with these key fields ended (not under the lock).
  std::function<void(const M& key, transport::InstanceEnd)> on_instance_end;
  /// A requested deadline missed, under the node's lock; `key` null when the instance is not
  /// known. Returns whether the miss counts: the miss of an instance the node no longer keeps (a
  /// finger that left, another finger's instance) is not a miss of this node. Without a handler
  /// every miss counts.
  std::function<bool(const M* key)> on_deadline_missed;
};

/// One node's runtime.
class Runtime {
 public:
  /// Creates the participant. `stop` says when the node must end (default: SIGINT/SIGTERM); `bus`
  /// is the in-memory bus when options.backend is kInMemory (one process, tests).
  Runtime(NodeOptions options, double period_s, std::function<bool()> stop = StopRequested,
          std::shared_ptr<transport::InMemoryBus> bus = nullptr);
  ~Runtime();

  const NodeOptions& options() const { return o_; }
  bool lockstep() const { return o_.clock == Clock::kLockstep; }
  double period() const { return period_; }
  /// What realtime scheduling this process got (nothing asked for an in-memory node).
  const RealtimeResult& realtime() const { return realtime_; }
  /// DEADLINE of the per-cycle streams [s].
  double deadline() const { return deadline_; }
  /// Lockstep: the wait for a step's inputs from a member before stepping on without them.
  double lockstep_stall() const { return std::max(kLockstepStallLimit, deadline_); }
  transport::Participant& participant() { return *participant_; }
  Counters& counters() { return counters_; }
  StreamStats& streams() { return streams_; }
  LoopStats& loop() { return loop_; }
  std::mutex& mutex() { return mutex_; }
  void Notify() { cv_.notify_all(); }
  /// True once the node must end.
  bool stopping() const { return stop_(); }

  /// Waits under `lock` until `pred` holds, the node must stop, or `until`. Returns pred's value
  /// (true as well when stopping). A listener that threw ends the node here: its exception is
  /// rethrown on this thread. While it waits, a reader's listener that stored a sample evaluates
  /// the same predicate under the same lock and wakes the waiter only when it holds: a sample that
  /// completes nothing (one finger's state of eight) costs no wake-up of the loop.
  template <class Pred>
  bool WaitUntil(std::unique_lock<std::mutex>& lock, core::TimePoint until, Pred pred) {
    auto ready = [&] {
      return stopping() || participant_->listener_errors() > listener_errors_seen_ || pred();
    };
    const Waiting previous = waiting_;
    waiting_ = {[](const void* f) { return (*static_cast<const decltype(ready)*>(f))(); }, &ready,
                previous.depth + 1};
    const bool ok = cv_.wait_until(lock, until, ready);
    waiting_ = previous;
    CheckListeners(lock);
    return ok;
  }
  template <class Pred>
  bool WaitFor(std::unique_lock<std::mutex>& lock, double seconds, Pred pred) {
    return WaitUntil(lock, std::chrono::steady_clock::now() + core::Seconds(seconds), pred);
  }

  /// A writer on `t`; offered deadline misses are counted, a QoS incompatibility is logged. A
  /// per-finger topic needs the finger whose samples it writes (`finger`, its partition): see
  /// PerFingerWriters.
  template <class M>
  std::unique_ptr<transport::Writer<M>> Writer(const Topic<M>& t, bool deadline = true,
                                               std::int64_t finger = -1) {
    if (t.per_finger && finger < 0) {
      throw std::logic_error(std::string("a writer on ") + t.name + " needs its finger's id");
    }
    transport::EndpointOptions endpoint = Endpoint(deadline, t.exclusive ? o_.replica : -1);
    if (t.per_finger)
      endpoint.partition = topics::FingerPartition(static_cast<std::uint32_t>(finger));
    auto writer = participant_->CreateWriter<M>(
        t.name, Profile(t.profile, t.exclusive),
        {.on_deadline_missed =
             [this](const transport::StatusCount& c) { counters_.AddOfferedMissed(c); },
         .on_incompatible_qos =
             [this, name = t.name](const transport::IncompatibleQos& q) {
               Incompatible("writer", name, q);
             }},
        endpoint);
    writer->CountFailuresIn(&counters_.write_failures);
    return writer;
  }

  /// A reader on `t` with the listener skeleton: filter, refuse non-finite samples (counted and
  /// logged), lock, store, notify; requested deadline misses counted. A per-cycle stream's samples
  /// that pass the filter (its own profile null) are counted per stream with their latency (the
  /// writer's source stamp, else the sample's stamp, to receipt) for the diagnostics.
  template <class M>
  std::unique_ptr<transport::Reader<M>> Reader(const Topic<M>& t, Handlers<M> h, ReadAs as = {}) {
    transport::ReaderCallbacks<M> cb;
    const bool per_cycle = t.profile == nullptr;
    cb.on_data = [this, h, t, per_cycle](const M& m, const transport::SampleInfo& info) {
      const std::int64_t received_ns = NowNs();
      counters_.received.fetch_add(1, std::memory_order_relaxed);
      if (h.filter && !h.filter(m)) return;
      if (per_cycle) {
        const std::int64_t stamp = info.source_stamp_ns > 0 ? info.source_stamp_ns : m.stamp_ns;
        std::int32_t finger = -1;
        if constexpr (requires { m.finger_id; }) finger = static_cast<std::int32_t>(m.finger_id);
        streams_.OnSample(t.name, finger,
                          stamp > 0 ? 1e-9 * static_cast<double>(received_ns - stamp)
                                    : std::numeric_limits<double>::quiet_NaN());
      }
      if (t.validated_by_filter) {
        // checked by the filter
      } else if (!AllFinite(m)) {
        if constexpr (requires { m.finger_id; }) {
          Refuse(counters_, t.name, Refusal::kNonFinite, "refused %s of finger %u: non-finite %s",
                 t.what, m.finger_id, t.values);
        } else {
          Refuse(counters_, t.name, Refusal::kNonFinite, "refused %s of step %llu: non-finite %s",
                 t.what, static_cast<unsigned long long>(m.step), t.values);
        }
        return;
      } else if (const char* field = core::FirstOutOfRange(m); field != nullptr) {
        if constexpr (requires { m.finger_id; }) {
          Refuse(counters_, t.name, Refusal::kOutOfRange,
                 "refused %s of finger %u: %s out of its physical range", t.what, m.finger_id,
                 field);
        } else {
          Refuse(counters_, t.name, Refusal::kOutOfRange,
                 "refused %s of step %llu: %s out of its physical range", t.what,
                 static_cast<unsigned long long>(m.step), field);
        }
        return;
      }
      if (h.on_valid && !h.on_sample) {
        h.on_valid(m);
        return;
      }
      if (!h.on_sample) return;
      bool wake = false;
      {
        std::lock_guard lock(mutex_);
        h.on_sample(m);
        wake = WaiterReady();
      }
      if (h.on_valid) h.on_valid(m);
      if (wake) cv_.notify_all();
    };
    if (h.on_instance_end) cb.on_instance_end = h.on_instance_end;
    cb.on_deadline_missed = [this, h, name = t.name](const M* key,
                                                     const transport::StatusCount& c) {
      bool counts = true;
      if (h.on_deadline_missed) {
        std::lock_guard lock(mutex_);
        counts = h.on_deadline_missed(key);
      }
      if (counts) {
        counters_.AddMissed(c);
        std::int32_t finger = -1;
        if constexpr (requires { key->finger_id; }) {
          if (key != nullptr) finger = static_cast<std::int32_t>(key->finger_id);
        }
        streams_.OnDeadlineMissed(name, finger, static_cast<std::uint32_t>(std::max(0, c.change)));
      }
      cv_.notify_all();
    };
    cb.on_incompatible_qos = [this, name = t.name](const transport::IncompatibleQos& q) {
      Incompatible("reader", name, q);
    };
    return participant_->CreateReader<M>(
        t.name, Profile(as.profile ? as.profile : t.profile, t.exclusive), std::move(cb),
        ReaderEndpoint(as.deadline, t.per_finger, as.finger));
  }

  /// A cycle's start: its time and the calling thread's heap allocations so far.
  struct CycleMark {
    core::TimePoint time;
    std::uint64_t allocations = 0;
  };
  /// Marks the start of a cycle (on the thread that runs it).
  CycleMark CycleStart() const;
  /// Adds a cycle's duration to the loop statistics and, in a node executable (one with the
  /// counting allocator, palm_runtime_alloc_count), its heap allocations on the cycle's thread to
  /// the totals logged at the end: the first kWarmCycles apart (first samples, a finger taken in),
  /// then the steady state's total and its most in one cycle.
  void CycleDone(const CycleMark& start);
  static constexpr std::uint64_t kWarmCycles = 100;
  /// Publishes the diagnostics when a second has passed (call from the node's loop).
  void Tick(std::uint64_t step);  // also: a stall past half the lease re-announces the endpoints
  /// Publishes the diagnostics now.
  void Report(std::uint64_t step);
  /// The node's health as last reported (the world prints its own in its table).
  msg::NodeDiagnostics Health(std::uint64_t step) const;
  /// The end-of-run report as one JSON object (written to NodeOptions::report, if set, when the
  /// runtime ends): its counters, loop times and, in a process of its own, its context switches
  /// and the cycles' heap allocations.
  std::string EndReport() const;

 private:
  std::string Profile(const char* p, bool exclusive) const {
    return std::string(p != nullptr ? p : CycleProfile(o_)) + (exclusive ? ".exclusive" : "");
  }
  transport::EndpointOptions Endpoint(bool deadline, int strength = -1) const {
    return {.deadline_s = deadline ? deadline_ : 0.0, .ownership_strength = strength};
  }
  // A reader that does not request the deadline requests none (it matches any writer's offer).
  // A reader of a per-finger topic is in its finger's partition, or in every finger's.
  transport::EndpointOptions ReaderEndpoint(bool deadline, bool per_finger,
                                            std::int64_t finger) const {
    transport::EndpointOptions e{.deadline_s = deadline ? deadline_ : -1.0};
    if (per_finger) {
      e.partition = finger >= 0 ? topics::FingerPartition(static_cast<std::uint32_t>(finger))
                                : std::string(topics::kEveryFingerPartition);
    }
    return e;
  }
  // The loop's current wait (under mutex_): its predicate, called through `call`. One thread, the
  // node's loop, waits at a time; a wait nested in another's predicate (none is) would make every
  // sample wake (depth > 1).
  struct Waiting {
    bool (*call)(const void*) = nullptr;
    const void* pred = nullptr;
    int depth = 0;
  };
  /// Under mutex_: whether a sample just stored must wake the waiter. Nobody waiting: no (the loop
  /// checks its predicate under the lock before it waits).
  bool WaiterReady() const {
    if (waiting_.depth == 0) return false;
    return waiting_.depth > 1 || waiting_.call(waiting_.pred);
  }
  // Tick()'s halves. The stall check re-announces the endpoints (entity calls that take the
  // middleware's discovery locks): on the loop thread only, never from a listener nor under a
  // lock a listener waits for (Fast DDS 2.9 deadlocked so: a listener holding its reader's lock
  // waited for discovery, the discovery thread for that reader's lock).
  void CheckStall();
  void TickDiagnostics(std::uint64_t step);
  void Incompatible(const char* side, const char* topic, const transport::IncompatibleQos& q);
  void CheckListeners(std::unique_lock<std::mutex>& lock);

  NodeOptions o_;
  RealtimeResult realtime_;
  double period_;
  double deadline_;
  std::function<bool()> stop_;
  std::mutex mutex_;
  std::condition_variable cv_;
  Waiting waiting_;  // under mutex_
  Counters counters_;
  StreamStats streams_;  // the per-cycle streams' rate and latency (NodeDiagnostics.stream_*)
  LoopStats loop_;
  // Allocations of the cycles (the cycle's thread; serialized as the cycles are).
  std::uint64_t warm_allocations_ = 0, steady_allocations_ = 0, steady_cycles_ = 0,
                most_allocations_ = 0;
  std::uint64_t listener_errors_seen_ = 0;
  core::TimePoint last_tick_{};             // the loop's previous Tick (a stall check)
  std::uint64_t peer_reannouncements_ = 0;  // ReannounceIfDue rounds (logged, the first 10)
  // DDS entities last: destroyed first.
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<Diagnostics> diagnostics_;
};

/// The writers of a per-finger topic (palm/finger/command, palm/finger/joint_state): one per
/// finger, in the finger's partition (topics::FingerPartition), made at its first sample (when the
/// finger is taken in, not in the cycle) and kept while the node runs (a finger that comes back
/// writes through it again). Thread-safe.
template <class M>
class PerFingerWriters {
 public:
  PerFingerWriters(Runtime& rt, const Topic<M>& t, bool deadline = true)
      : rt_(rt), topic_(t), deadline_(deadline) {}
  /// Writes `m` in its finger's partition; false (counted in the node's write_failures) on error.
  [[nodiscard]] bool Write(const M& m) { return For(m.finger_id).Write(m); }
  /// Disposes (and unregisters) the instance of `key`'s finger, if a writer of it was made.
  [[nodiscard]] bool Dispose(const M& key) {
    std::lock_guard lock(mutex_);
    auto it = writers_.find(key.finger_id);
    return it != writers_.end() && it->second->Dispose(key);
  }
  /// The writer of finger `id` (made now if it is not yet).
  transport::Writer<M>& For(std::uint32_t id) {
    std::lock_guard lock(mutex_);
    auto& w = writers_[id];
    if (!w) w = rt_.Writer(topic_, deadline_, id);
    return *w;
  }

 private:
  Runtime& rt_;
  const Topic<M> topic_;
  const bool deadline_;
  std::mutex mutex_;
  std::map<std::uint32_t, std::unique_ptr<transport::Writer<M>>> writers_;
};

/// The finger set's changes as the hand's nodes learn them, with one membership decision
/// (core::FingerClaims) that the world and the coordinator both take from the same events:
/// announcements on the descriptor topic (validated by the node's DescriptorCheck, then claimed by
/// their incarnation), finger states (a LEAVING state of the holder removes its finger; another
/// incarnation's states and LEAVING are refused and counted), actuations (the world: another
/// incarnation's refused and counted) and instance ends (every writer gone removes the finger; a
/// disposal, which carries no incarnation, removes it only when the holder stays silent after it).
/// The admitted changes go to a FingerInbox, which the node applies between its cycles (Take()).
class Membership {
 public:
  struct Hooks {
    /// On the listener thread after the inbox took an admitted descriptor.
    std::function<void(const msg::FingerDescriptor&)> on_announce;
    /// On the listener thread after a member was removed (it left, or DDS ended its instances):
    /// the node stops waiting for it at once; the removal itself is applied between cycles.
    std::function<void(std::uint32_t id)> on_remove;
  };
  /// The one validation of a finger descriptor (hand::ValidateDescriptor for the world and the
  /// coordinator): throws std::invalid_argument naming the bad field; such a descriptor is refused,
  /// counted, and never reaches the set.
  using DescriptorCheck = void (*)(const msg::FingerDescriptor&);
  Membership(Runtime& rt, DescriptorCheck check, Hooks hooks = {},
             core::MembershipSettings settings = {});
  FingerInbox& inbox() { return inbox_; }
  /// The changes since the last call (the fingers disposed and silent since are removed first).
  FingerInbox::Changes Take();
  /// The node refused the finger's descriptor (its stage could not use it): the id is free again.
  void Forget(std::uint32_t id);
  /// An instance of the finger (its descriptor, its state) ended.
  void OnInstanceEnd(std::uint32_t id, transport::InstanceEnd end, const char* what);
  /// The filter of a finger-state reader: false for a LEAVING state (the holder's removes its
  /// finger) and for another incarnation's state (refused and counted).
  bool PassState(const msg::FingerState& s);
  /// An actuation: false, refused and counted, when another incarnation holds its finger id.
  bool PassActuation(const msg::FingerActuation& a);
  /// The incarnation holding `id`, 0 when none.
  std::uint64_t Holder(std::uint32_t id) const;

 private:
  void Announce(const msg::FingerDescriptor& d);
  void Remove(std::uint32_t id, const char* why);
  void Removed(std::uint32_t id);

  Runtime& rt_;
  const DescriptorCheck check_;
  const Hooks hooks_;
  FingerInbox inbox_;
  mutable std::mutex mutex_;  // claims_ (taken before the inbox's)
  core::FingerClaims claims_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptors_;
};

}  // namespace palm::node
