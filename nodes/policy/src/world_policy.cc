#include "palm/policy/world_policy.h"

#include <algorithm>
#include <cmath>

namespace palm::core {

double WorldPolicySettings::StaleGrace() const {
  return StaleGraceSeconds(period_s, deadline_s);
}

std::uint64_t WorldPolicySettings::FreshSteps() const {
  return static_cast<std::uint64_t>(std::ceil(deadline_s / period_s));
}

void ActuationBook::Join(std::uint32_t id) {
  fingers_.try_emplace(id);
}

void ActuationBook::Leave(std::uint32_t id) {
  fingers_.erase(id);
}

void ActuationBook::Depart(std::uint32_t id) {
  auto it = fingers_.find(id);
  if (it != fingers_.end()) it->second.departed = true;
}

void ActuationBook::Return(std::uint32_t id) {
  auto it = fingers_.find(id);
  if (it != fingers_.end()) it->second.departed = false;
}

std::vector<std::uint32_t> ActuationBook::ids() const {
  std::vector<std::uint32_t> out;
  Ids(&out);
  return out;
}

void ActuationBook::Ids(std::vector<std::uint32_t>* out) const {
  out->clear();
  out->reserve(fingers_.size());
  for (const auto& [id, f] : fingers_) out->push_back(id);
}

ActuationBook::Accepted ActuationBook::OnActuation(const msg::FingerActuation& a, TimePoint) {
  auto it = fingers_.find(a.finger_id);
  if (it == fingers_.end()) return Accepted::kNoSuchFinger;
  Finger& f = it->second;
  const bool was_stale = f.stale;
  f.actuation = a;
  f.has_actuation = true;
  f.stale = false;
  return was_stale ? Accepted::kAnswersAgain : Accepted::kAccepted;
}

bool ActuationBook::OnDeadlineMissed(std::uint32_t id, TimePoint now) {
  auto it = fingers_.find(id);
  if (it == fingers_.end() || it->second.stale) return false;
  it->second.stale = true;
  it->second.stale_at = now;
  return true;
}

void ActuationBook::OnCommanded(std::uint32_t id) {
  auto it = fingers_.find(id);
  if (it != fingers_.end()) it->second.commanded = true;
}

bool ActuationBook::Complete(std::uint64_t k, TimePoint now, bool first) const {
  const Duration grace = Seconds(s_.StaleGrace());
  for (const auto& [id, f] : fingers_) {
    if (f.departed) continue;
    if (first && (!f.has_actuation || !f.commanded)) return false;
    const bool waited_for = s_.lockstep || !f.stale || now - f.stale_at < grace;
    if (f.has_actuation && waited_for && f.actuation.step != k) return false;
  }
  return true;
}

bool ActuationBook::AnyAnswered(std::uint64_t k) const {
  for (const auto& [id, f] : fingers_) {
    if (!f.departed && f.has_actuation && f.actuation.step == k) return true;
  }
  return false;
}

std::vector<std::uint32_t> ActuationBook::Missing(std::uint64_t k, bool first) const {
  std::vector<std::uint32_t> out;
  for (const auto& [id, f] : fingers_) {
    if (!f.departed && (f.has_actuation || first) && (!f.has_actuation || f.actuation.step != k)) {
      out.push_back(id);
    }
  }
  return out;
}

std::vector<msg::FingerActuation> ActuationBook::ToApply(std::uint64_t k, std::uint64_t* current,
                                                         std::uint64_t* late) const {
  std::vector<msg::FingerActuation> out;
  ToApply(k, current, late, &out);
  return out;
}

void ActuationBook::ToApply(std::uint64_t k, std::uint64_t* current, std::uint64_t* late,
                            std::vector<msg::FingerActuation>* out) const {
  out->clear();
  const std::uint64_t fresh_steps = s_.FreshSteps();
  for (const auto& [id, f] : fingers_) {
    if (!f.has_actuation) continue;
    // Realtime: counted in steps, not seconds, so a stall of the world itself does not age its
    // fingers' answers.
    const bool fresh = s_.lockstep ? f.actuation.step == k : f.actuation.step + fresh_steps >= k;
    if (!fresh) continue;
    if (f.actuation.step == k) {
      ++*current;
    } else {
      ++*late;
    }
    out->push_back(f.actuation);
  }
}

LockstepCollector::Action LockstepCollector::Next(TimePoint now, bool complete) {
  if (complete) return Action::kIntegrate;
  if (now >= end_) return Action::kGiveUp;
  if (now >= next_resend_) {
    ++resends_;
    next_resend_ = now + resend_;
    return Action::kResend;
  }
  return Action::kWait;
}

TimePoint RealtimeTicker::NextTick() {
  tick_ += Seconds(s_.period_s);
  latest_ = tick_ + Seconds(s_.deadline_s - s_.period_s);
  return latest_;
}

TimePoint RealtimeTicker::AfterCollect(TimePoint now, bool all) {
  if (!all) ++late_;
  if (now > tick_) ++overrun_;
  if (now > latest_) {
    tick_ = now;
    ++restarts_;
  }
  return tick_;
}

}  // namespace palm::core
