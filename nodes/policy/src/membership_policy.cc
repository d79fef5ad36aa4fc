#include "palm/policy/membership_policy.h"

namespace palm::core {

std::uint64_t MakeIncarnation(std::int64_t now_ns, std::uint64_t random) {
  const auto ms = static_cast<std::uint64_t>(now_ns > 0 ? now_ns / 1'000'000 : 0);
  const std::uint64_t v = (ms << 20) | (random & 0xFFFFFull);
  return v != 0 ? v : 1;
}

SelfClaim OnOwnIdClaimed(std::uint64_t mine, std::uint64_t other, double since_announced_s,
                         double joining_s) {
  if (other == 0 || other == mine) return SelfClaim::kKeep;
  if (since_announced_s < 0.0) return SelfClaim::kRefuseToStart;
  if (since_announced_s <= joining_s && other < mine) return SelfClaim::kYield;
  return SelfClaim::kKeep;
}

FingerClaims::AnnounceDecision FingerClaims::OnDescriptor(std::uint32_t id,
                                                          std::uint64_t incarnation,
                                                          TimePoint now) {
  if (incarnation == 0) return {Announce::kNoIncarnation, Holder(id), 0.0};
  auto it = holders_.find(id);
  if (it == holders_.end()) {
    holders_[id] = {.incarnation = incarnation, .heard = now};
    return {Announce::kAdmit, 0, 0.0};
  }
  Claim& c = it->second;
  const double silent = ToSeconds(now - c.heard);
  if (c.incarnation == incarnation) {
    c.heard = now;
    c.disposed = false;
    return {Announce::kRefresh, incarnation, silent};
  }
  const std::uint64_t before = c.incarnation;
  if (silent > s_.silent_after_s) {
    c = {.incarnation = incarnation, .heard = now};
    return {Announce::kTakeOver, before, silent};
  }
  return {Announce::kRefuse, before, silent};
}

FingerClaims::Sample FingerClaims::OnSample(std::uint32_t id, std::uint64_t incarnation,
                                            bool leaving, TimePoint now) {
  auto it = holders_.find(id);
  if (it == holders_.end()) return Sample::kNotMember;
  Claim& c = it->second;
  if (c.incarnation != incarnation) return Sample::kOtherIncarnation;
  if (leaving) {
    holders_.erase(it);
    return Sample::kLeave;
  }
  c.heard = now;
  c.disposed = false;
  return Sample::kPass;
}

bool FingerClaims::OnNoWriters(std::uint32_t id) {
  return holders_.erase(id) != 0;
}

bool FingerClaims::OnDisposed(std::uint32_t id, TimePoint now) {
  auto it = holders_.find(id);
  if (it == holders_.end()) return false;
  if (!it->second.disposed) {
    it->second.disposed = true;
    it->second.disposed_at = now;
  }
  return true;
}

std::vector<std::uint32_t> FingerClaims::Expire(TimePoint now) {
  std::vector<std::uint32_t> out;
  for (auto it = holders_.begin(); it != holders_.end();) {
    const Claim& c = it->second;
    if (c.disposed && ToSeconds(now - c.disposed_at) > s_.disposed_silent_s &&
        ToSeconds(now - c.heard) > s_.disposed_silent_s) {
      out.push_back(it->first);
      it = holders_.erase(it);
    } else {
      ++it;
    }
  }
  return out;
}

std::uint64_t FingerClaims::Holder(std::uint32_t id) const {
  auto it = holders_.find(id);
  return it == holders_.end() ? 0 : it->second.incarnation;
}

}  // namespace palm::core
