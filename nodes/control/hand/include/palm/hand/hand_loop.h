#pragma once

// The in-process run of a scenario: the four stages called in the order documented in stages.h,
// the finger join/leave events applied at their times, and every step handed to a RunRecorder.
// Used by palm_run and by the scenario tests; it wires the stages and nothing else.

#include <cstdint>
#include <deque>
#include <iosfwd>
#include <map>
#include <memory>
#include <vector>

#include "palm/hand/recorder.h"
#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"

namespace palm::hand {

class HandLoop {
 public:
  /// Builds the stages of `scenario` (validated). `csv` (optional) receives the recording.
  /// @throws std::invalid_argument for an invalid scenario.
  HandLoop(const Scenario& scenario, std::ostream* csv);
  ~HandLoop();

  /// True when the scenario's duration has been simulated.
  bool done() const;
  /// One control step: events, then world -> fingers -> planner -> coordinator -> fingers ->
  /// world, then the recorder.
  void Step();
  /// Runs until done().
  void Run();
  /// Every finger's actuation reaches the world `steps` control steps after the joint state it
  /// answers (zero torque until its first one arrives), as a hardware finger's does through its
  /// servo bus and emulator (0, the default: in the step itself). Call before the first Step().
  void SetActuationDelay(std::uint32_t steps) { delay_ = steps; }
  RunSummary Summary() const;

 private:
  void ApplyEvents(double t);

  Scenario scenario_;
  std::uint64_t steps_total_;
  WorldStage world_;
  PlannerStage planner_;
  CoordinatorStage coordinator_;
  std::map<std::uint32_t, std::unique_ptr<FingerStage>> fingers_;  // live fingers by id
  std::vector<std::uint32_t> left_;                                // fingers that have left
  RunRecorder recorder_;
  // Per-step message buffers.
  std::vector<msg::JointState> joints_;
  std::vector<msg::FingerState> states_;
  std::vector<msg::FingerCommand> commands_;
  msg::GraspFeasibility feasibility_;  // the coordinator's of the last step
  bool has_feasibility_ = false;
  std::uint32_t delay_ = 0;
  std::map<std::uint32_t, std::deque<msg::FingerActuation>> in_flight_;  // by finger id
};

}  // namespace palm::hand
