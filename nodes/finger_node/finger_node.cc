// palm_finger --id N: one finger, one process, one DDS participant. It announces itself on the
// descriptor topic, reports its state from each joint state of its plant, and turns the
// coordinator's endpoint force into joint torques (bounded Newton, then PD).
//
// Its plant sits behind the Plant seam below: today the simulated world over DDS (joint states
// in, torques out on palm's topics); a real ModBot over the serial bridge takes the same place.
//
// Safety: when the command stream misses its deadline `--safe-after` times in a row, the finger
// goes safe on its own (zero force, backing away from the object) until commands come back. On
// SIGTERM it releases (zero torque), says it is leaving, disposes its instances and exits.

#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>

#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/node/node.h"
#include "palm/transport/topics.h"

namespace palm {
namespace {

using Clock = std::chrono::steady_clock;

/// The finger's plant: where joint states come from and torques go to.
class Plant {
 public:
  virtual ~Plant() = default;
  /// Starts delivering joint states (from any thread) to `on_joints`.
  virtual void Start(std::function<void(const msg::JointState&)> on_joints) = 0;
  /// Sends torques; false on failure (never throws).
  virtual bool Send(const msg::FingerActuation& actuation) = 0;
  /// Releases the plant for shutdown (the last torques sent are zero).
  virtual void Stop() = 0;
  virtual msg::FingerKind kind() const = 0;
};

/// A finger of palm_world: joint states and torques on palm's DDS topics.
class SimulatedPlant final : public Plant {
 public:
  SimulatedPlant(transport::Participant& p, const node::NodeOptions& o, std::uint32_t id,
                 double deadline_s, node::Counters& counters)
      : p_(p), o_(o), id_(id), deadline_s_(deadline_s), counters_(counters) {
    writer_ = p_.CreateWriter<msg::FingerActuation>(
        topics::kFingerActuation, node::CycleProfile(o_),
        {.on_deadline_missed =
             [this](const transport::StatusCount& c) { counters_.AddOfferedMissed(c); }},
        {.deadline_s = deadline_s_});
  }

  void Start(std::function<void(const msg::JointState&)> on_joints) override {
    reader_ = p_.CreateReader<msg::JointState>(
        topics::kJointState, node::CycleProfile(o_),
        {.on_data =
             [this, on_joints = std::move(on_joints)](const msg::JointState& js,
                                                      const transport::SampleInfo&) {
               if (js.finger_id != id_) return;  // another finger's instance
               if (!node::AllFinite(js)) {
                 node::Refuse(counters_, "refused a joint state of step %llu: non-finite values",
                              static_cast<unsigned long long>(js.step));
                 return;
               }
               on_joints(js);
             }},
        {.deadline_s = deadline_s_});
  }

  bool Send(const msg::FingerActuation& a) override { return writer_->Write(a); }

  void Stop() override {
    msg::FingerActuation key;
    key.finger_id = id_;
    writer_->Dispose(key);
    reader_.reset();
  }

  msg::FingerKind kind() const override { return msg::FingerKind::kSimulated; }

 private:
  transport::Participant& p_;
  const node::NodeOptions& o_;
  const std::uint32_t id_;
  const double deadline_s_;
  node::Counters& counters_;
  std::unique_ptr<transport::Writer<msg::FingerActuation>> writer_;
  std::unique_ptr<transport::Reader<msg::JointState>> reader_;
};

struct Options {
  node::NodeOptions node;
  long id = -1;
  long safe_after = 3;  // missed command deadlines in a row before going safe
};

class FingerNode {
 public:
  FingerNode(Options o, const hand::Scenario& scenario)
      : o_(std::move(o)),
        id_(static_cast<std::uint32_t>(o_.id)),
        stage_(scenario, id_),
        period_(o_.node.period_s > 0 ? o_.node.period_s : scenario.time_step),
        deadline_(node::DeadlineFor(o_.node, period_)) {
    participant_ = node::MakeParticipant(o_.node);
    plant_ = std::make_unique<SimulatedPlant>(*participant_, o_.node, id_, deadline_, counters_);
    const char* cycle = node::CycleProfile(o_.node);
    const transport::EndpointOptions dl{.deadline_s = deadline_};
    descriptor_writer_ = participant_->CreateWriter<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile);
    state_writer_ =
        participant_->CreateWriter<msg::FingerState>(topics::kFingerState, cycle, {}, dl);
    command_reader_ = participant_->CreateReader<msg::FingerCommand>(
        topics::kFingerCommand, cycle,
        {.on_data =
             [this](const msg::FingerCommand& c, const transport::SampleInfo&) {
               if (c.finger_id != id_) return;
               std::lock_guard lock(mutex_);
               if (!node::AllFinite(c)) {
                 node::Refuse(counters_, "refused a command of step %llu: non-finite values",
                              static_cast<unsigned long long>(c.step));
                 return;
               }
               command_ = c;
               has_command_ = fresh_command_ = true;
               misses_in_row_ = 0;
               cv_.notify_all();
             },
         .on_deadline_missed =
             [this](const msg::FingerCommand* key, const transport::StatusCount& c) {
               if (key == nullptr || key->finger_id != id_) return;  // not our instance
               std::lock_guard lock(mutex_);
               counters_.AddMissed(c);
               ++misses_in_row_;  // one event per missed period of this instance
               cv_.notify_all();
             }},
        dl);
    diagnostics_ = std::make_unique<node::Diagnostics>(*participant_, o_.node.name);
  }

  int Run() {
    msg::FingerDescriptor d = stage_.Descriptor();
    char host[64] = {};
    gethostname(host, sizeof host - 1);
    d.host = host;
    d.kind = plant_->kind();
    d.stamp_ns = node::NowNs();
    descriptor_writer_->Write(d);
    plant_->Start([this](const msg::JointState& js) {
      std::lock_guard lock(mutex_);
      joints_ = js;
      has_joints_ = fresh_joints_ = true;
      cv_.notify_all();
    });
    node::Log("finger %u up (%s, domain %d, deadline %.4f s, safe after %ld misses)", id_,
              std::string(transport::ToString(o_.node.backend)).c_str(), o_.node.domain_id,
              deadline_, o_.safe_after);
    while (!node::StopRequested()) {
      msg::JointState joints;
      msg::FingerCommand command;
      bool sense = false, act = false, safe = false;
      {
        std::unique_lock lock(mutex_);
        cv_.wait_for(lock, std::chrono::milliseconds(50),
                     [&] { return fresh_joints_ || fresh_command_; });
        if (!has_joints_) {
          fresh_command_ = false;
          continue;
        }
        joints = joints_;
        sense = fresh_joints_;
        // Commands are lost when their deadline passes again and again while the plant moves on
        // (its joint states keep coming); a stall of the whole set (the world too) is not a loss.
        const bool plant_moved_on = !has_command_ || joints.step >= command_.step + 2;
        safe = misses_in_row_ >= static_cast<std::uint32_t>(o_.safe_after) && plant_moved_on;
        // A command is used for the joint state of its own step in lockstep, as it is in realtime.
        act = fresh_command_ && !safe &&
              (o_.node.clock == node::Clock::kRealtime || command_.step == joints.step);
        command = command_;
        fresh_joints_ = fresh_command_ = false;
      }
      if (safe != safe_) {
        node::Log(safe ? "commands lost (%u deadlines in a row): going safe"
                       : "commands back: leaving the safe state",
                  misses_in_row_);
        safe_ = safe;
      }
      const auto start = Clock::now();
      // A repeated input (the world resending a step in lockstep) gets the same answer again.
      if (sense) {
        if (!has_state_ || joints.step != last_state_.step) {
          last_state_ = stage_.Sense(joints);
          last_state_.deadline_misses_in_row = misses_in_row_;
          if (safe) last_state_.mode = msg::FingerMode::kSafe;
          last_state_.stamp_ns = node::NowNs();
          has_state_ = true;
        }
        state_writer_->Write(last_state_);
      }
      if (act || (safe && sense)) {
        if (!has_actuation_ || joints.step != last_actuation_.step) {
          last_actuation_ = stage_.Act(act ? &command : nullptr, joints);
          last_actuation_.stamp_ns = node::NowNs();
          has_actuation_ = true;
        }
        if (!plant_->Send(last_actuation_)) ++counters_.rejected;
      }
      counters_.rejected.store(std::max(counters_.rejected.load(), stage_.rejected()));
      if (sense || act) loop_.Add(std::chrono::duration<double>(Clock::now() - start).count());
      diagnostics_->Tick(joints.step, loop_, counters_);
    }
    Leave();
    return 0;
  }

 private:
  // Release, say so, dispose every instance of this finger.
  void Leave() {
    msg::FingerActuation release;
    release.finger_id = id_;
    release.step = last_state_.step;
    release.stamp_ns = node::NowNs();
    plant_->Send(release);
    msg::FingerState leaving = last_state_;
    leaving.finger_id = id_;
    leaving.mode = msg::FingerMode::kLeaving;
    leaving.stamp_ns = node::NowNs();
    state_writer_->Write(leaving);
    diagnostics_->Publish(last_state_.step, loop_, counters_);
    plant_->Stop();
    msg::FingerState state_key;
    state_key.finger_id = id_;
    state_writer_->Dispose(state_key);
    msg::FingerDescriptor descriptor_key;
    descriptor_key.finger_id = id_;
    descriptor_writer_->Dispose(descriptor_key);
    node::Log("finger %u left after %llu cycles", id_,
              static_cast<unsigned long long>(loop_.count()));
  }

  Options o_;
  const std::uint32_t id_;
  hand::FingerStage stage_;
  const double period_;
  const double deadline_;
  node::Counters counters_;

  std::mutex mutex_;
  std::condition_variable cv_;
  msg::JointState joints_;
  bool has_joints_ = false, fresh_joints_ = false;
  msg::FingerCommand command_;
  bool has_command_ = false, fresh_command_ = false;
  std::uint32_t misses_in_row_ = 0;
  bool safe_ = false;
  msg::FingerState last_state_;  // the last answers (main thread)
  bool has_state_ = false;
  msg::FingerActuation last_actuation_;
  bool has_actuation_ = false;
  node::LoopStats loop_;
  // DDS entities last: destroyed first, so no listener runs on members already gone.
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<Plant> plant_;
  std::unique_ptr<transport::Writer<msg::FingerDescriptor>> descriptor_writer_;
  std::unique_ptr<transport::Writer<msg::FingerState>> state_writer_;
  std::unique_ptr<transport::Reader<msg::FingerCommand>> command_reader_;
  std::unique_ptr<node::Diagnostics> diagnostics_;
};

int Main(int argc, char** argv) {
  Options o;
  node::Flags flags("palm_finger",
                    "One finger: endpoint force to joint torques (bounded Newton, PD), one DDS "
                    "participant.");
  flags.Add("--id", "N", "finger id (required; the scenario's finger N)",
            [&](const std::string& v) { o.id = node::ParseInt("--id", v); });
  flags.AddNodeOptions(&o.node);
  flags.Add("--safe-after", "N", "missed command deadlines in a row before going safe (default 3)",
            [&](const std::string& v) {
              o.safe_after = node::ParseInt("--safe-after", v);
              if (o.safe_after < 1) throw std::invalid_argument("--safe-after: at least 1");
            });
  if (!flags.Parse(argc, argv)) return 0;
  if (o.id < 0) throw std::invalid_argument("--id N is required (see --help)");
  o.node.name = "palm_finger_" + std::to_string(o.id);
  node::SetLogName(o.node.name);
  node::InstallStopHandlers();
  FingerNode finger(o, hand::LoadScenario(o.node.config));
  return finger.Run();
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_finger", [&] { return palm::Main(argc, argv); });
}
