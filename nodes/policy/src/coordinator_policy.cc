#include "palm/policy/coordinator_policy.h"

#include <algorithm>

namespace palm::core {

bool FingerStateBook::IsKnown(std::uint32_t id) const {
  auto it = slots_.find(id);
  return it != slots_.end() && it->second.known;
}

void FingerStateBook::ForgetUnknown(std::uint32_t id) {
  auto it = slots_.find(id);
  if (it != slots_.end() && !it->second.known) slots_.erase(it);
}

FingerStateBook::Accepted FingerStateBook::OnState(const msg::FingerState& s) {
  auto it = slots_.find(s.finger_id);
  if (it == slots_.end()) return Accepted::kNoSuchFinger;
  const bool was_stale = it->second.stale;
  it->second.state = s;
  it->second.has_state = true;
  it->second.stale = false;
  return was_stale ? Accepted::kBackIn : Accepted::kAccepted;
}

void FingerStateBook::Depart(std::uint32_t id) {
  auto it = slots_.find(id);
  if (it != slots_.end()) it->second.departed = true;
}

bool FingerStateBook::OnDeadlineMissed(std::uint32_t id, TimePoint now) {
  auto it = slots_.find(id);
  if (it == slots_.end() || it->second.stale) return false;
  it->second.stale = true;
  it->second.stale_at = now;
  return true;
}

bool FingerStateBook::StatesComplete(std::uint64_t step, bool first, TimePoint now) const {
  return std::all_of(slots_.begin(), slots_.end(), [&](const auto& kv) {
    const Slot& f = kv.second;
    // After the first cycle a finger is waited for once it has sent a state: one taken in
    // mid-run gets joint states only from the world's next step on.
    return !Awaited(f, now) || (f.has_state ? f.state.step >= step : !first);
  });
}

std::string FingerStateBook::Missing(std::uint64_t step, TimePoint now) const {
  std::string out;
  for (const auto& [id, f] : slots_) {
    if (Awaited(f, now) && (!f.has_state || f.state.step < step)) {
      out += " " + std::to_string(id) + "@" +
             (f.has_state ? std::to_string(f.state.step) : std::string("none"));
    }
  }
  return out;
}

void FingerStateBook::Usable(std::uint64_t wrench_step, std::uint64_t object_step, bool lockstep,
                             std::vector<msg::FingerState>* out) const {
  out->clear();
  for (const auto& [id, f] : slots_) {
    const bool lagging = f.stale && f.state.step < object_step;
    if (f.known && !f.departed && f.has_state && !lagging &&
        (!lockstep || f.state.step == wrench_step)) {
      out->push_back(f.state);
    }
  }
}

WrenchSequencer::Action WrenchSequencer::OnWrench(std::uint64_t step) const {
  if (first_ || step > done_) return Action::kSolve;
  return step == done_ ? Action::kAgain : Action::kIgnore;
}

bool WrenchSequencer::SameFingers(std::span<const msg::FingerState> states,
                                  std::span<const msg::FingerCommand> commands) {
  return std::equal(states.begin(), states.end(), commands.begin(), commands.end(),
                    [](const msg::FingerState& s, const msg::FingerCommand& c) {
                      return s.finger_id == c.finger_id;
                    });
}

}  // namespace palm::core
