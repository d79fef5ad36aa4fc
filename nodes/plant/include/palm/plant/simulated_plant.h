#pragma once

// The simulated world's finger as a plant: joint states from palm_world on palm/finger/joint_state
// (this finger's partition), torques to it on palm/finger/actuation, over the finger node's own
// runtime (its participant, its checks and counts). The world reports each contact in the joint
// states (senses_contact).

#include <cstdint>
#include <memory>

#include "palm/plant/plant.h"
#include "palm/runtime/runtime.h"

namespace palm::plant {

class SimulatedPlant final : public Plant {
 public:
  /// `incarnation`: the finger process's, stamped on every actuation (the world takes only the
  /// holder's).
  SimulatedPlant(node::Runtime& rt, std::uint32_t finger_id, std::uint64_t incarnation)
      : rt_(rt), id_(finger_id), incarnation_(incarnation) {}

  Status Configure(msg::FingerDescriptor* descriptor) override;
  /// Joint states arrive on a listener thread (checked, finite and in range, by the runtime).
  Status Activate(Callbacks callbacks) override;
  /// kTimeout when the middleware failed the write (counted in the node's write_failures).
  Status Write(const msg::FingerActuation& actuation) override;
  Status Deactivate() override;
  Health health() const override { return {}; }
  msg::FingerKind kind() const override { return msg::FingerKind::kSimulated; }
  bool senses_contact() const override { return true; }

 private:
  node::Runtime& rt_;
  const std::uint32_t id_;
  const std::uint64_t incarnation_;
  std::unique_ptr<transport::Writer<msg::FingerActuation>> writer_;
  std::unique_ptr<transport::Reader<msg::JointState>> reader_;
};

}  // namespace palm::plant
