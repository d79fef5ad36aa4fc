// palm_world: the simulated world as a DDS node. It learns its fingers from the descriptor topic
// (nothing lists them in advance), publishes the object state and every finger's joint state each
// step, and integrates with the torques the finger nodes send back.
//
// lockstep: step k is integrated once the actuation of step k of every live finger is in, or when
//           the deadline passes (the finger is then stepped with zero torque and the miss counted).
// realtime: steps on the wall clock; each finger's newest actuation is used while it is fresher
//           than the deadline.
// The run ends after the scenario's duration (or --steps); the world then prints the summary of
// the control issue's measures and, with --record, writes the recording.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <thread>

#include "palm/hand/recorder.h"
#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/node/node.h"
#include "palm/transport/topics.h"

namespace palm {
namespace {

using Clock = std::chrono::steady_clock;

struct Options {
  node::NodeOptions node;
  long steps = 0;               // 0: the scenario's duration
  long wait_fingers = -1;       // fingers to wait for before the first step; -1: the scenario's
  double start_timeout_s = 60;  // bound of that wait
  std::string record;           // recording file
  std::string summary;          // summary file (JSON)
};

struct LiveFinger {
  msg::FingerActuation actuation;  // newest
  bool has_actuation = false;
  bool stale = false;  // missed its actuation deadline (see CollectRealtime)
  std::chrono::steady_clock::time_point stale_at;
};

class WorldNode {
 public:
  WorldNode(Options o, hand::Scenario scenario)
      : o_(std::move(o)),
        scenario_(std::move(scenario)),
        stage_(scenario_),
        period_(o_.node.period_s > 0 ? o_.node.period_s : scenario_.time_step),
        deadline_(node::DeadlineFor(o_.node, period_)),
        deadline_steps_(static_cast<std::uint64_t>(std::ceil(deadline_ / period_))) {
    if (!o_.record.empty()) {
      csv_.open(o_.record);
      if (!csv_) throw std::runtime_error("cannot write the recording '" + o_.record + "'");
    }
    recorder_ = std::make_unique<hand::RunRecorder>(scenario_, o_.record.empty() ? nullptr : &csv_);
    participant_ = node::MakeParticipant(o_.node);
    const char* cycle = node::CycleProfile(o_.node);
    transport::EndpointOptions dl{.deadline_s = deadline_};
    transport::WriterCallbacks wcb{.on_deadline_missed = [this](const transport::StatusCount& c) {
      counters_.AddOfferedMissed(c);
    }};
    object_writer_ =
        participant_->CreateWriter<msg::ObjectState>(topics::kObjectState, cycle, wcb, dl);
    joint_writer_ =
        participant_->CreateWriter<msg::JointState>(topics::kJointState, cycle, wcb, dl);

    descriptor_reader_ = participant_->CreateReader<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile,
        {.on_data =
             [this](const msg::FingerDescriptor& d, const transport::SampleInfo&) {
               // Validated when the plant is built from it (ApplyMembership).
               inbox_.Announce(d);
               cv_.notify_all();
             },
         .on_instance_end =
             [this](const msg::FingerDescriptor& key, transport::InstanceEnd) {
               Remove(key.finger_id, "descriptor gone");
             }});
    actuation_reader_ = participant_->CreateReader<msg::FingerActuation>(
        topics::kFingerActuation, cycle,
        {.on_data =
             [this](const msg::FingerActuation& a, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               auto it = live_.find(a.finger_id);
               if (it == live_.end() || !node::AllFinite(a)) {
                 node::Refuse(counters_, "refused an actuation of finger %u: %s", a.finger_id,
                              it == live_.end() ? "no such finger" : "non-finite torque");
                 return;
               }
               if (it->second.stale) node::Log("finger %u answers again", a.finger_id);
               it->second.actuation = a;
               it->second.has_actuation = true;
               it->second.stale = false;
               cv_.notify_all();
             },
         .on_deadline_missed =
             [this](const msg::FingerActuation* key, const transport::StatusCount& c) {
               counters_.AddMissed(c);
               if (key == nullptr) return;
               std::lock_guard lock(mutex_);
               auto it = live_.find(key->finger_id);
               if (it != live_.end() && !it->second.stale) {
                 it->second.stale = true;
                 it->second.stale_at = Clock::now();
                 node::Log("finger %u stale (actuation deadline missed)", key->finger_id);
               }
             }},
        dl);
    // A finger that leaves says so in its last state (this crosses vendors, unlike disposal).
    // States and commands only feed the recording.
    state_reader_ = participant_->CreateReader<msg::FingerState>(
        topics::kFingerState, topics::kMonitorProfile,
        {.on_data = [this](const msg::FingerState& s, const transport::SampleInfo&) {
          if (s.mode == msg::FingerMode::kLeaving) {
            Remove(s.finger_id, "finger leaving");
            return;
          }
          std::lock_guard lock(mutex_);
          if (live_.count(s.finger_id) != 0 && node::AllFinite(s)) states_[s.finger_id] = s;
        }});
    command_reader_ = participant_->CreateReader<msg::FingerCommand>(
        topics::kFingerCommand, topics::kMonitorProfile,
        {.on_data = [this](const msg::FingerCommand& c, const transport::SampleInfo&) {
          std::lock_guard lock(mutex_);
          if (live_.count(c.finger_id) != 0 && node::AllFinite(c)) commands_[c.finger_id] = c;
        }});
    wrench_reader_ = participant_->CreateReader<msg::WrenchCommand>(
        topics::kWrench, cycle,
        {.on_data =
             [this](const msg::WrenchCommand& w, const transport::SampleInfo&) {
               if (!node::AllFinite(w)) {
                 node::Refuse(counters_, "refused a wrench of step %llu: non-finite values",
                              static_cast<unsigned long long>(w.step));
                 return;
               }
               std::lock_guard lock(mutex_);
               last_wrench_ = w;
               cv_.notify_all();
             }},
        dl);
    reference_reader_ = participant_->CreateReader<msg::ObjectReference>(
        topics::kObjectReference, topics::kMonitorProfile,
        {.on_data = [this](const msg::ObjectReference& r, const transport::SampleInfo&) {
          if (!node::AllFinite(r)) {
            node::Refuse(counters_, "refused a reference of step %llu: non-finite values",
                         static_cast<unsigned long long>(r.step));
            return;
          }
          std::lock_guard lock(mutex_);
          last_reference_ = r;
        }});
    // Every node's health reports, printed at the end: the run's deadline misses and loop timings
    // of the whole node set in one place.
    node_reports_reader_ = participant_->CreateReader<msg::NodeDiagnostics>(
        topics::kDiagnostics, topics::kDiagnosticsProfile,
        {.on_data = [this](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
          std::lock_guard lock(mutex_);
          node_reports_[d.node] = d;
        }});
    diagnostics_ = std::make_unique<node::Diagnostics>(*participant_, o_.node.name);
  }

  int Run() {
    const long steps =
        o_.steps > 0 ? o_.steps
                     : static_cast<long>(std::llround(scenario_.duration / scenario_.time_step));
    long wait = o_.wait_fingers;
    if (wait < 0) {
      wait = static_cast<long>(std::count_if(scenario_.fingers.begin(), scenario_.fingers.end(),
                                             [](const auto& f) { return f.join_time <= 0.0; }));
    }
    node::Log("waiting for %ld finger(s), the planner and the coordinator (%s, domain %d, %s)",
              wait, std::string(transport::ToString(o_.node.backend)).c_str(), o_.node.domain_id,
              o_.node.clock == node::Clock::kLockstep ? "lockstep" : "realtime");
    if (!WaitForStart(static_cast<std::size_t>(wait))) {
      node::Log("error: the node set did not come up within %.0f s", o_.start_timeout_s);
      return 1;
    }
    node::Log("starting: %zu finger(s), %ld steps of %.4f s, deadline %.4f s", live_.size(), steps,
              period_, deadline_);
    auto tick = Clock::now();
    auto tick_start = tick;
    for (long k = 0; k < steps && !node::StopRequested(); ++k) {
      const auto cycle_start = Clock::now();
      ApplyMembership();
      Publish();
      if (k == 0) {
        // The first step waits for the whole chain, whatever the clock: every starting finger's
        // actuation proves its commands flow before the clock starts.
        CollectLockstep(o_.start_timeout_s);
        tick = tick_start = Clock::now();
      } else if (o_.node.clock == node::Clock::kLockstep) {
        CollectLockstep(deadline_);
      } else {
        // The step integrates with the actuations answering its state. They normally come well
        // within the period; when a cycle runs late (a wake-up of any node in the chain can take
        // milliseconds on a shared machine) the simulated plant waits for them, up to the
        // deadline, rather than integrating with stale torques; the clock then catches up. Past
        // the deadline each finger's newest answer is used.
        tick += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(period_));
        const auto latest = tick + std::chrono::duration_cast<Clock::duration>(
                                       std::chrono::duration<double>(deadline_ - period_));
        if (!CollectRealtime(latest)) ++late_steps_;
        const auto now = Clock::now();
        if (now > tick) ++overrun_steps_;
        if (now > latest) {
          // More than a deadline behind the clock: the cycle cannot keep this rate. Start the
          // clock again from now rather than integrating a burst of steps with stale answers.
          tick = now;
          ++clock_restarts_;
        }
        std::this_thread::sleep_until(tick);
      }
      ApplyActuation();
      const auto integrate_start = Clock::now();
      stage_.Step();
      step_seconds_ = std::chrono::duration<double>(Clock::now() - integrate_start).count();
      Record();
      loop_.Add(std::chrono::duration<double>(Clock::now() - cycle_start).count());
      counters_.live_fingers = static_cast<std::uint32_t>(live_.size());
      diagnostics_->Tick(stage_.step(), loop_, counters_);
    }
    run_seconds_ = std::chrono::duration<double>(Clock::now() - tick_start).count();
    diagnostics_->Publish(stage_.step(), loop_, counters_);
    return Finish();
  }

 private:
  void Remove(std::uint32_t id, const char* why) {
    inbox_.Remove(id, why);
    cv_.notify_all();
  }

  bool WaitForStart(std::size_t fingers) {
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(o_.start_timeout_s));
    while (!node::StopRequested() && Clock::now() < end) {
      ApplyMembership();
      // Planner and coordinator both read the object state; each finger reads the joint state.
      if (live_.size() >= fingers && object_writer_->matched() >= 2 &&
          joint_writer_->matched() >= static_cast<int>(fingers)) {
        return true;
      }
      std::unique_lock lock(mutex_);
      cv_.wait_for(lock, std::chrono::milliseconds(20));
    }
    return false;
  }

  // Fingers join and leave between steps only.
  void ApplyMembership() {
    const auto [add, remove] = inbox_.Take();
    for (std::uint32_t id : remove) {
      stage_.RemoveFinger(id);
      std::lock_guard lock(mutex_);
      live_.erase(id);
      states_.erase(id);
      commands_.erase(id);
    }
    for (const auto& [id, d] : add) {
      std::lock_guard lock(mutex_);
      if (live_.count(id) != 0) continue;  // a re-announcement
      if (!stage_.AddFinger(d)) {
        inbox_.Forget(id);
        ++counters_.rejected;
        node::Log("refused finger %u: its descriptor does not describe a valid plant", id);
        continue;
      }
      live_[id] = LiveFinger{};
      node::Log("finger %u in (%s on %s)", id,
                d.kind == msg::FingerKind::kModBot ? "ModBot" : "simulated", d.host.c_str());
    }
  }

  // Publishes the object state and every live finger's joint state of the current step. The first
  // call of a step samples the world; a repeat (lockstep resend) sends the same samples again.
  void Publish(bool repeat = false) {
    if (!repeat) {
      published_ = Clock::now();
      object_ = stage_.Object();
      object_.stamp_ns = node::NowNs();
      joints_.clear();
      std::lock_guard lock(mutex_);
      for (const auto& [id, f] : live_) {
        joints_.push_back(stage_.Joints(id));
        joints_.back().stamp_ns = object_.stamp_ns;
      }
    }
    object_writer_->Write(object_);
    for (const auto& js : joints_) joint_writer_->Write(js);
  }

  // Lockstep: waits for the actuation of this step from every live finger. Every node answers a
  // repeated input with its cached output, so a sample lost anywhere in the chain is recovered by
  // sending this step's inputs again every `resend_s`, until `timeout_s`.
  void CollectLockstep(double timeout_s) {
    const std::uint64_t k = stage_.step();
    const double resend_s = std::max(period_, 0.002);
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(timeout_s));
    auto complete = [&] {
      if (node::StopRequested()) return true;
      // The wrench of this step is recorded with it.
      if (wrench_reader_->matched() > 0 && last_wrench_.step != k) return false;
      // A finger that joined is waited for once it has answered a first time. The first step
      // also waits until the coordinator commands every starting finger: in realtime a finger
      // answers its joint state whether or not it has a command, and the object's support ends
      // on the clock, so the clock must not start before the whole chain is closed.
      for (const auto& [id, f] : live_) {
        if (f.has_actuation && f.actuation.step != k) return false;
        if (k == 0 && (!f.has_actuation || commands_.count(id) == 0)) return false;
      }
      return true;
    };
    for (;;) {
      {
        std::unique_lock lock(mutex_);
        const auto until =
            std::min(end, Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                             std::chrono::duration<double>(resend_s)));
        if (cv_.wait_until(lock, until, complete)) {
          cycle_.Add(std::chrono::duration<double>(Clock::now() - published_).count());
          return;
        }
        if (Clock::now() >= end) break;
      }
      ++resends_;
      Publish(/*repeat=*/true);
    }
    std::lock_guard lock(mutex_);
    for (const auto& [id, f] : live_) {
      if ((f.has_actuation || k == 0) && (!f.has_actuation || f.actuation.step != k)) {
        ++lockstep_misses_;
        if (lockstep_misses_ <= 10 || lockstep_misses_ % 1000 == 0) {
          node::Log("step %llu: no actuation of finger %u within %.3f s, stepping on without it",
                    static_cast<unsigned long long>(k), id, timeout_s);
        }
      }
    }
  }

  // True when every live finger answered this step before `until`.
  bool CollectRealtime(Clock::time_point until) {
    const std::uint64_t k = stage_.step();
    std::unique_lock lock(mutex_);
    // A finger stale for a few periods more is not waited for: a killed finger would otherwise
    // hold every step for a deadline until its lease ends. One just marked stale still is: after a
    // stall of the whole machine every finger misses its deadline at once and answers within a
    // cycle of the world's next state, which should not be integrated without them. Any answer
    // makes a finger current again.
    const auto given_up = std::chrono::duration_cast<Clock::duration>(
        std::chrono::duration<double>(std::min(deadline_, std::max(4 * period_, 0.01))));
    const bool all = cv_.wait_until(lock, until, [&] {
      if (node::StopRequested()) return true;
      const auto now = Clock::now();
      for (const auto& [id, f] : live_) {
        const bool waited_for = !f.stale || now - f.stale_at < given_up;
        if (f.has_actuation && waited_for && f.actuation.step != k) return false;
      }
      return true;
    });
    if (all) cycle_.Add(std::chrono::duration<double>(Clock::now() - published_).count());
    return all;
  }

  void ApplyActuation() {
    const std::uint64_t k = stage_.step();
    std::lock_guard lock(mutex_);
    for (auto& [id, f] : live_) {
      if (!f.has_actuation) continue;
      // Realtime: an answer to one of the last deadline's worth of steps is still used. Counted in
      // steps, not seconds, so that a stall of the world itself does not age its fingers' answers.
      const bool fresh = o_.node.clock == node::Clock::kLockstep
                             ? f.actuation.step == k
                             : f.actuation.step + deadline_steps_ >= k;
      if (!fresh) continue;
      if (f.actuation.step == k) {
        ++current_actuations_;
      } else {
        ++late_actuations_;
      }
      if (!stage_.Apply(f.actuation)) ++counters_.rejected;
    }
  }

  void Record() {
    std::lock_guard lock(mutex_);
    record_states_.clear();
    record_commands_.clear();
    for (const auto& [id, s] : states_) record_states_.push_back(s);
    for (const auto& [id, c] : commands_) record_commands_.push_back(c);
    hand::StepSample sample;
    sample.object = &object_;
    sample.reference = &last_reference_;
    sample.wrench = &last_wrench_;
    sample.commands = record_commands_;
    sample.fingers = record_states_;
    sample.world = &stage_.Report();
    sample.times.world = step_seconds_;
    sample.times.levels_measured = false;  // the other levels report their own loop timings
    recorder_->Record(sample);
  }

  int Finish() {
    double p50 = 0, p99 = 0, max = 0;
    loop_.Percentiles(&p50, &p99, &max);
    node::Log(
        "step loop (publish, collect, integrate, record) p50 %.3f ms, p99 %.3f ms, max %.3f ms",
        p50 * 1e3, p99 * 1e3, max * 1e3);
    double c50 = 0, c99 = 0, cmax = 0;
    cycle_.Percentiles(&c50, &c99, &cmax);
    node::Log(
        "cycle (state out to every finger's torques in) p50 %.3f ms, p99 %.3f ms, max %.3f ms "
        "over the last %zu complete cycles",
        c50 * 1e3, c99 * 1e3, cmax * 1e3,
        static_cast<std::size_t>(
            std::min<std::uint64_t>(cycle_.count(), node::LoopStats::kWindow)));
    // One machine-readable line for benchmarks (bench/cycle_bench.py).
    std::printf(
        "{\"palm_world_timing\":{\"clock\":\"%s\",\"period_s\":%g,\"fingers\":%zu,\"steps\":%llu,"
        "\"seconds\":%.3f,\"cycle_p50_s\":%.6g,\"cycle_p99_s\":%.6g,\"cycle_max_s\":%.6g,"
        "\"complete_cycles\":%llu,\"deadline_missed\":%llu,\"past_deadline_steps\":%llu,"
        "\"clock_restarts\":%llu}}\n",
        o_.node.clock == node::Clock::kLockstep ? "lockstep" : "realtime", period_, live_.size(),
        static_cast<unsigned long long>(stage_.step()), run_seconds_, c50, c99, cmax,
        static_cast<unsigned long long>(cycle_.count()),
        static_cast<unsigned long long>(counters_.deadline_missed.load()),
        static_cast<unsigned long long>(late_steps_ + lockstep_misses_),
        static_cast<unsigned long long>(clock_restarts_));
    if (o_.node.clock == node::Clock::kRealtime) {
      node::Log(
          "realtime: %llu steps after their tick, %llu past the deadline, clock restarted "
          "%llu times; %.1f steps/s of %.1f",
          static_cast<unsigned long long>(overrun_steps_),
          static_cast<unsigned long long>(late_steps_),
          static_cast<unsigned long long>(clock_restarts_),
          static_cast<double>(stage_.step()) / std::max(1e-9, run_seconds_), 1.0 / period_);
    }
    PrintNodeReports();
    const hand::RunSummary summary = recorder_->Summarize(counters_.rejected + stage_.rejected());
    std::printf("%s\n%s\n", hand::FormatSummary(summary).c_str(),
                hand::SummaryJson(summary).c_str());
    std::fflush(stdout);
    csv_.close();
    node::Log(
        "done: %llu steps, actuations of their own step %llu, older %llu, %llu resends, "
        "%llu lockstep misses, %llu deadline misses, %llu rejected",
        static_cast<unsigned long long>(stage_.step()),
        static_cast<unsigned long long>(current_actuations_),
        static_cast<unsigned long long>(late_actuations_),
        static_cast<unsigned long long>(resends_),
        static_cast<unsigned long long>(lockstep_misses_),
        static_cast<unsigned long long>(counters_.deadline_missed.load()),
        static_cast<unsigned long long>(counters_.rejected.load()));
    return 0;
  }

  // The last health report of every other node (each reports once a second, so up to a second
  // old) and the world's own counts, as a table and one JSON line ({"palm_nodes":[...]}).
  void PrintNodeReports() {
    std::map<std::string, msg::NodeDiagnostics> reports;
    {
      std::lock_guard lock(mutex_);
      reports = node_reports_;
    }
    msg::NodeDiagnostics& own = reports[o_.node.name];
    own.node = o_.node.name;
    own.step = stage_.step();
    own.cycles = loop_.count();
    own.deadline_missed = counters_.deadline_missed.load();
    own.offered_deadline_missed = counters_.offered_deadline_missed.load();
    own.rejected_samples = counters_.rejected.load();
    own.listener_errors = participant_->listener_errors();
    own.live_fingers = static_cast<std::uint32_t>(live_.size());
    loop_.Percentiles(&own.loop_time_p50_s, &own.loop_time_p99_s, &own.loop_time_max_s);
    std::string json = "{\"palm_nodes\":[";
    node::Log("%-18s %8s %9s %9s %8s %10s %10s %10s", "node", "cycles", "missed", "offered",
              "rejected", "loop p50", "loop p99", "loop max");
    char line[512];
    for (const auto& [name, r] : reports) {
      node::Log("%-18s %8llu %9llu %9llu %8llu %8.3fms %8.3fms %8.3fms", name.c_str(),
                static_cast<unsigned long long>(r.cycles),
                static_cast<unsigned long long>(r.deadline_missed),
                static_cast<unsigned long long>(r.offered_deadline_missed),
                static_cast<unsigned long long>(r.rejected_samples), r.loop_time_p50_s * 1e3,
                r.loop_time_p99_s * 1e3, r.loop_time_max_s * 1e3);
      std::snprintf(line, sizeof line,
                    "%s{\"node\":\"%s\",\"step\":%llu,\"cycles\":%llu,\"deadline_missed\":%llu,"
                    "\"offered_deadline_missed\":%llu,\"rejected_samples\":%llu,"
                    "\"listener_errors\":%llu,\"loop_p50_s\":%.6g,\"loop_p99_s\":%.6g,"
                    "\"loop_max_s\":%.6g}",
                    json.back() == '[' ? "" : ",", name.c_str(),
                    static_cast<unsigned long long>(r.step),
                    static_cast<unsigned long long>(r.cycles),
                    static_cast<unsigned long long>(r.deadline_missed),
                    static_cast<unsigned long long>(r.offered_deadline_missed),
                    static_cast<unsigned long long>(r.rejected_samples),
                    static_cast<unsigned long long>(r.listener_errors), r.loop_time_p50_s,
                    r.loop_time_p99_s, r.loop_time_max_s);
      json += line;
    }
    std::printf("%s]}\n", json.c_str());
  }

  Options o_;
  hand::Scenario scenario_;
  hand::WorldStage stage_;
  const double period_;
  const double deadline_;
  const std::uint64_t deadline_steps_;
  std::ofstream csv_;
  std::unique_ptr<hand::RunRecorder> recorder_;

  std::mutex mutex_;
  std::condition_variable cv_;
  node::FingerInbox inbox_;
  std::map<std::uint32_t, LiveFinger> live_;
  msg::ObjectState object_;  // object state of the current step (main thread)
  msg::WrenchCommand last_wrench_;
  msg::ObjectReference last_reference_;
  std::map<std::uint32_t, msg::FingerState> states_;
  std::map<std::uint32_t, msg::FingerCommand> commands_;
  std::vector<msg::FingerState> record_states_;
  std::vector<msg::FingerCommand> record_commands_;
  node::Counters counters_;
  node::LoopStats loop_;
  std::uint64_t lockstep_misses_ = 0;
  std::uint64_t resends_ = 0;
  std::uint64_t overrun_steps_ = 0;  // realtime: steps integrated after their tick
  std::uint64_t late_steps_ = 0;     // realtime: steps whose answers missed the deadline
  std::uint64_t clock_restarts_ = 0;
  double run_seconds_ = 0.0;     // wall time from the first step's start to the end
  double step_seconds_ = 0.0;    // the last integration (WorldStage::Step) [s]
  Clock::time_point published_;  // when this step's state went out
  node::LoopStats cycle_;  // state out -> every live finger's actuation in  // realtime: the world
                           // fell a deadline behind its clock
  std::uint64_t current_actuations_ = 0;  // applied at the step whose state they answer
  std::uint64_t late_actuations_ = 0;     // realtime: an older answer applied
  std::vector<msg::JointState> joints_;   // joint states of the current step (main thread)
  std::map<std::string, msg::NodeDiagnostics> node_reports_;  // by node name
  // DDS entities last: destroyed first, so no listener runs on members already gone.
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Writer<msg::ObjectState>> object_writer_;
  std::unique_ptr<transport::Writer<msg::JointState>> joint_writer_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptor_reader_;
  std::unique_ptr<transport::Reader<msg::FingerActuation>> actuation_reader_;
  std::unique_ptr<transport::Reader<msg::FingerState>> state_reader_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  std::unique_ptr<transport::Reader<msg::WrenchCommand>> wrench_reader_;
  std::unique_ptr<transport::Reader<msg::ObjectReference>> reference_reader_;
  std::unique_ptr<transport::Reader<msg::NodeDiagnostics>> node_reports_reader_;
  std::unique_ptr<node::Diagnostics> diagnostics_;
};

int Main(int argc, char** argv) {
  Options o;
  o.node.name = "palm_world";
  node::Flags flags("palm_world",
                    "The simulated world: object and simulated fingers, the clock in lockstep.");
  flags.AddNodeOptions(&o.node);
  flags.Add("--steps", "N", "steps to run (default: the scenario's duration)",
            [&](const std::string& v) { o.steps = node::ParseInt("--steps", v); });
  flags.Add("--wait-fingers", "N",
            "fingers to wait for before the first step (default: those the scenario starts with)",
            [&](const std::string& v) { o.wait_fingers = node::ParseInt("--wait-fingers", v); });
  flags.Add(
      "--start-timeout", "SECONDS", "bound of the wait for the node set (default 60)",
      [&](const std::string& v) { o.start_timeout_s = node::ParseDouble("--start-timeout", v); });
  flags.Add("--record", "FILE", "write the recording (CSV) at the end",
            [&](const std::string& v) { o.record = v; });
  if (!flags.Parse(argc, argv)) return 0;
  node::InstallStopHandlers();
  WorldNode world(o, hand::LoadScenario(o.node.config));
  return world.Run();
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_world", [&] { return palm::Main(argc, argv); });
}
