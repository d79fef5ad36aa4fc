#pragma once

// Contact of a finger whose plant cannot sense it. A ModBot board reports joint angles, velocities
// and motor torques; two DYNAMIXEL servos report position, velocity and current: neither says
// whether the finger touches the object. The simulated world does (JointState.in_contact), and the
// coordinator shares the wrench among the fingers that report contact only, so a hardware finger
// without an estimate never gets a share of the wrench.
//
// The estimate is geometric, as on a rig with an object tracker: the object's pose comes from
// palm/object/state (written by palm_world, or by the rig's tracker), its boundary from the
// scenario's shape, the finger's endpoint from its own kinematics (the plant's joint state). The
// finger touches when its end-effector sphere is within `enter_gap` of the boundary, and lets go
// when the gap grows past `leave_gap` (hysteresis: encoder quantisation and tracker noise do not
// make the contact flicker) or when the newest object pose is older than `max_age_s`. A contact
// starts only while the sphere moves along the boundary's normal, relative to the surface, no
// faster than `max_normal_speed`: a finger that arrives fast, overshoots into the boundary and
// bounces off (its drive pulling it back) touches the object for no step in the world, and would
// otherwise be reported touching for several, long enough for the coordinator to let another
// finger go. The contact angle is the closest boundary point's angle in the object frame, as the
// world reports it.
//
// No DDS, no wall clock: times are the caller's (nanoseconds of one monotonic clock).

#include <cstdint>
#include <optional>

#include "palm/messages.h"
#include "palm/sim/object_shape.h"

namespace palm::hand {

struct ContactEstimatorSettings {
  double enter_gap = 0.0005;  // [m] sphere-to-boundary gap at or below which the finger touches
  double leave_gap = 0.0015;  // [m] gap above which a touching finger has let go, >= enter_gap
  double max_age_s = 0.2;     // [s] an object pose older than this is no pose: no contact
  double max_normal_speed = 0.05;  // [m/s] a faster normal approach or retreat starts no contact
  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

class ContactEstimator {
 public:
  /// `shape`: the object's boundary (the scenario's); `finger_radius` [m] > 0.
  ContactEstimator(sim::ObjectShape shape, double finger_radius, ContactEstimatorSettings settings);

  /// The newest tracked object pose, received at `now_ns`. Non-finite poses are refused (false).
  bool OnObject(const msg::ObjectState& object, std::int64_t now_ns);
  /// Fills `joints->in_contact` and `contact_angle` (and zeroes `contact_force`, which no
  /// hardware measures) from the endpoint in `joints` and the newest object pose at `now_ns`.
  void Estimate(msg::JointState* joints, std::int64_t now_ns);

  /// The last estimate's gap [m] (sphere to boundary, negative when penetrating); nullopt when it
  /// had no usable object pose or endpoint.
  std::optional<double> last_gap() const { return last_gap_; }
  std::uint64_t refused() const { return refused_; }
  std::uint64_t onsets() const { return onsets_; }
  /// Estimates within the enter gap that started no contact: the sphere moved too fast along the
  /// normal.
  std::uint64_t too_fast() const { return too_fast_; }

 private:
  sim::ObjectShape shape_;
  double radius_;
  ContactEstimatorSettings s_;
  std::optional<msg::ObjectState> object_;
  std::int64_t object_at_ns_ = 0;
  bool touching_ = false;
  double theta_ = 0.0;  // last contact angle: the local search's start
  std::optional<double> last_gap_;
  std::uint64_t refused_ = 0, onsets_ = 0, too_fast_ = 0;
};

}  // namespace palm::hand
