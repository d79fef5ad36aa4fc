#include "palm/nodes/world_node.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <thread>

#include "palm/common/json.h"
#include "palm/hand/descriptor.h"
#include "palm/hand/recorder.h"
#include "palm/hand/stages.h"
#include "palm/policy/world_policy.h"
#include "palm/runtime/runtime.h"

namespace palm::nodes {

using SteadyClock = std::chrono::steady_clock;

struct WorldNode::Impl {
  Impl(const WorldOptions& o, const hand::Scenario& s, std::function<bool()> stop,
       std::shared_ptr<transport::InMemoryBus> bus)
      : o_(o),
        scenario_(s),
        stage_(scenario_),
        rt_(o.node, scenario_.time_step, std::move(stop), std::move(bus)),
        policy_{.lockstep = rt_.lockstep(), .period_s = rt_.period(), .deadline_s = rt_.deadline()},
        book_(policy_),
        ticker_(policy_) {
    if (!o_.record.empty()) {
      csv_.open(o_.record);
      if (!csv_) throw std::runtime_error("cannot write the recording '" + o_.record + "'");
    }
    recorder_ = std::make_unique<hand::RunRecorder>(scenario_, o_.record.empty() ? nullptr : &csv_);
    object_writer_ = rt_.Writer(node::topic::kObjectState);
    joint_writers_ =
        std::make_unique<node::PerFingerWriters<msg::JointState>>(rt_, node::topic::kJointState);
    actuation_reader_ = rt_.Reader(
        node::topic::kFingerActuation,
        {.on_sample =
             [this](const msg::FingerActuation& a) {
               if (!membership_.PassActuation(a)) return;  // another incarnation's
               switch (book_.OnActuation(a, SteadyClock::now())) {
                 case core::ActuationBook::Accepted::kNoSuchFinger:
                   node::Refuse(rt_.counters(), topics::kFingerActuation,
                                node::Refusal::kNoSuchFinger,
                                "refused an actuation of finger %u: no such finger", a.finger_id);
                   break;
                 case core::ActuationBook::Accepted::kAnswersAgain:
                   node::Log("finger %u answers again", a.finger_id);
                   break;
                 case core::ActuationBook::Accepted::kAccepted:
                   break;
               }
             },
         .on_deadline_missed =
             [this](const msg::FingerActuation* key) {
               if (key == nullptr) return true;
               if (!book_.IsLive(key->finger_id)) return false;  // it left: gone, not late
               // Lockstep decides nothing on a deadline: a late finger is waited for.
               if (!rt_.lockstep() && book_.OnDeadlineMissed(key->finger_id, SteadyClock::now())) {
                 node::Log("finger %u stale (actuation deadline missed)", key->finger_id);
               }
               return true;
             }});
    // A finger that leaves says so in its last state (this crosses vendors, unlike disposal).
    // States and commands otherwise only feed the recording.
    state_reader_ = rt_.Reader(
        node::topic::kFingerState,
        {.filter = [this](const msg::FingerState& st) { return membership_.PassState(st); },
         .on_sample =
             [this](const msg::FingerState& st) {
               if (book_.IsLive(st.finger_id)) {
                 states_[st.finger_id] = st;
               } else if (Unknown(st.finger_id)) {
                 node::Refuse(rt_.counters(), topics::kFingerState, node::Refusal::kNoSuchFinger,
                              "refused a finger state of finger %u: no such finger", st.finger_id);
               }
             }},
        {.deadline = false, .profile = topics::kMonitorProfile});
    command_reader_ = rt_.Reader(node::topic::kFingerCommand,
                                 {.on_sample =
                                      [this](const msg::FingerCommand& c) {
                                        if (!book_.IsLive(c.finger_id)) {
                                          if (Unknown(c.finger_id)) {
                                            node::Refuse(rt_.counters(), topics::kFingerCommand,
                                                         node::Refusal::kNoSuchFinger,
                                                         "refused a command of finger %u: no "
                                                         "such finger",
                                                         c.finger_id);
                                          }
                                          return;
                                        }
                                        commands_[c.finger_id] = c;
                                        book_.OnCommanded(c.finger_id);
                                      }},
                                 {.deadline = false, .profile = topics::kMonitorProfile});
    wrench_reader_ = rt_.Reader(
        node::topic::kWrench, {.on_sample = [this](const msg::WrenchCommand& w) { wrench_ = w; }});
    reference_reader_ =
        rt_.Reader(node::topic::kObjectReference,
                   {.on_sample = [this](const msg::ObjectReference& r) { reference_ = r; }},
                   {.deadline = false, .profile = topics::kMonitorProfile});
    // The coordinator's grasp feasibility, for the recording's reference pauses.
    feasibility_reader_ =
        rt_.Reader(node::topic::kGraspFeasibility,
                   {.on_sample = [this](const msg::GraspFeasibility& f) { feasibility_ = f; }},
                   {.deadline = false});
    // Every node's health reports, printed at the end: the run's deadline misses and loop timings
    // of the whole node set in one place.
    reports_reader_ = rt_.participant().CreateReader<msg::NodeDiagnostics>(
        topics::kDiagnostics, topics::kDiagnosticsProfile,
        {.on_data = [this](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
          std::lock_guard lock(rt_.mutex());
          reports_[d.node] = d;
        }});
  }

  int Run();
  /// Under rt_.mutex(): a sample of finger `id` names no finger of the hand (not live, not being
  /// admitted, not gone within the last second: those are in flight, not bad input).
  bool Unknown(std::uint32_t id) const {
    if (membership_.Holder(id) != 0) return false;
    auto it = gone_.find(id);
    return it == gone_.end() || SteadyClock::now() - it->second > std::chrono::seconds(1);
  }
  bool WaitForStart(std::size_t fingers);
  // The planner and the coordinator are up, by the streams only they write (the planner's wrench,
  // the coordinator's grasp feasibility), and the object state has readers enough for both: a
  // recorder or a viewer reading the object state (started first by the launcher) is neither.
  bool RolesUp() const {
    return wrench_reader_->matched() > 0 && feasibility_reader_->matched() > 0 &&
           object_writer_->matched() >= 2;
  }
  // Every live finger's joint-state writer has matched its finger's reader.
  bool EveryFingerReadsItsJoints() {
    std::vector<std::uint32_t> ids;
    {
      std::lock_guard lock(rt_.mutex());
      ids = book_.ids();
    }
    for (std::uint32_t id : ids) {
      if (joint_writers_->For(id).matched() < 1) return false;
    }
    return true;
  }
  void ApplyMembership();
  void ReportStart(std::size_t fingers, double waited_s, bool timed_out);
  /// How often the wait for the node set says what it still waits for [s].
  static constexpr double kStartReportPeriod = 5.0;
  void Publish(bool repeat);
  void CollectLockstep(double timeout_s, bool first);
  bool CollectRealtime(core::TimePoint until);
  void LogRestart(core::TimePoint tick, bool all);
  void ApplyActuation();
  void Record();
  int Finish();
  void PrintNodeReports();

  WorldOptions o_;
  hand::Scenario scenario_;
  hand::WorldStage stage_;
  node::Runtime rt_;
  core::WorldPolicySettings policy_;
  std::ofstream csv_;
  std::unique_ptr<hand::RunRecorder> recorder_;

  // Under rt_.mutex():
  core::ActuationBook book_;
  msg::WrenchCommand wrench_;
  msg::ObjectReference reference_;
  msg::GraspFeasibility feasibility_;
  std::map<std::uint32_t, msg::FingerState> states_;
  std::map<std::uint32_t, msg::FingerCommand> commands_;
  std::map<std::uint32_t, SteadyClock::time_point> gone_;  // when each finger left
  std::map<std::string, msg::NodeDiagnostics> reports_;
  // The loop's own:
  core::RealtimeTicker ticker_;
  msg::ObjectState object_;
  std::vector<msg::JointState> joints_;
  std::vector<std::uint32_t> ids_;           // the live fingers of the step (reused)
  std::vector<msg::FingerActuation> apply_;  // the actuations it applies (reused)
  hand::StepSample sample_;
  std::vector<msg::FingerState> record_states_;
  std::vector<msg::FingerCommand> record_commands_;
  msg::WrenchCommand record_wrench_;
  msg::ObjectReference record_reference_;
  msg::GraspFeasibility record_feasibility_;
  node::LoopStats cycle_;  // state out -> every live finger's actuation in
  SteadyClock::time_point published_;
  std::uint64_t lockstep_misses_ = 0, resends_ = 0;
  std::uint64_t partial_steps_ = 0;  // realtime steps integrated without a finger's answer
  std::uint64_t current_actuations_ = 0, late_actuations_ = 0;
  double run_seconds_ = 0.0, step_seconds_ = 0.0;
  // DDS entities last: destroyed first, so no listener runs on members already gone.
  // A finger that leaves is not waited for from the event on (its removal is applied between
  // steps); one announced again before that is waited for again.
  node::Membership membership_{rt_,
                               &hand::ValidateDescriptor,
                               {.on_announce =
                                    [this](const msg::FingerDescriptor& d) {
                                      std::lock_guard lock(rt_.mutex());
                                      book_.Return(d.finger_id);
                                    },
                                .on_remove =
                                    [this](std::uint32_t id) {
                                      std::lock_guard lock(rt_.mutex());
                                      book_.Depart(id);
                                    }}};
  std::unique_ptr<transport::Writer<msg::ObjectState>> object_writer_;
  // One per finger, each in the finger's partition: a finger receives its own joint states only.
  std::unique_ptr<node::PerFingerWriters<msg::JointState>> joint_writers_;
  std::unique_ptr<transport::Reader<msg::FingerActuation>> actuation_reader_;
  std::unique_ptr<transport::Reader<msg::FingerState>> state_reader_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  std::unique_ptr<transport::Reader<msg::WrenchCommand>> wrench_reader_;
  std::unique_ptr<transport::Reader<msg::ObjectReference>> reference_reader_;
  std::unique_ptr<transport::Reader<msg::GraspFeasibility>> feasibility_reader_;
  std::unique_ptr<transport::Reader<msg::NodeDiagnostics>> reports_reader_;
};

int WorldNode::Impl::Run() {
  const long steps =
      o_.steps > 0 ? o_.steps
                   : static_cast<long>(std::llround(scenario_.duration / scenario_.time_step));
  long wait = o_.wait_fingers;
  if (wait < 0) {
    wait = static_cast<long>(std::count_if(scenario_.fingers.begin(), scenario_.fingers.end(),
                                           [](const auto& f) { return f.join_time <= 0.0; }));
  }
  node::Log("waiting for %ld finger(s), the planner and the coordinator (%s, domain %d, %s)", wait,
            std::string(transport::ToString(o_.node.backend)).c_str(), o_.node.domain_id,
            rt_.lockstep() ? "lockstep" : "realtime");
  if (!WaitForStart(static_cast<std::size_t>(wait))) {
    if (rt_.stopping()) {
      node::Log("stopped while waiting for the node set, before the first step");
      return 0;
    }
    return 1;  // ReportStart said what was missing
  }
  node::Log("starting: %zu finger(s), %ld steps of %.4f s, deadline %.4f s", book_.size(), steps,
            rt_.period(), rt_.deadline());
  auto tick_start = SteadyClock::now();
  for (long k = 0; k < steps && !rt_.stopping(); ++k) {
    const auto cycle_start = rt_.CycleStart();
    ApplyMembership();
    Publish(/*repeat=*/false);
    if (k == 0) {
      // The first step waits for the whole chain, whatever the clock: every starting finger's
      // actuation and command prove the chain is closed before the clock starts.
      CollectLockstep(o_.start_timeout_s, /*first=*/true);
      tick_start = SteadyClock::now();
      ticker_.Start(tick_start);
    } else if (rt_.lockstep()) {
      CollectLockstep(rt_.lockstep_stall(), /*first=*/false);
    } else {
      // A late cycle waits for its answers up to the deadline rather than integrating with stale
      // torques; the clock then catches up (RealtimeTicker).
      const auto latest = ticker_.NextTick();
      const bool all = CollectRealtime(latest);
      const auto tick = ticker_.tick();
      const std::uint64_t restarts = ticker_.restarts();
      std::this_thread::sleep_until(ticker_.AfterCollect(SteadyClock::now(), all));
      if (ticker_.restarts() != restarts) LogRestart(tick, all);
    }
    ApplyActuation();
    const auto integrate_start = SteadyClock::now();
    stage_.Step();
    step_seconds_ = core::ToSeconds(SteadyClock::now() - integrate_start);
    Record();
    rt_.CycleDone(cycle_start);
    rt_.counters().live_fingers = static_cast<std::uint32_t>(book_.size());
    rt_.counters().stage_rejected = stage_.rejected();
    rt_.Tick(stage_.step());
  }
  run_seconds_ = core::ToSeconds(SteadyClock::now() - tick_start);
  rt_.Report(stage_.step());
  return Finish();
}

bool WorldNode::Impl::WaitForStart(std::size_t fingers) {
  const auto start = SteadyClock::now();
  const auto end = start + core::Seconds(o_.start_timeout_s);
  auto next_report = start + core::Seconds(kStartReportPeriod);
  while (!rt_.stopping() && SteadyClock::now() < end) {
    ApplyMembership();
    // Planner and coordinator up and reading the object state; each finger reads the joint state.
    if (book_.size() >= fingers && RolesUp() && EveryFingerReadsItsJoints()) {
      return true;
    }
    if (SteadyClock::now() >= next_report) {
      ReportStart(fingers, core::ToSeconds(SteadyClock::now() - start), /*timed_out=*/false);
      next_report += core::Seconds(kStartReportPeriod);
    }
    std::unique_lock lock(rt_.mutex());
    rt_.WaitFor(lock, 0.02, [] { return false; });
  }
  if (!rt_.stopping()) {
    ReportStart(fingers, core::ToSeconds(SteadyClock::now() - start), /*timed_out=*/true);
  }
  return false;
}

// What the world still waits for before its first step, what it sees, and what to check: a log
// line and one JSON line on stdout ({"palm_world_start": ...}).
void WorldNode::Impl::ReportStart(std::size_t fingers, double waited_s, bool timed_out) {
  // The fingers expected first: those the scenario starts with, by id (as many as it waits for).
  std::vector<std::uint32_t> expected;
  for (const auto& f : scenario_.fingers) {
    if (f.join_time <= 0.0) expected.push_back(f.id);
  }
  std::vector<std::uint32_t> live;
  {
    std::lock_guard lock(rt_.mutex());
    live = book_.ids();
  }
  std::vector<std::uint32_t> missing, unmatched;
  for (std::uint32_t id : expected) {
    if (std::find(live.begin(), live.end(), id) == live.end()) missing.push_back(id);
  }
  if (live.size() >= fingers) missing.clear();  // enough fingers, whichever they are
  for (std::uint32_t id : live) {
    if (joint_writers_->For(id).matched() < 1) unmatched.push_back(id);
  }
  const std::vector<transport::PeerParticipant> peers = rt_.participant().DiscoveredParticipants();
  auto seen = [&](std::string_view role) {
    return std::any_of(peers.begin(), peers.end(), [&](const transport::PeerParticipant& p) {
      return p.name.rfind(role, 0) == 0;
    });
  };
  const bool planner = seen("palm_planner"), coordinator = seen("palm_coordinator");
  const int readers = object_writer_->matched();
  std::vector<std::string> waiting;
  for (std::uint32_t id : missing) waiting.push_back("finger " + std::to_string(id));
  if (!missing.empty() && live.size() + missing.size() > fingers) {
    waiting.back() += " (" + std::to_string(fingers - live.size()) + " more of these)";
  }
  if (!planner) waiting.push_back("the planner");
  if (!coordinator) waiting.push_back("the coordinator");
  if (planner && wrench_reader_->matched() == 0) {
    waiting.push_back("the planner's wrench (its writer not matched yet)");
  }
  if (coordinator && feasibility_reader_->matched() == 0) {
    waiting.push_back("the coordinator's grasp feasibility (its writer not matched yet)");
  }
  if (planner && coordinator && readers < 2) {
    waiting.push_back("the object state's readers (" + std::to_string(readers) + " of 2 matched)");
  }
  for (std::uint32_t id : unmatched) {
    waiting.push_back("finger " + std::to_string(id) + "'s joint-state reader");
  }
  std::vector<std::string> check;
  const std::string dds(transport::ToString(o_.node.backend));
  check.push_back("every node on domain " + std::to_string(o_.node.domain_id) +
                  " (--domain); a node of another domain is not seen");
  if (o_.node.network == "loopback" || o_.node.network == "shm") {
    check.push_back("--network " + o_.node.network +
                    " reaches this host only: nodes on other hosts need default, unicast or udp");
  } else if (o_.node.network == "unicast") {
    check.push_back(
        "--network unicast: every host's address in --peers, on every host, and UDP "
        "ports from 7400 + 250 x domain open");
  } else {
    check.push_back("--network " + o_.node.network +
                    ": multicast between the hosts (else --network unicast --peers)");
  }
  if (std::getenv("ROS_DISCOVERY_SERVER") != nullptr ||
      o_.node.backend == transport::Backend::kCyclone) {
    check.push_back(
        "a Fast DDS Discovery Server (ROS_DISCOVERY_SERVER) hides Fast DDS nodes from "
        "Cyclone nodes: mixed sets need multicast or unicast peers");
  }
  if (!o_.node.security_dir.empty()) {
    check.push_back("--security: every node with an identity of the same CA, one vendor only");
  } else {
    check.push_back("--security on some nodes only: secured nodes do not talk to this one");
  }
  if (!missing.empty()) {
    check.push_back("the fingers' ids (--id) are the scenario's, each started once");
  }

  std::string seen_text;
  for (const auto& p : peers) {
    seen_text += (seen_text.empty() ? "" : ", ") + (p.name.empty() ? p.guid : p.name) + " (" +
                 p.vendor + ")";
  }
  std::string waiting_text;
  for (const auto& w : waiting) waiting_text += (waiting_text.empty() ? "" : ", ") + w;
  node::Log("%s after %.0f s for %s; sees %zu participant(s) on domain %d (%s, --network %s)%s%s",
            timed_out ? "error: the node set did not come up: still waiting" : "still waiting",
            waited_s, waiting_text.empty() ? "nothing (starting)" : waiting_text.c_str(),
            peers.size(), o_.node.domain_id, dds.c_str(), o_.node.network.c_str(),
            peers.empty() ? "" : ": ", seen_text.c_str());
  std::string check_text;
  for (const auto& c : check) check_text += "\n  - " + c;
  node::Log("check:%s", check_text.c_str());

  core::JsonWriter json;
  json.BeginObject().Key("palm_world_start").BeginObject();
  json.Field("timed_out", timed_out).Field("waited_s", waited_s);
  json.Field("domain", o_.node.domain_id).Field("dds", dds).Field("network", o_.node.network);
  json.Key("waiting_for").BeginObject();
  json.Key("fingers").BeginArray();
  for (std::uint32_t id : missing) json.Value(id);
  json.EndArray();
  json.Field("fingers_needed", fingers > live.size() ? fingers - live.size() : 0);
  json.Field("planner", !planner).Field("coordinator", !coordinator);
  json.Field("object_state_readers", readers < 2 ? 2 - readers : 0);
  json.Key("joint_state_readers").BeginArray();
  for (std::uint32_t id : unmatched) json.Value(id);
  json.EndArray().EndObject();
  json.Key("seen").BeginObject();
  json.Key("fingers").BeginArray();
  for (std::uint32_t id : live) json.Value(id);
  json.EndArray();
  json.Key("participants").BeginArray();
  for (const auto& p : peers) {
    json.BeginObject()
        .Field("name", p.name)
        .Field("vendor", p.vendor)
        .Field("guid", p.guid)
        .EndObject();
  }
  json.EndArray().EndObject();
  json.Key("check").BeginArray();
  for (const auto& c : check) json.Value(c);
  json.EndArray().EndObject().EndObject();
  std::printf("%s\n", json.str().c_str());
  std::fflush(stdout);
}

// Fingers join and leave between steps only.
void WorldNode::Impl::ApplyMembership() {
  const auto [add, remove] = membership_.Take();
  for (std::uint32_t id : remove) {
    stage_.RemoveFinger(id);
    msg::JointState key;  // its joint states end: no deadline of a gone finger's instance
    key.finger_id = id;
    (void)joint_writers_->Dispose(key);  // counted on failure (write_failures)
    std::lock_guard lock(rt_.mutex());
    book_.Leave(id);
    gone_[id] = SteadyClock::now();
    states_.erase(id);
    commands_.erase(id);
  }
  for (const auto& [id, d] : add) {
    std::lock_guard lock(rt_.mutex());
    if (book_.IsLive(id)) continue;  // a re-announcement
    if (!stage_.AddFinger(d)) {      // the stage counts its refusal (stage_rejected)
      membership_.Forget(id);
      node::Log("refused finger %u: its descriptor does not describe a valid plant", id);
      continue;
    }
    book_.Join(id);
    node::Log("finger %u in (%s on %s, incarnation %llx)", id,
              d.kind == msg::FingerKind::kSimulated ? "simulated" : "hardware", d.host.c_str(),
              static_cast<unsigned long long>(d.incarnation));
  }
  rt_.counters().stage_rejected = stage_.rejected();  // in the next report, before any step
}

// Publishes the object state and every live finger's joint state of the current step. The first
// call of a step samples the world; a repeat (lockstep resend) sends the same samples again.
void WorldNode::Impl::Publish(bool repeat) {
  if (!repeat) {
    published_ = SteadyClock::now();
    object_ = stage_.Object();
    object_.stamp_ns = node::NowNs();
    joints_.clear();
    {
      std::lock_guard lock(rt_.mutex());
      book_.Ids(&ids_);
    }
    for (std::uint32_t id : ids_) {
      joints_.push_back(stage_.Joints(id));
      joints_.back().stamp_ns = object_.stamp_ns;
    }
  }
  // A failed write is counted (NodeDiagnostics.write_failures); a lockstep step is resent.
  (void)object_writer_->Write(object_);
  for (const auto& js : joints_) (void)joint_writers_->Write(js);
}

void WorldNode::Impl::CollectLockstep(double timeout_s, bool first) {
  const std::uint64_t k = stage_.step();
  const auto start = SteadyClock::now();
  core::LockstepCollector collect(start, core::Seconds(timeout_s),
                                  core::Seconds(std::max(rt_.period(), 0.002)));
  // Read without the node's lock: the in-memory bus takes its own lock in matched() and holds it
  // while it calls this node's listeners, which take the node's lock (an inversion
  // ThreadSanitizer found).
  bool planner_matched = wrench_reader_->matched() > 0;
  // While the planner and the coordinator are there, a step waits for its answers up to the stall
  // limit: no wall-clock bound shorter than a lease changes a lockstep run. With either of them
  // gone (unmatched at its lease) the fingers get no commands for the step: the world steps on
  // without them after the deadline, and the fingers, seeing the plant move on, hold.
  const auto chain_broken = [&] { return !planner_matched || command_reader_->matched() == 0; };
  if (!first && chain_broken()) collect.Shorten(start + core::Seconds(rt_.deadline()));
  auto complete = [&] {
    // The wrench of this step is recorded with it.
    if (planner_matched && wrench_.step != k) return false;
    return book_.Complete(k, SteadyClock::now(), first);
  };
  std::unique_lock lock(rt_.mutex());
  for (;;) {
    const bool done = rt_.WaitUntil(lock, collect.WaitUntil(), complete);
    if (rt_.stopping()) return;
    switch (collect.Next(SteadyClock::now(), done)) {
      case core::LockstepCollector::Action::kIntegrate:
        cycle_.Add(core::ToSeconds(SteadyClock::now() - published_));
        return;
      case core::LockstepCollector::Action::kWait:
        continue;
      case core::LockstepCollector::Action::kResend:
        ++resends_;
        lock.unlock();
        Publish(/*repeat=*/true);
        if (!first) {
          planner_matched = wrench_reader_->matched() > 0;
          if (chain_broken()) collect.Shorten(start + core::Seconds(rt_.deadline()));
        }
        lock.lock();
        continue;
      case core::LockstepCollector::Action::kGiveUp:
        for (std::uint32_t id : book_.Missing(k, first)) {
          ++lockstep_misses_;
          if (lockstep_misses_ <= 10 || lockstep_misses_ % 1000 == 0) {
            node::Log("step %llu: no actuation of finger %u within %.3f s, stepping on without it",
                      static_cast<unsigned long long>(k), id,
                      core::ToSeconds(SteadyClock::now() - start));
          }
        }
        return;
    }
  }
}

// A restart of the realtime clock: which answers the step still lacked, or whether the world
// itself came late (the first 10, then every 100th).
void WorldNode::Impl::LogRestart(core::TimePoint tick, bool all) {
  const std::uint64_t n = ticker_.restarts();
  if (n > 10 && n % 100 != 0) return;
  const std::uint64_t k = stage_.step();
  std::string missing;
  if (!all) {
    std::lock_guard lock(rt_.mutex());
    for (std::uint32_t id : book_.Missing(k, /*first=*/false)) {
      missing += (missing.empty() ? "" : ", ") + std::to_string(id);
    }
  }
  node::Log("step %llu: the clock restarts %.1f ms after its tick (restart %llu): %s%s",
            static_cast<unsigned long long>(k), 1e3 * core::ToSeconds(SteadyClock::now() - tick),
            static_cast<unsigned long long>(n),
            all ? "every answer was in; the world itself came late" : "no answer yet of finger ",
            missing.c_str());
}

bool WorldNode::Impl::CollectRealtime(core::TimePoint until) {
  const std::uint64_t k = stage_.step();
  std::unique_lock lock(rt_.mutex());
  const auto complete = [&] { return book_.Complete(k, SteadyClock::now(), /*first=*/false); };
  // A finger that died (or stalls) while the others answered is waited for PartialWait() only
  // (half the deadline): waiting for it up to the deadline would hold every other node's samples
  // for that long, and their own deadlines (the coordinator's on finger states, the fingers' on
  // commands) would fire one after another. It keeps its newest torques (ToApply) until it is
  // stale.
  const auto partial = std::min(until, published_ + book_.PartialWait());
  bool all = rt_.WaitUntil(lock, partial, complete);
  if (!all && book_.AnyAnswered(k)) {
    ++partial_steps_;
  } else if (!all) {
    all = rt_.WaitUntil(lock, until, complete);  // nobody answered yet: this machine is late
  }
  if (all) cycle_.Add(core::ToSeconds(SteadyClock::now() - published_));
  return all;
}

void WorldNode::Impl::ApplyActuation() {
  {
    std::lock_guard lock(rt_.mutex());
    book_.ToApply(stage_.step(), &current_actuations_, &late_actuations_, &apply_);
  }
  for (const auto& a : apply_) (void)stage_.Apply(a);  // the stage counts a refusal
}

// The recording is written outside the lock the listeners need.
void WorldNode::Impl::Record() {
  {
    std::lock_guard lock(rt_.mutex());
    record_states_.clear();
    record_commands_.clear();
    for (const auto& [id, s] : states_) record_states_.push_back(s);
    for (const auto& [id, c] : commands_) record_commands_.push_back(c);
    record_wrench_ = wrench_;
    record_reference_ = reference_;
    record_feasibility_ = feasibility_;
  }
  sample_ = {};
  sample_.object = &object_;
  sample_.reference = &record_reference_;
  sample_.wrench = &record_wrench_;
  sample_.feasibility = &record_feasibility_;
  sample_.commands = record_commands_;
  sample_.fingers = record_states_;
  sample_.world = &stage_.Report();
  sample_.times.world = step_seconds_;
  sample_.times.levels_measured = false;  // the other levels report their own loop timings
  recorder_->Record(sample_);
}

int WorldNode::Impl::Finish() {
  double p50 = 0, p99 = 0, max = 0;
  rt_.loop().Percentiles(&p50, &p99, &max);
  node::Log("step loop (publish, collect, integrate, record) p50 %.3f ms, p99 %.3f ms, max %.3f ms",
            p50 * 1e3, p99 * 1e3, max * 1e3);
  double c50 = 0, c99 = 0, cmax = 0;
  cycle_.Percentiles(&c50, &c99, &cmax);
  node::Log(
      "cycle (state out to every finger's torques in) p50 %.3f ms, p99 %.3f ms, max %.3f ms over "
      "the last %zu complete cycles",
      c50 * 1e3, c99 * 1e3, cmax * 1e3,
      static_cast<std::size_t>(std::min<std::uint64_t>(cycle_.count(), node::LoopStats::kWindow)));
  const auto& c = rt_.counters();
  // One machine-readable line for benchmarks (bench/cycle_bench.py).
  core::JsonWriter timing;
  timing.BeginObject()
      .Key("palm_world_timing")
      .BeginObject()
      .Field("clock", rt_.lockstep() ? "lockstep" : "realtime")
      .Field("period_s", rt_.period())
      .Field("fingers", book_.size())
      .Field("steps", stage_.step())
      .Field("seconds", run_seconds_)
      .Field("cycle_p50_s", c50)
      .Field("cycle_p99_s", c99)
      .Field("cycle_max_s", cmax)
      .Field("complete_cycles", cycle_.count())
      .Field("deadline_missed", c.deadline_missed.load())
      .Field("past_deadline_steps", ticker_.late_steps() + lockstep_misses_)
      .Field("lockstep_misses", lockstep_misses_)
      .Field("partial_steps", partial_steps_)
      .Field("clock_restarts", ticker_.restarts());
  hand::ForEachCounter(stage_.limits(),
                       [&](const char* name, std::uint64_t v) { timing.Field(name, v); });
  timing.EndObject().EndObject();
  std::printf("%s\n", timing.str().c_str());
  if (!rt_.lockstep()) {
    node::Log(
        "realtime: %llu steps after their tick, %llu past the deadline, %llu without a finger "
        "that did not answer in time, clock restarted %llu times; %.1f steps/s of %.1f",
        static_cast<unsigned long long>(ticker_.overrun_steps()),
        static_cast<unsigned long long>(ticker_.late_steps()),
        static_cast<unsigned long long>(partial_steps_),
        static_cast<unsigned long long>(ticker_.restarts()),
        static_cast<double>(stage_.step()) / std::max(1e-9, run_seconds_), 1.0 / rt_.period());
  }
  PrintNodeReports();
  hand::RunSummary summary = recorder_->Summarize(c.rejected_total());
  summary.counters = stage_.limits();
  std::printf("%s\n%s\n", hand::FormatSummary(summary).c_str(), hand::SummaryJson(summary).c_str());
  std::fflush(stdout);
  csv_.close();
  node::Log(
      "done: %llu steps, actuations of their own step %llu, older %llu, %llu resends, %llu "
      "lockstep misses, %llu deadline misses, %llu rejected",
      static_cast<unsigned long long>(stage_.step()),
      static_cast<unsigned long long>(current_actuations_),
      static_cast<unsigned long long>(late_actuations_), static_cast<unsigned long long>(resends_),
      static_cast<unsigned long long>(lockstep_misses_),
      static_cast<unsigned long long>(c.deadline_missed.load()),
      static_cast<unsigned long long>(c.rejected_total()));
  return 0;
}

// The last health report of every other node (each reports once a second, so up to a second old)
// and the world's own counts, as a table and one JSON line ({"palm_nodes":[...]}).
void WorldNode::Impl::PrintNodeReports() {
  std::map<std::string, msg::NodeDiagnostics> reports;
  {
    std::lock_guard lock(rt_.mutex());
    reports = reports_;
  }
  reports[o_.node.name] = rt_.Health(stage_.step());
  node::Log("%-18s %8s %9s %9s %8s %10s %10s %10s", "node", "cycles", "missed", "offered",
            "rejected", "loop p50", "loop p99", "loop max");
  core::JsonWriter json;
  json.BeginObject().Key("palm_nodes").BeginArray();
  for (const auto& [name, r] : reports) {
    node::Log("%-18s %8llu %9llu %9llu %8llu %8.3fms %8.3fms %8.3fms", name.c_str(),
              static_cast<unsigned long long>(r.cycles),
              static_cast<unsigned long long>(r.deadline_missed),
              static_cast<unsigned long long>(r.offered_deadline_missed),
              static_cast<unsigned long long>(r.rejected_samples), r.loop_time_p50_s * 1e3,
              r.loop_time_p99_s * 1e3, r.loop_time_max_s * 1e3);
    json.BeginObject()
        .Field("node", name)
        .Field("step", r.step)
        .Field("cycles", r.cycles)
        .Field("deadline_missed", r.deadline_missed)
        .Field("offered_deadline_missed", r.offered_deadline_missed)
        .Field("rejected_samples", r.rejected_samples)
        .Field("listener_errors", r.listener_errors)
        .Field("incompatible_qos", r.incompatible_qos)
        .Field("loop_p50_s", r.loop_time_p50_s)
        .Field("loop_p99_s", r.loop_time_p99_s)
        .Field("loop_max_s", r.loop_time_max_s)
        .EndObject();
  }
  json.EndArray().EndObject();
  std::printf("%s\n", json.str().c_str());
}

WorldNode::WorldNode(const WorldOptions& options, const hand::Scenario& scenario,
                     std::function<bool()> stop, std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(options, scenario, std::move(stop), std::move(bus))) {}
WorldNode::~WorldNode() = default;
int WorldNode::Run() {
  return impl_->Run();
}

}  // namespace palm::nodes
