#pragma once

// Recording and measures of a run: one row per control step (object, reference, wrench, per-finger
// endpoint, mode, forces and contact, per-level solve times) and the summary measures of the
// paper's Section IV (force-sum error while in contact, tracking error per axis, contact breaks
// and regrasps, mean angular velocity, centre deviation, drop, solve times). Fed from palm::msg
// structs and the world's report only, so the DDS recorder can reuse it.
//
// CSV columns (one header line, then one row per step; NaN where a finger is absent):
//   t, step, x, y, theta, vx, vy, omega,                      object (world frame)
//   ref_x, ref_y, ref_theta, ref_vx, ref_vy, ref_omega,        reference
//   fx, fy, mz,                                               planner wrench
//   sum_fx, sum_fy,   sum of actuator forces b_i - m_i g (fingers in contact mode)
//   contact_fx, contact_fy, contact_mz,   sum of the world's contact forces on the object
//   force_err, contact_force_err,   |(fx,fy) - sum|, |(fx,fy) - contact sum| [N]
//   contacts, supported,
//   t_world, t_planner, t_coordinator, t_finger [s]  (finger: summed over fingers)
//   one column per counter of PALM_RUN_COUNTERS (stages.h), named as the counter, counted from
//   the start of the run up to and including this step (torque_clips, ..., regrasps),
//   and per finger id i: f<i>_mode, f<i>_x, f<i>_y, f<i>_contact, f<i>_bx, f<i>_by (actuator
//   force), f<i>_cx, f<i>_cy (contact force on the object), f<i>_limit (1: a limit contact).

#include <cstdint>
#include <iosfwd>
#include <span>
#include <string>
#include <vector>

#include "palm/hand/scenario.h"
#include "palm/hand/stages.h"
#include "palm/messages.h"

namespace palm::hand {

/// Wall time of each level in one step [s].
struct StepTimes {
  double world = 0.0;
  double planner = 0.0;
  double coordinator = 0.0;
  double finger = 0.0;  // all fingers' Sense + Act
  // False where the levels run in other processes (the distributed world): only `world` is
  // measured, the others' timings are in their own health reports.
  bool levels_measured = true;
};

/// Everything about one step the recorder sees.
struct StepSample {
  const msg::ObjectState* object = nullptr;  // state k (before the step)
  const msg::ObjectReference* reference = nullptr;
  const msg::WrenchCommand* wrench = nullptr;
  std::span<const msg::FingerCommand> commands;  // ascending id
  std::span<const msg::FingerState> fingers;     // ascending id
  const WorldReport* world = nullptr;            // the step just integrated
  // The coordinator's grasp feasibility of this step (null: none); its pauses are counted.
  const msg::GraspFeasibility* feasibility = nullptr;
  StepTimes times;
};

/// Median / 99th percentile / maximum of a series.
struct Stats {
  double median = 0.0;
  double p99 = 0.0;
  double max = 0.0;
  double rms = 0.0;
  std::size_t count = 0;
};

/// Summary measures of a run.
struct RunSummary {
  std::string name;
  double duration = 0.0;               // [s] simulated
  Stats force_sum_error;               // [N] |wrench_xy - sum b_i| while in contact
  Stats contact_force_error;           // [N] |wrench_xy - sum f_i (world)| while in contact
  Stats tracking_error[3];             // [m, m, rad] |ref - actual| per axis after settling
  int contact_breaks = 0;              // contact -> no contact transitions after the grasp
  int regrasps = 0;                    // contact onsets of fingers that had broken contact
  RunCounters counters;                // over the run (stages.h; breaks and regrasps as above)
  double first_contact_time = -1.0;    // [s]
  double grasp_time = -1.0;            // [s] support released / object held by fingers
  bool dropped = false;                // position error beyond drop_distance after the grasp
  double mean_angular_velocity = 0.0;  // [rad/s] after settling
  double mean_reference_angular_velocity = 0.0;  // [rad/s]
  double turns = 0.0;                            // rotation after settling [revolutions]
  double centre_deviation = 0.0;                 // [m] max |(x,y) - ref| after settling
  Stats time_world, time_planner, time_coordinator, time_finger, time_loop;  // [s]
  std::uint64_t rejected = 0;  // inputs refused by any stage
  // Reference pauses the coordinator asked for (GraspFeasibility::pause): how many began, and
  // the time paused [s] (the planner follows within reference.pause_ramp_time).
  std::uint64_t reference_pauses = 0;
  double paused_time = 0.0;
};

class RunRecorder {
 public:
  /// `csv` (optional, not owned) receives the header now and one row per Record().
  RunRecorder(const Scenario& scenario, std::ostream* csv);
  void Record(const StepSample& sample);
  /// The measures over everything recorded so far; `rejected` is the stages' count of refused
  /// inputs, reported as is.
  RunSummary Summarize(std::uint64_t rejected = 0) const;

 private:
  struct FingerInfo {
    std::uint32_t id;
    double weight;  // m_i g [N]
  };
  FingerInfo* Info(std::uint32_t id);

  Scenario scenario_;
  std::ostream* csv_;
  std::vector<FingerInfo> info_;
  std::vector<double> force_err_, contact_err_, track_[3];
  std::vector<double> t_world_, t_planner_, t_coordinator_, t_finger_, t_loop_;
  RunCounters counters_;
  double first_contact_ = -1.0, grasp_ = -1.0;
  bool dropped_ = false;
  double settle_theta_ = 0.0, settle_ref_theta_ = 0.0, settle_t_ = -1.0;
  double last_theta_ = 0.0, last_ref_theta_ = 0.0, last_t_ = 0.0;
  double centre_dev_ = 0.0;
  bool paused_ = false;
  std::uint64_t pauses_ = 0, paused_steps_ = 0;
};

/// Human-readable summary (several lines).
std::string FormatSummary(const RunSummary& summary);
/// One-line JSON object of the summary.
std::string SummaryJson(const RunSummary& summary);

}  // namespace palm::hand
