#include "palm/runtime/id_claim.h"

#include "palm/policy/membership_policy.h"

namespace palm::node {

IdClaim::IdClaim(Runtime& rt, std::uint32_t id, std::uint64_t incarnation)
    : rt_(rt), id_(id), incarnation_(incarnation), since_(std::chrono::steady_clock::now()) {
  reader_ = rt_.Reader(topic::kFingerDescriptor,
                       {.filter =
                            [this](const msg::FingerDescriptor& d) {
                              return d.finger_id == id_ && d.incarnation != 0 &&
                                     d.incarnation != incarnation_;
                            },
                        .on_valid = [this](const msg::FingerDescriptor& d) { OnClaimed(d); }},
                       {.deadline = false, .finger = id_});  // its own partition: its id's claims
}

bool IdClaim::Claim() {
  // [s] discovery on one network takes 5-20 ms, mostly; a finger that joins must be used within a
  // second, so the window is short: a duplicate it misses yields after announcing (OnClaimed).
  constexpr double kWindow = 0.1;
  std::unique_lock lock(rt_.mutex());
  rt_.WaitUntil(lock, since_ + core::Seconds(kWindow), [&] { return other_ != 0; });
  if (other_ != 0) {
    Log("error: finger %u is already live (incarnation %llx on %s): not starting a second process "
        "with --id %u (this one: incarnation %llx)",
        id_, static_cast<unsigned long long>(other_), other_host_.c_str(), id_,
        static_cast<unsigned long long>(incarnation_));
    refused_ = true;
    return false;
  }
  return !rt_.stopping();
}

void IdClaim::OnAnnounced() {
  std::lock_guard lock(rt_.mutex());
  announced_at_ = std::chrono::steady_clock::now();
}

void IdClaim::OnClaimed(const msg::FingerDescriptor& d) {
  constexpr double kJoining = 3.0;  // [s] two processes started together see each other by then
  {
    std::lock_guard lock(rt_.mutex());
    const auto now = std::chrono::steady_clock::now();
    const double since = announced_at_ == std::chrono::steady_clock::time_point{}
                             ? -1.0
                             : core::ToSeconds(now - announced_at_);
    other_ = d.incarnation;
    other_host_ = d.host;
    const auto verdict = core::OnOwnIdClaimed(incarnation_, d.incarnation, since, kJoining);
    if (verdict == core::SelfClaim::kYield && !yield_) {
      Log("error: finger %u is claimed by an earlier process too (incarnation %llx on %s); this "
          "one (incarnation %llx) gives the id up and leaves",
          id_, static_cast<unsigned long long>(d.incarnation), d.host.c_str(),
          static_cast<unsigned long long>(incarnation_));
      yield_ = true;
    } else if (verdict == core::SelfClaim::kKeep && other_logged_ != d.incarnation) {
      other_logged_ = d.incarnation;
      (void)rt_.counters().CountRefusal(topics::kFingerDescriptor, Refusal::kIdHeld);
      Log("incarnation %llx on %s claims finger %u too: this finger (incarnation %llx) is in use "
          "and keeps running; the hand fences the other",
          static_cast<unsigned long long>(d.incarnation), d.host.c_str(), id_,
          static_cast<unsigned long long>(incarnation_));
    }
  }
  rt_.Notify();
}

}  // namespace palm::node
