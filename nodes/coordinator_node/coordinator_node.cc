// palm_coordinator: the mid level as a DDS node. Its finger set is what the descriptor topic
// announces (TRANSIENT_LOCAL, so a restarted coordinator picks every live finger up again) minus
// the fingers that leave, die (their instances end at the lease) or go stale (a missed deadline on
// their state: out of the force distribution until they speak again).
//
// Each wrench of the planner triggers one cycle: in lockstep the cycle waits (bounded by the
// deadline) for the object state and every live finger's state of the same step; in realtime it
// uses the newest of each.

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/node/node.h"
#include "palm/transport/topics.h"

namespace palm {
namespace {

using Clock = std::chrono::steady_clock;

struct FingerSlot {
  msg::FingerState state;
  bool has_state = false;
  bool known = false;  // the stage has its descriptor (until then its states wait here)
  bool stale = false;  // missed its state deadline; back on its next state
};

class CoordinatorNode {
 public:
  CoordinatorNode(node::NodeOptions o, const hand::Scenario& scenario)
      : o_(std::move(o)),
        stage_(scenario),
        period_(o_.period_s > 0 ? o_.period_s : scenario.time_step),
        deadline_(node::DeadlineFor(o_, period_)) {
    participant_ = node::MakeParticipant(o_);
    const char* cycle = node::CycleProfile(o_);
    transport::EndpointOptions dl{.deadline_s = deadline_};
    command_writer_ = participant_->CreateWriter<msg::FingerCommand>(
        topics::kFingerCommand, cycle,
        {.on_deadline_missed =
             [this](const transport::StatusCount& c) { counters_.AddOfferedMissed(c); }},
        dl);
    descriptor_reader_ = participant_->CreateReader<msg::FingerDescriptor>(
        topics::kFingerDescriptor, topics::kDescriptorProfile,
        {.on_data =
             [this](const msg::FingerDescriptor& d, const transport::SampleInfo&) {
               inbox_.Announce(d);
               std::lock_guard lock(mutex_);
               fingers_.try_emplace(d.finger_id);  // its states are kept from now on
               cv_.notify_all();
             },
         .on_instance_end =
             [this](const msg::FingerDescriptor& key, transport::InstanceEnd) {
               Remove(key.finger_id, "descriptor gone");
             }});
    state_reader_ = participant_->CreateReader<msg::FingerState>(
        topics::kFingerState, cycle,
        {.on_data =
             [this](const msg::FingerState& s, const transport::SampleInfo&) {
               if (s.mode == msg::FingerMode::kLeaving) {
                 Remove(s.finger_id, "finger leaving");
                 return;
               }
               std::lock_guard lock(mutex_);
               auto it = fingers_.find(s.finger_id);
               if (it == fingers_.end() || !node::AllFinite(s)) {
                 node::Refuse(counters_, "refused a state of finger %u: %s", s.finger_id,
                              it == fingers_.end() ? "no such finger" : "non-finite values");
                 return;
               }
               if (it->second.stale) node::Log("finger %u back in", s.finger_id);
               it->second.state = s;
               it->second.has_state = true;
               it->second.stale = false;
               cv_.notify_all();
             },
         .on_instance_end =
             [this](const msg::FingerState& key, transport::InstanceEnd) {
               Remove(key.finger_id, "state instance gone");
             },
         .on_deadline_missed =
             [this](const msg::FingerState* key, const transport::StatusCount& c) {
               counters_.AddMissed(c);
               if (key == nullptr) return;
               std::lock_guard lock(mutex_);
               auto it = fingers_.find(key->finger_id);
               if (it != fingers_.end() && !it->second.stale) {
                 it->second.stale = true;
                 node::Log("finger %u stale (state deadline missed): out of the distribution",
                           key->finger_id);
               }
             }},
        dl);
    object_reader_ = participant_->CreateReader<msg::ObjectState>(
        topics::kObjectState, cycle,
        {.on_data =
             [this](const msg::ObjectState& s, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               if (!node::AllFinite(s)) {
                 node::Refuse(counters_, "refused an object state of step %llu: non-finite values",
                              static_cast<unsigned long long>(s.step));
                 return;
               }
               object_ = s;
               has_object_ = true;
               cv_.notify_all();
             }},
        dl);
    wrench_reader_ = participant_->CreateReader<msg::WrenchCommand>(
        topics::kWrench, cycle,
        {.on_data =
             [this](const msg::WrenchCommand& w, const transport::SampleInfo&) {
               std::lock_guard lock(mutex_);
               if (!node::AllFinite(w)) {
                 node::Refuse(counters_, "refused a wrench of step %llu: non-finite values",
                              static_cast<unsigned long long>(w.step));
                 return;
               }
               wrench_ = w;
               has_wrench_ = fresh_wrench_ = true;
               cv_.notify_all();
             },
         .on_deadline_missed = [this](const msg::WrenchCommand*,
                                      const transport::StatusCount& c) { counters_.AddMissed(c); }},
        dl);
    diagnostics_ = std::make_unique<node::Diagnostics>(*participant_, o_.name);
  }

  int Run() {
    node::Log("up (%s, domain %d, %s, deadline %.4f s)",
              std::string(transport::ToString(o_.backend)).c_str(), o_.domain_id,
              o_.clock == node::Clock::kLockstep ? "lockstep" : "realtime", deadline_);
    std::uint64_t done_step = 0;
    bool first = true;
    std::vector<msg::FingerState> states;
    std::vector<msg::FingerCommand> commands;
    while (!node::StopRequested()) {
      msg::WrenchCommand wrench;
      msg::ObjectState object;
      {
        std::unique_lock lock(mutex_);
        const bool fresh =
            cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return fresh_wrench_; });
        if (!fresh) {
          lock.unlock();
          ApplyMembership();
          diagnostics_->Tick(done_step, loop_, counters_);
          continue;
        }
        wrench = wrench_;
        fresh_wrench_ = false;
      }
      // A wrench of a step already answered is the planner answering a state the world resent
      // (lockstep recovery): answer it again without waiting, or not at all once the world has
      // moved on (an older step's duplicate, or the object state is newer).
      if (!first && wrench.step < done_step) continue;
      const bool again = !first && wrench.step == done_step;
      const auto cycle_start = Clock::now();
      ApplyMembership();
      {
        std::unique_lock lock(mutex_);
        if (again && has_object_ && object_.step > wrench.step) continue;
        if (!again) {
          // Everything of this step, or what has come within the bound: the deadline in lockstep,
          // half a period in realtime (then the newest states are used).
          const double bound = o_.clock == node::Clock::kLockstep ? deadline_ : 0.5 * period_;
          const bool complete = cv_.wait_for(lock, std::chrono::duration<double>(bound), [&] {
            if (!has_object_ || object_.step != wrench.step) return false;
            for (const auto& [id, f] : fingers_) {
              if (f.known && !f.stale && (!f.has_state || f.state.step != wrench.step)) {
                // (a stale finger is not waited for)
                return false;
              }
            }
            return true;
          });
          if (!complete && o_.clock == node::Clock::kLockstep) {
            std::string missing;
            for (const auto& [id, f] : fingers_) {
              if (f.known && !f.stale && (!f.has_state || f.state.step != wrench.step)) {
                missing += " " + std::to_string(id) + "@" +
                           (f.has_state ? std::to_string(f.state.step) : std::string("none"));
              }
            }
            node::Log(
                "step %llu: went on after %.3f s without the object state (have %llu)%s or "
                "the states of fingers:%s",
                static_cast<unsigned long long>(wrench.step), bound,
                static_cast<unsigned long long>(object_.step), has_object_ ? "" : " (none)",
                missing.c_str());
          }
        }
        if (!has_object_) continue;
        object = object_;
        states.clear();
        for (const auto& [id, f] : fingers_) {
          // A finger that missed its deadline is left out once the world has moved on without it;
          // when the whole set stalls (the world too) nobody is to blame and nobody is left out.
          const bool lagging = f.stale && f.state.step < object.step;
          const bool usable = f.known && f.has_state && !lagging &&
                              (o_.clock == node::Clock::kRealtime || f.state.step == wrench.step);
          if (usable) states.push_back(f.state);
        }
        counters_.live_fingers = static_cast<std::uint32_t>(fingers_.size());
      }
      // A repeated step (the world resending it in lockstep) over the same fingers gets the same
      // commands again; with another finger set it is solved anew.
      const bool repeat =
          again && std::equal(states.begin(), states.end(), commands.begin(), commands.end(),
                              [](const msg::FingerState& s, const msg::FingerCommand& c) {
                                return s.finger_id == c.finger_id;
                              });
      if (!repeat) {
        commands.clear();
        stage_.Step(wrench, object, states, &commands);
        const std::int64_t stamp = node::NowNs();
        for (auto& c : commands) c.stamp_ns = stamp;
      }
      for (const auto& c : commands) command_writer_->Write(c);
      counters_.rejected.store(std::max(counters_.rejected.load(), stage_.rejected()));
      done_step = wrench.step;
      first = false;
      loop_.Add(std::chrono::duration<double>(Clock::now() - cycle_start).count());
      diagnostics_->Tick(done_step, loop_, counters_);
    }
    diagnostics_->Publish(done_step, loop_, counters_);
    node::Log("stopping after %llu cycles", static_cast<unsigned long long>(loop_.count()));
    return 0;
  }

 private:
  void Remove(std::uint32_t id, const char* why) {
    inbox_.Remove(id, why);
    cv_.notify_all();
  }

  // The stage's finger set changes on this thread only, between cycles.
  void ApplyMembership() {
    const auto [upsert, remove] = inbox_.Take();
    {
      std::lock_guard lock(mutex_);
      for (std::uint32_t id : remove) fingers_.erase(id);
    }
    for (std::uint32_t id : remove) {
      stage_.RemoveFinger(id);
      msg::FingerCommand key;
      key.finger_id = id;
      command_writer_->Dispose(key);
    }
    for (const auto& [id, d] : upsert) {
      const bool valid = stage_.UpsertFinger(d);  // validates the descriptor
      std::lock_guard lock(mutex_);
      auto it = fingers_.find(id);
      if (!valid) {
        ++counters_.rejected;
        node::Log("refused descriptor of finger %u", id);
        if (it != fingers_.end() && !it->second.known) {
          fingers_.erase(it);
          inbox_.Forget(id);
        }
        continue;
      }
      if (it == fingers_.end()) it = fingers_.try_emplace(id).first;
      if (!it->second.known) node::Log("finger %u in", id);
      it->second.known = true;
    }
  }

  node::NodeOptions o_;
  hand::CoordinatorStage stage_;
  const double period_;
  const double deadline_;

  std::mutex mutex_;
  std::condition_variable cv_;
  std::map<std::uint32_t, FingerSlot> fingers_;
  node::FingerInbox inbox_;
  msg::ObjectState object_;
  bool has_object_ = false;
  msg::WrenchCommand wrench_;
  bool has_wrench_ = false;
  bool fresh_wrench_ = false;
  node::Counters counters_;
  node::LoopStats loop_;
  // DDS entities last: destroyed first, so no listener runs on members already gone.
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Writer<msg::FingerCommand>> command_writer_;
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> descriptor_reader_;
  std::unique_ptr<transport::Reader<msg::FingerState>> state_reader_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  std::unique_ptr<transport::Reader<msg::WrenchCommand>> wrench_reader_;
  std::unique_ptr<node::Diagnostics> diagnostics_;
};

int Main(int argc, char** argv) {
  node::NodeOptions o;
  o.name = "palm_coordinator";
  node::Flags flags("palm_coordinator",
                    "The mid level: splits the planner's wrench among the fingers in contact and "
                    "moves the others with the force field.");
  flags.AddNodeOptions(&o);
  if (!flags.Parse(argc, argv)) return 0;
  node::InstallStopHandlers();
  CoordinatorNode coordinator(o, hand::LoadScenario(o.config));
  return coordinator.Run();
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_coordinator", [&] { return palm::Main(argc, argv); });
}
