#include "palm/core/membership_policy.h"

namespace palm::core {

std::uint64_t MakeIncarnation(std::int64_t now_ns, std::uint64_t random) {
  const auto ms = static_cast<std::uint64_t>(now_ns > 0 ? now_ns / 1'000'000 : 0);
  const std::uint64_t v = (ms << 20) | (random & 0xFFFFFull);
  return v != 0 ? v : 1;
}

SelfClaim OnOwnIdClaimed(std::uint64_t mine, std::uint64_t other, double since_announced_s) {
  if (other == 0 || other == mine) return SelfClaim::kKeep;
  return since_announced_s < 0.0 ? SelfClaim::kRefuseToStart : SelfClaim::kKeep;
}

OwnClaim::Command OwnClaim::OnCommand(std::uint64_t holder, TimePoint now) {
  if (holder == 0) return Command::kNobodys;
  if (holder == mine_) {
    others_ = false;
    other_ = 0;
    return Command::kMine;
  }
  if (!others_) {
    others_ = true;
    others_since_ = now;
  }
  other_ = holder;
  return Command::kOthers;
}

bool OwnClaim::MustYield(TimePoint now) const {
  return others_ && ToSeconds(now - others_since_) >= yield_after_s_;
}

FingerClaims::AnnounceDecision FingerClaims::OnDescriptor(std::uint32_t id,
                                                          std::uint64_t incarnation,
                                                          TimePoint now) {
  if (incarnation == 0) return {Announce::kNoIncarnation, Holder(id), 0.0};
  auto it = holders_.find(id);
  if (auto k = contenders_.find(id); k != contenders_.end() && k->second.incarnation == incarnation) {
    if (it == holders_.end() || ToSeconds(now - it->second.heard) > s_.silent_after_s) {
      contenders_.erase(k);
    }
  }
  if (it == holders_.end()) {
    std::int64_t evicted = -1;
    if (s_.max_members > 0 && holders_.size() >= s_.max_members) {
      // Room from a member that never answered, the longest admitted first.
      auto phantom = holders_.end();
      for (auto h = holders_.begin(); h != holders_.end(); ++h) {
        if (h->second.answered || ToSeconds(now - h->second.admitted) <= s_.silent_after_s) continue;
        if (phantom == holders_.end() || h->second.admitted < phantom->second.admitted) phantom = h;
      }
      if (phantom == holders_.end()) return {Announce::kSetFull, 0, 0.0};
      evicted = phantom->first;
      contenders_.erase(phantom->first);
      holders_.erase(phantom);
    }
    holders_[id] = {.incarnation = incarnation, .heard = now, .admitted = now};
    return {Announce::kAdmit, 0, 0.0, evicted};
  }
  Claim& c = it->second;
  const double silent = ToSeconds(now - c.heard);
  if (c.incarnation == incarnation) {
    c.heard = now;
    c.disposed = false;
    return {Announce::kRefresh, incarnation, silent};
  }
  const std::uint64_t before = c.incarnation;
  const bool never_answered = !c.answered && ToSeconds(now - c.admitted) > s_.silent_after_s;
  if (silent > s_.silent_after_s || never_answered) {
    c = {.incarnation = incarnation, .heard = now, .admitted = now};
    return {Announce::kTakeOver, before, silent > s_.silent_after_s ? silent : -1.0};
  }
  contenders_[id] = {incarnation, now};
  return {Announce::kRefuse, before, silent};
}

std::uint64_t FingerClaims::TakeContender(std::uint32_t id, TimePoint now) {
  auto it = contenders_.find(id);
  if (it == contenders_.end()) return 0;
  const Contender c = it->second;
  if (holders_.count(id) != 0) return 0;
  contenders_.erase(it);
  if (ToSeconds(now - c.heard) > s_.silent_after_s) return 0;
  holders_[id] = {.incarnation = c.incarnation, .heard = c.heard, .admitted = now};
  return c.incarnation;
}

FingerClaims::Sample FingerClaims::OnSample(std::uint32_t id, std::uint64_t incarnation,
                                            bool leaving, TimePoint now) {
  auto it = holders_.find(id);
  if (it == holders_.end()) return Sample::kNotMember;
  Claim& c = it->second;
  if (c.incarnation != incarnation) {
    if (auto k = contenders_.find(id); k != contenders_.end() && k->second.incarnation == incarnation) {
      if (leaving) {
        contenders_.erase(k);
      } else {
        k->second.heard = now;
      }
    }
    return Sample::kOtherIncarnation;
  }
  if (leaving) {
    holders_.erase(it);
    return Sample::kLeave;
  }
  c.heard = now;
  c.answered = true;
  c.disposed = false;
  return Sample::kPass;
}

bool FingerClaims::OnNoWriters(std::uint32_t id) { return holders_.erase(id) != 0; }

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
