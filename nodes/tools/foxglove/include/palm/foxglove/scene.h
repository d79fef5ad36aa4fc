#pragma once

// The hand as a Foxglove 3D scene: one foxglove.SceneUpdate (JSON encoding, JSON Schema below)
// built from the descriptors and states palm's topics carry. Entities, all in frame "palm" (the
// world frame, x right, y up; z = 0):
//   "object"        the object's outline (a line loop of its boundary, from the scenario's shape)
//                   placed at its pose, and its centre as a sphere; metadata step, x, y, theta
//   "finger/<id>"   the linkage (line strip ground joint 1, elbow 1, passive joint, elbow 4, ground
//                   joint 4, from the descriptor's link lengths and the joint angles), the
//                   endpoint (a sphere of the effector's radius), the workspace polygon of its
//                   descriptor (a line loop), the contact force on the object as an arrow from the
//                   endpoint (when in contact; 1 cm per N); metadata step, in_contact, fx, fy
// A finger that leaves is deleted from the scene. No DDS.

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "palm/messages.h"
#include "palm/sim/object_shape.h"

namespace palm::foxglove {

inline constexpr char kSceneSchemaName[] = "foxglove.SceneUpdate";
/// The JSON Schema of the part of foxglove.SceneUpdate that palm writes.
const std::string& SceneUpdateJsonSchema();

class HandScene {
 public:
  /// `object_shape`: the scenario's object boundary (world.object.shape).
  explicit HandScene(const sim::ShapeConfig& object_shape);
  ~HandScene();
  /// A finger's descriptor (its linkage and workspace); false when it does not describe a valid
  /// linkage (the finger is then drawn from its joint states' endpoints only).
  bool OnDescriptor(const msg::FingerDescriptor& d);
  void OnFingerGone(std::uint32_t id);
  void OnObject(const msg::ObjectState& s) { object_ = s, has_object_ = true; }
  void OnJoints(const msg::JointState& j) { joints_[j.finger_id] = j; }
  /// A finger's state: its mode, in its entity's metadata ("mode": palm::FingerMode's number).
  void OnState(const msg::FingerState& s) { modes_[s.finger_id] = s.mode; }
  /// The scene now: a SceneUpdate JSON with every entity (and deletions of the fingers gone since
  /// the last call), stamped `stamp_ns`.
  std::string Update(std::int64_t stamp_ns);

 private:
  struct Finger;
  sim::ObjectShape shape_;
  msg::ObjectState object_;
  bool has_object_ = false;
  std::map<std::uint32_t, std::unique_ptr<Finger>> fingers_;
  std::map<std::uint32_t, msg::JointState> joints_;
  std::map<std::uint32_t, msg::FingerMode> modes_;
  std::vector<std::uint32_t> gone_;
};

}  // namespace palm::foxglove
