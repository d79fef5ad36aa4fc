#include "palm/policy/standby_policy.h"

#include <stdexcept>

namespace palm::core {

StandbyGate::StandbyGate(const StandbySettings& s) : s_(s) {
  if (s_.warm_cycles < 1) throw std::invalid_argument("standby: warm_cycles must be at least 1");
  if (!(s_.stall_s > 0.0)) throw std::invalid_argument("standby: stall_s must be positive");
  if (!(s_.min_warm_s >= 0.0)) throw std::invalid_argument("standby: min_warm_s must be >= 0");
  if (!(s_.listen_s >= 0.0)) throw std::invalid_argument("standby: listen_s must be >= 0");
}

void StandbyGate::Cold() {
  ++stalls_;
  warm_cycles_done_ = 0;
  cold_since_set_ = false;
  warm_ = false;
}

double StandbyGate::OnWake(TimePoint now) {
  const double gap = woke_ ? ToSeconds(now - last_wake_) : 0.0;
  woke_ = true;
  last_wake_ = now;
  if (gap <= s_.stall_s) return 0.0;
  Cold();
  return gap;
}

StandbyGate::Decision StandbyGate::OnCycle(TimePoint inputs_at, TimePoint now) {
  Decision d;
  if (ToSeconds(now - inputs_at) > s_.stall_s) {
    Cold();
    d.stalled = true;
    return d;
  }
  if (!warm_) {
    if (!cold_since_set_) {
      cold_since_set_ = true;
      cold_since_ = now;
    }
    ++warm_cycles_done_;
    warm_ = warm_cycles_done_ >= s_.warm_cycles && ToSeconds(now - cold_since_) >= s_.min_warm_s;
    d.became_warm = warm_;
  }
  const bool others_quiet = !heard_other_ || ToSeconds(now - other_at_) > s_.stall_s;
  d.alone = !warm_ && others_quiet && ToSeconds(now - cold_since_) >= s_.listen_s;
  d.write = warm_ || d.alone;
  return d;
}

}  // namespace palm::core
