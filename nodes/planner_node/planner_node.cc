// palm_planner: the high level as a DDS node. Each object state it receives gives the wrench of
// that step (PD or iLQG MPC, as the scenario says) and the reference it tracked.

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/node/node.h"
#include "palm/transport/topics.h"

namespace palm {
namespace {

using Clock = std::chrono::steady_clock;

class PlannerNode {
 public:
  PlannerNode(node::NodeOptions o, const hand::Scenario& scenario)
      : o_(std::move(o)), stage_(scenario) {
    const double period = o_.period_s > 0 ? o_.period_s : scenario.time_step;
    const transport::EndpointOptions dl{.deadline_s = node::DeadlineFor(o_, period)};
    participant_ = node::MakeParticipant(o_);
    const char* cycle = node::CycleProfile(o_);
    transport::WriterCallbacks wcb{.on_deadline_missed = [this](const transport::StatusCount& c) {
      counters_.AddOfferedMissed(c);
    }};
    wrench_writer_ =
        participant_->CreateWriter<msg::WrenchCommand>(topics::kWrench, cycle, wcb, dl);
    reference_writer_ =
        participant_->CreateWriter<msg::ObjectReference>(topics::kObjectReference, cycle, wcb, dl);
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
               fresh_ = true;
               cv_.notify_all();
             },
         .on_deadline_missed = [this](const msg::ObjectState*,
                                      const transport::StatusCount& c) { counters_.AddMissed(c); }},
        dl);
    diagnostics_ = std::make_unique<node::Diagnostics>(*participant_, o_.name);
  }

  int Run() {
    node::Log("up (%s, domain %d)", std::string(transport::ToString(o_.backend)).c_str(),
              o_.domain_id);
    std::uint64_t step = 0;
    while (!node::StopRequested()) {
      msg::ObjectState object;
      {
        std::unique_lock lock(mutex_);
        if (!cv_.wait_for(lock, std::chrono::milliseconds(50), [&] { return fresh_; })) {
          lock.unlock();
          diagnostics_->Tick(step, loop_, counters_);
          continue;
        }
        object = object_;
        fresh_ = false;
      }
      const auto start = Clock::now();
      // A repeated state (the world resending a step in lockstep) gets the same answer again.
      if (!has_output_ || object.step != wrench_.step) {
        wrench_ = stage_.Step(object, &reference_);
        wrench_.stamp_ns = reference_.stamp_ns = node::NowNs();
        has_output_ = true;
      }
      wrench_writer_->Write(wrench_);
      reference_writer_->Write(reference_);
      step = object.step;
      counters_.rejected.store(std::max(counters_.rejected.load(), stage_.rejected()));
      loop_.Add(std::chrono::duration<double>(Clock::now() - start).count());
      diagnostics_->Tick(step, loop_, counters_);
    }
    diagnostics_->Publish(step, loop_, counters_);
    node::Log("stopping after %llu cycles", static_cast<unsigned long long>(loop_.count()));
    return 0;
  }

 private:
  node::NodeOptions o_;
  hand::PlannerStage stage_;
  std::mutex mutex_;
  std::condition_variable cv_;
  msg::ObjectState object_;
  bool fresh_ = false;
  msg::WrenchCommand wrench_;  // the last answer (main thread)
  msg::ObjectReference reference_;
  bool has_output_ = false;
  node::Counters counters_;
  node::LoopStats loop_;
  // DDS entities last: destroyed first, so no listener runs on members already gone.
  std::unique_ptr<transport::Participant> participant_;
  std::unique_ptr<transport::Writer<msg::WrenchCommand>> wrench_writer_;
  std::unique_ptr<transport::Writer<msg::ObjectReference>> reference_writer_;
  std::unique_ptr<transport::Reader<msg::ObjectState>> object_reader_;
  std::unique_ptr<node::Diagnostics> diagnostics_;
};

int Main(int argc, char** argv) {
  node::NodeOptions o;
  o.name = "palm_planner";
  node::Flags flags("palm_planner",
                    "The high level: the wrench the object needs to follow its reference.");
  flags.AddNodeOptions(&o);
  if (!flags.Parse(argc, argv)) return 0;
  node::InstallStopHandlers();
  PlannerNode planner(o, hand::LoadScenario(o.config));
  return planner.Run();
}

}  // namespace
}  // namespace palm

int main(int argc, char** argv) {
  return palm::node::RunMain("palm_planner", [&] { return palm::Main(argc, argv); });
}
