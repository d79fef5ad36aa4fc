#pragma once

// The four stages of palm's hierarchy as message-in, message-out steps. The in-process runner
// (nodes/apps/run) calls them in one process; the DDS nodes (palm_world, palm_planner,
// palm_coordinator, palm_finger) each wrap one of them and move the same palm::msg structs over
// DDS, so that a lockstep distributed run reproduces the in-process run bit for bit.
//
// Data flow of control step k (the order the runner follows, and the order lockstep enforces):
//   1. world      : Object() -> ObjectState_k, Joints(i) -> JointState_k(i)
//   2. finger i   : Sense(JointState_k(i)) -> FingerState_k(i)
//   3. planner    : Step(ObjectState_k, GraspFeasibility_k-1) -> WrenchCommand_k (and the
//                   ObjectReference_k it tracked)
//   4. coordinator: Step(WrenchCommand_k, ObjectState_k, FingerState_k(all, ascending id))
//                   -> FingerCommand_k(i), GraspFeasibility_k
//   5. finger i   : Act(FingerCommand_k(i), JointState_k(i)) -> FingerActuation_k(i)
//   6. world      : Apply(FingerActuation_k(i)) for each live finger, then Step() -> k+1
// Every output carries step k. Inside a step nothing throws: invalid input is refused (a false
// return or a status) and counted in rejected().

#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "palm/messages.h"

namespace palm::hand {

struct Scenario;  // palm/hand/scenario.h

/// What the world integrated in its last Step(), for recorders and measures only (never an input
/// of another stage): per live finger, the actuator force and the contact force it really applied.
/// The counters of a run, one list for every report of it: palm_run's and palm_world's JSON
/// summary (object "counters"), their text summary, the CSV recording (one column each, counted
/// since the start of the run), the world's ObjectState samples (so the MCAP recording and
/// palm_monitor carry them) and palm_plot.py. A counter added here appears in all of them.
///   torque_clips      torque commands beyond a joint's limit, clipped to it
///   reach_stops       steps a free endpoint was stopped at its linkage's reach or joint ranges
///   contact_overruns  steps a finger in contact ended past its reach (0: such a finger is held)
///   limit_contacts    steps a finger in contact was held at its limit (its force bounded)
///   limit_slips       steps such a contact slid along the object's surface
///   limit_breaks      contacts that broke while their finger was at its limit
///   speed_clips       steps an endpoint was held to its joints' speed limit
///   contact_breaks    contact -> no contact transitions after the grasp
///   regrasps          contact onsets of fingers that had broken contact after the grasp
/// The first seven are sim::World::Limits' (documented there), PALM_WORLD_LIMITS; the last two
/// the world stage's own.
// clang-format off
#define PALM_WORLD_LIMITS(F) \
  F(torque_clips)            \
  F(reach_stops)             \
  F(contact_overruns)        \
  F(limit_contacts)          \
  F(limit_slips)             \
  F(limit_breaks)            \
  F(speed_clips)
// clang-format on
#define PALM_RUN_COUNTERS(F) PALM_WORLD_LIMITS(F) F(contact_breaks) F(regrasps)

struct RunCounters {
#define PALM_DECLARE_COUNTER(name) std::uint64_t name = 0;
  PALM_RUN_COUNTERS(PALM_DECLARE_COUNTER)
#undef PALM_DECLARE_COUNTER
  bool operator==(const RunCounters&) const = default;
};

/// Calls f(name, value) for every counter, in the order of PALM_RUN_COUNTERS.
template <class F>
void ForEachCounter(const RunCounters& c, F&& f) {
#define PALM_VISIT_COUNTER(name) f(#name, c.name);
  PALM_RUN_COUNTERS(PALM_VISIT_COUNTER)
#undef PALM_VISIT_COUNTER
}

struct WorldFingerReport {
  std::uint32_t id = 0;
  msg::Vec2 actuator_force{};  // [N] b_i, world frame (from the clipped joint torques)
  msg::Vec2 contact_force{};   // [N] f_i on the object, world frame
  bool in_contact = false;
  bool at_limit = false;  // in contact and held at its linkage's limit (a limit contact)
};
struct WorldReport {
  std::uint64_t step = 0;                  // the step just integrated
  bool object_supported = false;           // the object was still held by its support
  RunCounters counters;                    // since the world's start, up to this step
  std::vector<WorldFingerReport> fingers;  // ascending id
};

/// How often and how long the planner held its reference (its phase stopped advancing).
struct ReferencePauses {
  std::uint64_t count = 0;  // pauses begun
  double paused_s = 0.0;    // [s] time with the phase stopped
  double slowed_s = 0.0;    // [s] time with the phase advancing slower than real time
};

class PlannerStage {
 public:
  /// Throws std::invalid_argument for a scenario whose planner section is invalid.
  explicit PlannerStage(const Scenario& scenario);
  ~PlannerStage();
  /// The wrench for step `state.step`; `reference` (optional) receives the reference tracked.
  /// `feasibility` (optional: null is a grasp that allows any motion) is the coordinator's of the
  /// step before: the reference's phase advances at its speed_scale (changing at most
  /// 1 / reference.pause_ramp_time per second) and stops while it asks for a pause, the pose held.
  /// A repeated step (the same state.step again) gets the same reference.
  msg::WrenchCommand Step(const msg::ObjectState& state, const msg::GraspFeasibility* feasibility,
                          msg::ObjectReference* reference);
  msg::WrenchCommand Step(const msg::ObjectState& state, msg::ObjectReference* reference) {
    return Step(state, nullptr, reference);
  }
  std::uint64_t rejected() const;
  ReferencePauses pauses() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class CoordinatorStage {
 public:
  explicit CoordinatorStage(const Scenario& scenario);
  ~CoordinatorStage();
  /// Adds a finger, or updates it, from its descriptor; false for an invalid descriptor.
  bool UpsertFinger(const msg::FingerDescriptor& descriptor);
  /// Forgets a finger (no-op for an unknown id).
  void RemoveFinger(std::uint32_t id);
  std::size_t finger_count() const;
  /// One command per known finger in `fingers` (ascending finger id); a state of an unknown finger
  /// or with non-finite values is refused and counted.
  void Step(const msg::WrenchCommand& wrench, const msg::ObjectState& object,
            std::span<const msg::FingerState> fingers, std::vector<msg::FingerCommand>* commands);
  /// The grasp's feasibility after the last Step() (step and stamp of its object state).
  const msg::GraspFeasibility& Feasibility() const;
  std::uint64_t rejected() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class FingerStage {
 public:
  /// The finger `id` of the scenario; throws std::invalid_argument when there is none.
  FingerStage(const Scenario& scenario, std::uint32_t id);
  ~FingerStage();
  /// Static facts announced on the descriptor topic (complete enough to build the finger's plant).
  msg::FingerDescriptor Descriptor() const;
  /// The finger's report of itself from its plant's joint state.
  msg::FingerState Sense(const msg::JointState& joints);
  /// Joint torques for this step. `command` is null when no fresh command is at hand: the finger
  /// then applies its safe behaviour (zero force, backing away from the object).
  msg::FingerActuation Act(const msg::FingerCommand* command, const msg::JointState& joints);
  /// Joint torques while the finger's commands are lost (core::FingerSupervisor's hold and
  /// release). The first call after a command fixes the hold: a finger that was in contact (its
  /// last command a contact share, or its plant reporting contact) keeps `force_scale` times its
  /// last contact force (as commanded: normal and friction parts, its own weight always carried)
  /// and holds the point where the loss found it with a bounded spring; a finger out of contact
  /// stops there. `force_scale` in [0, 1]: 1 holding, ramping to 0 releasing. Reports mode HOLD
  /// (scale 1) or RELEASE.
  msg::FingerActuation Hold(const msg::JointState& joints, double force_scale);
  std::uint64_t rejected() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class WorldStage {
 public:
  explicit WorldStage(const Scenario& scenario);
  ~WorldStage();
  /// Builds a simulated finger from its descriptor; false for an invalid or duplicate one.
  bool AddFinger(const msg::FingerDescriptor& descriptor);
  void RemoveFinger(std::uint32_t id);
  /// Torques for the coming Step(); false for an unknown finger or non-finite torques.
  bool Apply(const msg::FingerActuation& actuation);
  /// Integrates one step; a finger without actuation this step gets zero torque.
  void Step();
  std::uint64_t step() const;
  msg::ObjectState Object() const;
  /// Joint state of a live finger (zeros for an unknown id).
  msg::JointState Joints(std::uint32_t id) const;
  /// The last Step()'s forces (see WorldReport).
  const WorldReport& Report() const;
  /// True while the scenario's support holds the object (released when enough fingers touch it or
  /// at its max_time).
  bool object_supported() const;
  std::uint64_t rejected() const;
  /// What the world kept physical (sim::World::limits()), and the contact breaks and regrasps
  /// after the grasp (the grasp: the object free of its support and touched by two fingers),
  /// since its start.
  using Limits = RunCounters;
  Limits limits() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace palm::hand
