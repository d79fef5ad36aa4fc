// The finger joining the hand (its plant configured, its id claimed, its descriptor announced)
// and leaving it (released, LEAVING said, its instances disposed).

#include <unistd.h>

#include "finger_node_impl.h"
#include "palm/hand/descriptor.h"

namespace palm::nodes {

bool FingerNode::Impl::Announce(msg::FingerDescriptor* descriptor) {
  if (const plant::Status s = plant_->Configure(descriptor); s != plant::Status::kOk) {
    node::Log("error: the plant could not be configured: %s (%s)", plant::ToString(s),
              plant_->health().why.c_str());
    return false;
  }
  if (plant_->kind() != msg::FingerKind::kSimulated) {
    // The linkage came from the hardware: so does the workspace the coordinator plans in.
    try {
      hand::FillWorkspace(descriptor);
    } catch (const std::exception& e) {
      node::Log("error: the hardware's linkage gives no workspace: %s", e.what());
      return false;
    }
  }
  char host[64] = {};
  gethostname(host, sizeof host - 1);
  descriptor->host = host;
  descriptor->process = o_.process.empty() ? o_.node.name : o_.process;
  descriptor->kind = plant_->kind();
  descriptor->stamp_ns = node::NowNs();
  descriptor->incarnation = incarnation_;
  if (!claim_.Claim()) return false;  // refused: another process holds the id
  if (!descriptor_writer_->Write(*descriptor)) {
    node::Log("error: the descriptor of finger %u could not be written", o_.id);
    return false;
  }
  claim_.OnAnnounced();
  std::lock_guard lock(rt_.mutex());
  supervisor_.OnAnnounced(clock_.Now());
  return true;
}

void FingerNode::Impl::Leave() {
  const std::uint64_t step = state_.value().step;
  for (const auto action : core::FingerSupervisor::LeaveSequence()) {
    switch (action) {
      case core::FingerSupervisor::LeaveAction::kZeroTorque: {
        msg::FingerActuation release;
        release.finger_id = o_.id;
        release.step = step;
        release.stamp_ns = node::NowNs();
        if (plant_->Write(release) != plant::Status::kOk) ++rt_.counters().write_failures;
        break;
      }
      case core::FingerSupervisor::LeaveAction::kAnnounceLeaving: {
        msg::FingerState leaving = state_.value();
        leaving.finger_id = o_.id;
        leaving.incarnation = incarnation_;
        leaving.mode = msg::FingerMode::kLeaving;
        leaving.stamp_ns = node::NowNs();
        (void)state_writer_->Write(leaving);  // counted on failure; the disposal follows
        break;
      }
      case core::FingerSupervisor::LeaveAction::kFinalDiagnostics:
        rt_.Report(step);
        break;
      case core::FingerSupervisor::LeaveAction::kDeactivatePlant:
        if (plant_->Deactivate() != plant::Status::kOk) ++rt_.counters().write_failures;
        break;
      case core::FingerSupervisor::LeaveAction::kDisposeState: {
        msg::FingerState key;
        key.finger_id = o_.id;
        (void)state_writer_->Dispose(key);  // counted on failure; the lease ends it then
        break;
      }
      case core::FingerSupervisor::LeaveAction::kDisposeDescriptor: {
        msg::FingerDescriptor key;
        key.finger_id = o_.id;
        (void)descriptor_writer_->Dispose(key);  // counted on failure; the lease ends it then
        break;
      }
    }
  }
  node::Log("finger %u left after %llu cycles", o_.id,
            static_cast<unsigned long long>(rt_.loop().count()));
}

}  // namespace palm::nodes
