#include "palm/plant/simulated_plant.h"

namespace palm::plant {

Status SimulatedPlant::Configure(msg::FingerDescriptor*) {
  writer_ = rt_.Writer(node::topic::kFingerActuation, /*deadline=*/true, id_);
  // A failed write or disposal is returned as a status, which the finger counts (once).
  writer_->CountFailuresIn(nullptr);
  return Status::kOk;
}

Status SimulatedPlant::Activate(Callbacks callbacks) {
  if (!writer_) return Status::kNotActive;
  reader_ = rt_.Reader(
      node::topic::kJointState,
      {.filter =
           [this](const msg::JointState& js) {
             if (js.finger_id == id_) return true;  // in its partition only its own belong
             node::Refuse(rt_.counters(), topics::kJointState, node::Refusal::kOtherPartition,
                          "refused a joint state of finger %u in finger %u's partition",
                          js.finger_id, id_);
             return false;
           },
       // Finite and in range (the runtime's checks): the finger's (it takes its own lock).
       .on_valid = std::move(callbacks.on_joints),
       // Only this finger's own instance: another finger's joint states stopping (it left) are
       // not this finger's misses.
       .on_deadline_missed =
           [this](const msg::JointState* key) { return key == nullptr || key->finger_id == id_; }},
      {.finger = id_});  // its own partition: its own joint states only
  return Status::kOk;
}

Status SimulatedPlant::Write(const msg::FingerActuation& a) {
  if (!writer_) return Status::kNotActive;
  msg::FingerActuation out = a;
  out.incarnation = incarnation_;  // the world takes only the holder's actuations
  return writer_->Write(out) ? Status::kOk : Status::kTimeout;
}

Status SimulatedPlant::Deactivate() {
  if (!writer_) return Status::kNotActive;
  msg::FingerActuation key;
  key.finger_id = id_;
  const bool disposed = writer_->Dispose(key);  // a failure is the status, counted by the finger
  reader_.reset();
  return disposed ? Status::kOk : Status::kTimeout;
}

}  // namespace palm::plant
