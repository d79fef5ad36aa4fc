#include "palm/bridge/dynamixel/hand_bus.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace palm::bridge::dxl {
namespace {

using Clock = std::chrono::steady_clock;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// A set-up transaction that times out is tried again: at least this many attempts...
constexpr int kAttempts = 3;
// ... and for this long, so that a stall of the host is not taken for a missing servo.
constexpr auto kPersistence = std::chrono::milliseconds(300);
// Hardware Error Status not read yet (bits 6 and 7 are always 0 in a real one).
constexpr std::uint8_t kHwUnknown = 0xFF;
// Cycles between pings of a silent servo.
constexpr int kProbeCycles = 20;
// A servo's Return Delay Time is not known before set-up: transactions allow for the largest.
constexpr auto kUnknownReturnDelay = std::chrono::microseconds(508);

}  // namespace

struct HandBus::Op {
  enum class Kind : std::uint8_t { kPing, kWrite, kRead };
  enum class Check : std::uint8_t { kNone, kHardwareOk, kLimit, kEquals };
  Kind kind;
  int joint;
  std::uint16_t address = 0;
  std::uint8_t size = 1;
  std::int32_t value = 0;  // to write, or expected (kEquals)
  bool is_signed = false;
  Check check = Check::kNone;
  const char* what = "";
  bool best_effort = false;  // a failure is noted and the job goes on (shutdown)
};

struct HandBus::Job {
  std::uint64_t ticket;
  std::size_t finger;
  State running;  // the finger's state while the job runs
  State on_ok;
  std::vector<Op> ops;
  std::size_t next = 0;
  int attempts = 0;
  Clock::time_point first{};
  std::string noted;  // best-effort failures
};

HandBus::HandBus(BusConfig config, SerialLink link)
    : config_((config.Validate(), std::move(config))),
      link_(std::make_unique<SerialLink>(std::move(link))) {
  BusOptions bo;
  bo.baud = config_.baud;
  bo.return_delay = std::chrono::microseconds(config_.return_delay_us);
  bo.timeout_margin = std::chrono::microseconds(config_.timeout_margin_us);
  bus_ = std::make_unique<DxlBus>(*link_, bo);
  for (std::size_t i = 0; i < config_.fingers.size(); ++i) {
    Finger f;
    f.config = config_.Finger(i);
    f.model = &f.config.model_info();
    f.torque_per_amp =
        f.config.torque_per_amp > 0 ? f.config.torque_per_amp : f.model->torque_per_amp;
    fingers_.push_back(std::move(f));
  }
  for (Finger& f : fingers_) {
    const double limit_a =
        f.config.current_limit_a > 0 ? f.config.current_limit_a : f.model->max_current_a();
    f.limit_counts = static_cast<int>(std::floor(limit_a / f.model->current_unit_a + 1e-9));
  }
  const std::size_t n = config_.fingers.size() * 2;
  ids_.resize(n);
  read_ids_.resize(n);
  goals_.resize(2 * n);
  data_.resize(kFeedbackLength * n);
  wd_.resize(n);
  replies_.resize(n);
  slot_.resize(n);
}

HandBus::~HandBus() = default;

std::string HandBus::Name(const Finger& f, int j) const {
  return "servo " + std::to_string(f.config.ids[j]);
}

std::chrono::nanoseconds HandBus::CycleWireTime(std::size_t servos) const {
  const std::size_t sync_write = InstructionPacketBytes(4 + servos * (1 + 2));
  const std::size_t sync_read = InstructionPacketBytes(4 + servos);
  const std::size_t answers = servos * StatusPacketBytes(kFeedbackLength);
  return bus_->WireTime(sync_write + sync_read + answers) +
         static_cast<std::int64_t>(servos) * std::chrono::microseconds(config_.return_delay_us);
}

std::int16_t HandBus::GoalCounts(std::size_t fi, int j, double tau) const {
  const Finger& f = fingers_[fi];
  if (!std::isfinite(tau)) return 0;
  const double amps = f.config.direction[j] * tau / (f.config.gear_ratio * f.torque_per_amp);
  double counts = std::round(amps / f.model->current_unit_a);
  if (std::abs(counts) > f.limit_counts) counts = std::copysign(f.limit_counts, counts);
  return static_cast<std::int16_t>(counts);
}

double HandBus::TorqueLimit(std::size_t fi) const {
  const Finger& f = fingers_[fi];
  return f.limit_counts * f.model->current_unit_a * f.torque_per_amp * f.config.gear_ratio;
}

void HandBus::SetTorque(std::size_t fi, const std::array<double, 2>& tau) {
  for (int j = 0; j < 2; ++j) fingers_[fi].goal[j] = GoalCounts(fi, j, tau[j]);
}

bool HandBus::NeedsSetup(std::size_t fi) const {
  const Finger& f = fingers_[fi];
  return f.state == State::kActive &&
         (f.watchdog_expired[0] || f.watchdog_expired[1] || f.back[0] || f.back[1]);
}

bool HandBus::JobsPending() const {
  return !jobs_.empty();
}

std::uint64_t HandBus::Queue(std::size_t fi, State state, State on_ok, std::vector<Op> ops) {
  // A newer job of the same finger replaces one not started yet (the front one runs).
  for (std::size_t k = 1; k < jobs_.size(); ++k) {
    if (jobs_[k].finger == fi) {
      jobs_.erase(jobs_.begin() + static_cast<std::ptrdiff_t>(k));
      break;
    }
  }
  fingers_[fi].state = state;
  const std::uint64_t ticket = next_ticket_++;
  jobs_.push_back(Job{ticket, fi, state, on_ok, std::move(ops)});
  return ticket;
}

std::uint64_t HandBus::StartIdentify(std::size_t fi) {
  using K = Op::Kind;
  using C = Op::Check;
  std::vector<Op> ops;
  for (int j = 0; j < 2; ++j) {
    ops.push_back({K::kPing, j});
    ops.push_back({K::kWrite, j, addr::kTorqueEnable, 1, 0, false, C::kNone, "torque off"});
    ops.push_back({K::kRead, j, addr::kHardwareErrorStatus, 1, 0, false, C::kHardwareOk,
                   "hardware error status"});
    ops.push_back({K::kRead, j, addr::kCurrentLimit, 2, 0, false, C::kLimit, "current limit"});
  }
  return Queue(fi, State::kIdentifying, State::kIdle, std::move(ops));
}

std::uint64_t HandBus::StartSetup(std::size_t fi) {
  using K = Op::Kind;
  using C = Op::Check;
  std::vector<Op> ops;
  const int watchdog_units = config_.watchdog_ms / 20;
  for (int j = 0; j < 2; ++j) {
    ops.push_back({K::kPing, j});
    ops.push_back({K::kWrite, j, addr::kTorqueEnable, 1, 0, false, C::kNone, "torque off"});
    ops.push_back({K::kWrite, j, addr::kBusWatchdog, 1, 0, false, C::kNone, "bus watchdog clear"});
    ops.push_back({K::kWrite, j, addr::kReturnDelayTime, 1, config_.return_delay_us / 2, false,
                   C::kNone, "return delay time"});
    ops.push_back({K::kWrite, j, addr::kOperatingMode, 1, static_cast<int>(OperatingMode::kCurrent),
                   false, C::kNone, "operating mode"});
    ops.push_back({K::kRead, j, addr::kHardwareErrorStatus, 1, 0, false, C::kHardwareOk,
                   "hardware error status"});
    ops.push_back({K::kRead, j, addr::kCurrentLimit, 2, 0, false, C::kLimit, "current limit"});
  }
  for (int j = 0; j < 2; ++j) {
    // The mode switch set Goal Current to the limit: 0 before torque on.
    ops.push_back({K::kWrite, j, addr::kGoalCurrent, 2, 0, false, C::kNone, "goal current 0"});
    ops.push_back({K::kWrite, j, addr::kTorqueEnable, 1, 1, false, C::kNone, "torque on"});
    ops.push_back({K::kRead, j, addr::kOperatingMode, 1, 0, false, C::kEquals, "operating mode"});
    ops.push_back({K::kRead, j, addr::kTorqueEnable, 1, 1, false, C::kEquals, "torque enable"});
  }
  // The watchdog last: from here on the cycle must keep the bus busy.
  for (int j = 0; j < 2; ++j) {
    ops.push_back(
        {K::kWrite, j, addr::kBusWatchdog, 1, watchdog_units, false, C::kNone, "bus watchdog"});
    ops.push_back(
        {K::kRead, j, addr::kBusWatchdog, 1, watchdog_units, true, C::kEquals, "bus watchdog"});
  }
  return Queue(fi, State::kSettingUp, State::kActive, std::move(ops));
}

std::uint64_t HandBus::StartShutdown(std::size_t fi) {
  using K = Op::Kind;
  using C = Op::Check;
  std::vector<Op> ops;
  for (int j = 0; j < 2; ++j) {
    ops.push_back(
        {K::kWrite, j, addr::kGoalCurrent, 2, 0, false, C::kNone, "goal current 0", true});
  }
  for (int j = 0; j < 2; ++j) {
    ops.push_back({K::kWrite, j, addr::kTorqueEnable, 1, 0, false, C::kNone, "torque off", true});
  }
  return Queue(fi, State::kStopping, State::kIdle, std::move(ops));
}

void HandBus::Finish(bool ok, const std::string& why) {
  Job& job = jobs_.front();
  Finger& f = fingers_[job.finger];
  if (ok && job.on_ok == State::kActive) {
    f.missed_in_row = {};
    f.hw_error = {};
    f.result_error = {};
    f.watchdog_expired = {};
    f.silent = {};
    f.back = {};
    f.health = {};
    f.feedback = {};
  } else if (ok && job.running == State::kStopping) {
    f.health = {false, job.noted.empty() ? "shut down" : job.noted};
  } else if (ok) {
    f.health = {false, "identified, not active"};
  } else {
    f.health = {false, why};
  }
  f.finished = job.ticket;
  f.finished_ok = ok;
  f.state = ok ? job.on_ok : State::kIdle;
  jobs_.erase(jobs_.begin());
}

bool HandBus::Step() {
  if (jobs_.empty()) return false;
  Job& job = jobs_.front();
  Finger& f = fingers_[job.finger];
  if (job.next >= job.ops.size()) {
    Finish(true, "");
    return true;
  }
  const Op& op = job.ops[job.next];
  const std::uint8_t id = f.config.ids[op.joint];
  ErrorByte e;
  TxStatus s = TxStatus::kOk;
  std::int32_t v = 0;
  bus_->set_return_delay(kUnknownReturnDelay);
  switch (op.kind) {
    case Op::Kind::kPing: {
      std::uint16_t model = 0;
      std::uint8_t fw = 0;
      s = bus_->Ping(id, &model, &fw, &e);
      v = model;
      break;
    }
    case Op::Kind::kWrite:
      s = bus_->WriteValue(id, op.address, op.size, op.value, &e);
      break;
    case Op::Kind::kRead:
      s = bus_->ReadValue(id, op.address, op.size, op.is_signed, &v, &e);
      break;
  }
  bus_->set_return_delay(std::chrono::microseconds(config_.return_delay_us));
  ++stats_.steps;
  std::string err;
  if (s == TxStatus::kTimeout || s == TxStatus::kBadReply) {
    const auto now = Clock::now();
    if (job.attempts == 0) job.first = now;
    ++job.attempts;
    if (job.attempts < kAttempts || now - job.first < kPersistence) return true;  // again
    err = op.kind == Op::Kind::kPing ? std::string("no answer to ping")
                                     : std::string(op.what) + ": " + ToString(s);
  } else if (s == TxStatus::kStatusError && e.result() != ResultCode::kOk) {
    err = std::string(op.kind == Op::Kind::kPing ? "ping" : op.what) + ": " + ToString(e.result());
  } else if (s != TxStatus::kOk && s != TxStatus::kStatusError) {
    err = std::string(op.kind == Op::Kind::kPing ? "ping" : op.what) + ": " + ToString(s);
  } else {
    // Answered (an alert alone is checked through Hardware Error Status).
    switch (op.kind == Op::Kind::kPing ? Op::Check::kNone : op.check) {
      case Op::Check::kNone:
        break;
      case Op::Check::kHardwareOk:
        if (v != 0) {
          f.hw_error[op.joint] = static_cast<std::uint8_t>(v);
          err = DescribeHardwareError(static_cast<std::uint8_t>(v)) +
                " (reboot the servo to clear it)";
        }
        break;
      case Op::Check::kLimit:
        if (v < f.limit_counts) f.limit_counts = v;
        break;
      case Op::Check::kEquals:
        if (v != op.value) {
          err = "read back " + std::string(op.what) + " " + std::to_string(v) + " (expected " +
                std::to_string(op.value) + ")";
        }
        break;
    }
    if (op.kind == Op::Kind::kPing && v != f.model->model_number) {
      const ModelInfo* found = ModelByNumber(static_cast<std::uint16_t>(v));
      err = "model number " + std::to_string(v) + " (" +
            (found ? std::string(found->name) : std::string("unknown")) + "), the config says " +
            f.config.model + " (" + std::to_string(f.model->model_number) + ")";
    }
  }
  job.attempts = 0;
  if (!err.empty()) {
    if (!op.best_effort) {
      Finish(false, Name(f, op.joint) + ": " + err);
      return true;
    }
    if (!job.noted.empty()) job.noted += "; ";
    job.noted += Name(f, op.joint) + ": " + err;
  }
  if (++job.next >= job.ops.size()) Finish(true, "");
  return true;
}

void HandBus::Cycle() {
  std::size_t n = 0, nr = 0;
  for (std::size_t fi = 0; fi < fingers_.size(); ++fi) {
    Finger& f = fingers_[fi];
    if (f.state != State::kActive) continue;
    f.feedback.fresh = {false, false};
    for (int j = 0; j < 2; ++j) {
      ids_[n] = f.config.ids[j];
      PutU16(&goals_[2 * n], static_cast<std::uint16_t>(f.goal[j]));
      ++n;
      // A servo silent for `miss_limit` cycles is left out of the sync read (so that the others'
      // cycle does not wait for it each time) and pinged now and then instead.
      if (f.silent[j]) continue;
      read_ids_[nr] = f.config.ids[j];
      slot_[nr] = {fi, j};
      ++nr;
    }
  }
  if (n == 0) return;
  ++stats_.cycles;
  ++stats_.sync_writes;
  if (nr > 0) ++stats_.sync_reads;
  stats_.servos_last = n;
  const std::span<const std::uint8_t> rids(read_ids_.data(), nr);
  const TxStatus s = bus_->SyncWriteRead(
      addr::kGoalCurrent, 2, {ids_.data(), n}, {goals_.data(), 2 * n}, kFeedbackAddress,
      kFeedbackLength, rids, {data_.data(), kFeedbackLength * nr}, {replies_.data(), nr});
  if (s == TxStatus::kLinkDown) {
    const std::string why =
        "serial link: " + (link_->last_error().empty() ? std::string("down") : link_->last_error());
    for (Finger& f : fingers_) {
      if (f.state == State::kActive) f.health = {false, why};
    }
    return;
  }
  for (std::size_t k = 0; k < nr; ++k) {
    Finger& f = fingers_[slot_[k].first];
    const int j = slot_[k].second;
    f.result_error[j].clear();
    if (!replies_[k].answered) {
      if (++f.missed_in_row[j] >= f.config.miss_limit) f.silent[j] = true;
      continue;
    }
    f.missed_in_row[j] = 0;
    const ErrorByte e = replies_[k].error;
    if (e.result() != ResultCode::kOk) {
      f.result_error[j] = std::string("status error: ") + ToString(e.result());
    }
    if (e.alert()) {
      if (f.hw_error[j] == 0 || f.hw_error[j] == kHwUnknown) {
        // Onset of a hardware error: read which (again next cycle if that read is lost; the alert
        // stays until a reboot).
        std::int32_t st = 0;
        ErrorByte e2;
        const TxStatus rs =
            bus_->ReadValue(read_ids_[k], addr::kHardwareErrorStatus, 1, false, &st, &e2);
        const bool known = (rs == TxStatus::kOk || rs == TxStatus::kStatusError) && st != 0;
        f.hw_error[j] = known ? static_cast<std::uint8_t>(st) : kHwUnknown;
      }
    } else {
      f.hw_error[j] = 0;
    }
    if (e.result() != ResultCode::kOk) continue;
    const std::uint8_t* p = &data_[k * kFeedbackLength];
    const double amps = static_cast<std::int16_t>(GetU16(p)) * f.model->current_unit_a;
    const double rpm = static_cast<std::int32_t>(GetU32(p + 2)) * kVelocityUnitRpm;
    const double theta = static_cast<std::int32_t>(GetU32(p + 6)) * kTwoPi / kPulsesPerRev;
    const int d = f.config.direction[j];
    f.feedback.q[j] = f.config.zero_offset[j] + d * theta / f.config.gear_ratio;
    f.feedback.dq[j] = d * rpm * kTwoPi / 60.0 / f.config.gear_ratio;
    f.feedback.tau[j] = d * f.config.gear_ratio * f.torque_per_amp * amps;
    f.feedback.fresh[j] = true;
  }
  if (++cycles_since_probe_ >= kProbeCycles) {
    // One silent servo (round robin) is pinged: when it answers again, its finger is set up again
    // (a servo that lost power comes back torque off).
    cycles_since_probe_ = 0;
    for (std::size_t m = 0; m < 2 * fingers_.size(); ++m) {
      probe_next_ = (probe_next_ + 1) % (2 * fingers_.size());
      Finger& f = fingers_[probe_next_ / 2];
      const int j = static_cast<int>(probe_next_ % 2);
      if (f.state != State::kActive || !f.silent[j] || f.back[j]) continue;
      ++stats_.probes;
      ErrorByte e;
      std::uint16_t model = 0;
      std::uint8_t fw = 0;
      const TxStatus ps = bus_->Ping(f.config.ids[j], &model, &fw, &e);
      if (ps == TxStatus::kOk || ps == TxStatus::kStatusError) {
        f.back[j] = true;
        f.missed_in_row[j] = 0;
      }
      break;
    }
  }
  if (nr > 0 && ++cycles_since_check_ >= config_.watchdog_check_cycles) {
    // The feedback block does not cover Bus Watchdog (98): a stall longer than the watchdog (the
    // servos stopped and refuse goals) is found here, for every servo in one sync read.
    cycles_since_check_ = 0;
    ++stats_.watchdog_reads;
    bus_->SyncRead(addr::kBusWatchdog, 1, rids, {wd_.data(), nr}, {replies_.data(), nr});
    for (std::size_t k = 0; k < nr; ++k) {
      if (replies_[k].answered && static_cast<std::int8_t>(wd_[k]) == kBusWatchdogError) {
        fingers_[slot_[k].first].watchdog_expired[slot_[k].second] = true;
      }
    }
  }
  for (Finger& f : fingers_) {
    if (f.state == State::kActive) UpdateHealth(f);
  }
}

void HandBus::UpdateHealth(Finger& f) {
  std::string why;
  auto add = [&](const std::string& s) {
    if (!why.empty()) why += "; ";
    why += s;
  };
  for (int j = 0; j < 2; ++j) {
    if (f.hw_error[j] != 0) {
      add(Name(f, j) + ": " +
          (f.hw_error[j] == kHwUnknown ? std::string("hardware error (alert)")
                                       : DescribeHardwareError(f.hw_error[j])));
    }
    if (!f.result_error[j].empty()) add(Name(f, j) + ": " + f.result_error[j]);
    if (f.watchdog_expired[j]) {
      add(Name(f, j) + ": bus watchdog expired (no packet for " +
          std::to_string(config_.watchdog_ms) + " ms; set up again)");
    }
    if (f.back[j]) {
      add(Name(f, j) + ": answers again after a silence (set up again)");
    } else if (f.silent[j]) {
      add(Name(f, j) + ": no answer (none valid for " + std::to_string(config_.miss_limit) +
          " cycles in a row, left out of the sync read, pinged)");
    }
  }
  f.health = {why.empty(), why};
}

}  // namespace palm::bridge::dxl
