#pragma once

// Fencing of a finger id by the process that claims it (its incarnation): before announcing, the
// finger looks for another live incarnation of its id on the descriptor topic (TRANSIENT_LOCAL:
// every live finger's is delivered on match) and refuses to start if it finds one; while it is
// joining, the later of two processes started together yields (core::OnOwnIdClaimed). Per finger,
// no globals: several fingers of one process each have their own.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>

#include "palm/runtime/runtime.h"

namespace palm::node {

class IdClaim {
 public:
  /// Starts listening to `id`'s descriptors (this finger's partition) on `rt`.
  IdClaim(Runtime& rt, std::uint32_t id, std::uint64_t incarnation);
  /// Waits up to the claim window from construction for another live incarnation of the id: false
  /// (the reason on the log, refused() true) when one holds it, or when the node must stop.
  bool Claim();
  /// The finger announced itself now (the joining window starts).
  void OnAnnounced();
  /// Another process keeps the id: this one must leave (exit status 1).
  bool yield() const { return yield_.load(); }
  /// Claim() found the id held by another process.
  bool refused() const { return refused_; }

 private:
  void OnClaimed(const msg::FingerDescriptor& d);  // on a listener thread
  Runtime& rt_;
  const std::uint32_t id_;
  const std::uint64_t incarnation_;
  const std::chrono::steady_clock::time_point since_;
  std::atomic<bool> yield_{false};
  bool refused_ = false;
  // Under rt_.mutex(): another live incarnation of the id, as last seen.
  std::uint64_t other_ = 0, other_logged_ = 0;
  std::string other_host_;
  std::chrono::steady_clock::time_point announced_at_{};
  std::unique_ptr<transport::Reader<msg::FingerDescriptor>> reader_;
};

}  // namespace palm::node
