#include "palm/bridge/dynamixel/finger.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

namespace palm::bridge::dxl {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

[[noreturn]] void Bad(const std::string& field, const std::string& reason) {
  throw std::invalid_argument(field + ": " + reason);
}

// Set-up and shutdown transactions are retried on a timeout (a first packet after opening an
// adapter, or a host stall, can lose one answer): at least 3 attempts and for up to 300 ms, so a
// stall of the host is not taken for a missing servo. The cycle never retries.
constexpr int kSetupAttempts = 3;
// Hardware Error Status not read yet (bits 6 and 7 are always 0 in a real one).
constexpr std::uint8_t kHwUnknown = 0xFF;
constexpr auto kSetupPersistence = std::chrono::milliseconds(300);
template <typename F>
TxStatus Retry(F&& f) {
  const auto until = std::chrono::steady_clock::now() + kSetupPersistence;
  TxStatus s = TxStatus::kTimeout;
  for (int k = 0; s == TxStatus::kTimeout || s == TxStatus::kBadReply; ++k) {
    if (k >= kSetupAttempts && std::chrono::steady_clock::now() >= until) break;
    s = f();
  }
  return s;
}

}  // namespace

void FingerConfig::Validate() const {
  if (port.empty()) Bad("port", "required (a serial device path)");
  if (baud <= 0) Bad("baud", "must be > 0 [bit/s]");
  for (int j = 0; j < 2; ++j) {
    if (ids[j] > kMaxDeviceId) Bad("ids", "each id must be 0..252");
  }
  if (ids[0] == ids[1]) Bad("ids", "the two servo ids must differ");
  const ModelInfo* m = nullptr;
  try {
    m = &ModelNamed(model);
  } catch (const std::invalid_argument& e) {
    Bad("model", e.what());
  }
  if (!m->current_mode) {
    Bad("model", std::string(m->name) + " has no current control mode (Operating Mode 0)");
  }
  if (!(gear_ratio >= 0.01 && gear_ratio <= 1000)) Bad("gear_ratio", "must be in 0.01..1000");
  for (int j = 0; j < 2; ++j) {
    if (!(std::abs(zero_offset[j]) <= kTwoPi))
      Bad("zero_offset", "each must be within +-2 pi [rad]");
    if (direction[j] != 1 && direction[j] != -1) Bad("direction", "each must be 1 or -1");
  }
  if (!(current_limit_a >= 0 && current_limit_a <= m->max_current_a())) {
    Bad("current_limit_a", "must be in 0.." + std::to_string(m->max_current_a()) + " [A] for " +
                               std::string(m->name) + " (0: the model's limit)");
  }
  if (!(torque_per_amp >= 0 && torque_per_amp <= 100)) {
    Bad("torque_per_amp", "must be in 0..100 [N m/A] (0: the model's)");
  }
  if (return_delay_us < 0 || return_delay_us > 508 || return_delay_us % 2 != 0) {
    Bad("return_delay_us", "must be an even number in 0..508 [us] (units of 2 us)");
  }
  if (timeout_margin_us < 0 || timeout_margin_us > 1000000) {
    Bad("timeout_margin_us", "must be in 0..1000000 [us]");
  }
  if (watchdog_ms < 20 || watchdog_ms > 2540 || watchdog_ms % 20 != 0) {
    Bad("watchdog_ms", "must be a multiple of 20 in 20..2540 [ms] (units of 20 ms)");
  }
  if (miss_limit < 1 || miss_limit > 1000) Bad("miss_limit", "must be in 1..1000");
  if (watchdog_check_cycles < 1 || watchdog_check_cycles > 100000) {
    Bad("watchdog_check_cycles", "must be in 1..100000");
  }
}

DxlFinger::DxlFinger(FingerConfig config)
    : DxlFinger(config, [&] {
        config.Validate();
        if (!IsSupportedBaud(config.baud)) {
          Bad("baud", std::to_string(config.baud) + " is not a rate the serial link supports");
        }
        return SerialLink(SerialOptions{config.port, config.baud});
      }()) {}

DxlFinger::DxlFinger(FingerConfig config, SerialLink link)
    : config_((config.Validate(), std::move(config))),
      model_(config_.model_info()),
      torque_per_amp_(config_.torque_per_amp > 0 ? config_.torque_per_amp : model_.torque_per_amp),
      link_(std::make_unique<SerialLink>(std::move(link))) {
  BusOptions bo;
  bo.baud = config_.baud;
  bo.return_delay = std::chrono::microseconds(508);  // until Setup() has set the servos' own
  bo.timeout_margin = std::chrono::microseconds(config_.timeout_margin_us);
  bus_ = std::make_unique<DxlBus>(*link_, bo);
  const double limit_a =
      config_.current_limit_a > 0 ? config_.current_limit_a : model_.max_current_a();
  limit_counts_ = static_cast<int>(std::floor(limit_a / model_.current_unit_a + 1e-9));
  health_ = {false, "not set up"};
}

DxlFinger::~DxlFinger() = default;

std::string DxlFinger::Name(int joint) const {
  return "servo " + std::to_string(config_.ids[joint]);
}

std::chrono::nanoseconds DxlFinger::CycleWireTime() const {
  const std::size_t sync_write = InstructionPacketBytes(4 + 2 * (1 + 2));
  const std::size_t sync_read = InstructionPacketBytes(4 + 2);
  const std::size_t answers = 2 * StatusPacketBytes(kFeedbackLength);
  return bus_->WireTime(sync_write + sync_read + answers) +
         2 * std::chrono::microseconds(config_.return_delay_us);
}

std::int16_t DxlFinger::GoalCounts(int joint, double tau) {
  if (!std::isfinite(tau)) {
    ++stats_.refused_inputs;
    return 0;
  }
  const double amps = config_.direction[joint] * tau / (config_.gear_ratio * torque_per_amp_);
  double counts = std::round(amps / model_.current_unit_a);
  if (std::abs(counts) > limit_counts_) {
    ++stats_.clipped;
    counts = std::copysign(limit_counts_, counts);
  }
  return static_cast<std::int16_t>(counts);
}

FingerHealth DxlFinger::Setup() {
  set_up_ = false;
  silent_ = {};
  back_ = {};
  missed_in_row_ = {};
  hw_error_ = {};
  result_error_ = {};
  bus_->set_return_delay(std::chrono::microseconds(508));
  auto fail = [&](int j, const std::string& what) {
    health_ = {false, Name(j) + ": " + what};
    return health_;
  };
  // What went wrong with one set-up transaction, or "" (an alert alone is checked below).
  auto step = [](TxStatus s, ErrorByte e, const char* what) -> std::string {
    if (s == TxStatus::kOk) return "";
    if (s == TxStatus::kStatusError && e.result() != ResultCode::kOk) {
      return std::string(what) + ": " + ToString(e.result());
    }
    if (s == TxStatus::kStatusError) return "";  // alert only: checked below through error status
    return std::string(what) + ": " + ToString(s);
  };
  for (int j = 0; j < 2; ++j) {
    const std::uint8_t id = config_.ids[j];
    ErrorByte e;
    std::uint16_t model_number = 0;
    std::uint8_t fw = 0;
    TxStatus s = Retry([&] { return bus_->Ping(id, &model_number, &fw, &e); });
    if (s == TxStatus::kTimeout) return fail(j, "no answer to ping");
    if (s != TxStatus::kOk && s != TxStatus::kStatusError)
      return fail(j, std::string("ping: ") + ToString(s));
    if (model_number != model_.model_number) {
      const ModelInfo* found = ModelByNumber(model_number);
      return fail(j, "model number " + std::to_string(model_number) + " (" +
                         (found ? std::string(found->name) : std::string("unknown")) +
                         "), the config says " + config_.model + " (" +
                         std::to_string(model_.model_number) + ")");
    }
    struct W {
      std::uint16_t address;
      std::size_t size;
      std::int32_t value;
      const char* what;
    };
    const W writes[] = {
        {addr::kTorqueEnable, 1, 0, "torque off"},
        {addr::kBusWatchdog, 1, 0, "bus watchdog clear"},
        {addr::kReturnDelayTime, 1, config_.return_delay_us / 2, "return delay time"},
        {addr::kOperatingMode, 1, static_cast<int>(OperatingMode::kCurrent), "operating mode"},
    };
    for (const W& w : writes) {
      s = Retry([&] { return bus_->WriteValue(id, w.address, w.size, w.value, &e); });
      if (const std::string err = step(s, e, w.what); !err.empty()) return fail(j, err);
    }
    std::int32_t hw_status = 0;
    s = Retry(
        [&] { return bus_->ReadValue(id, addr::kHardwareErrorStatus, 1, false, &hw_status, &e); });
    if (const std::string err = step(s, e, "hardware error status"); !err.empty())
      return fail(j, err);
    if (hw_status != 0) {
      hw_error_[j] = static_cast<std::uint8_t>(hw_status);
      return fail(j, DescribeHardwareError(hw_error_[j]) + " (reboot the servo to clear it)");
    }
    std::int32_t servo_limit = 0;
    s = Retry([&] { return bus_->ReadValue(id, addr::kCurrentLimit, 2, false, &servo_limit, &e); });
    if (const std::string err = step(s, e, "current limit"); !err.empty()) return fail(j, err);
    if (servo_limit < limit_counts_) limit_counts_ = servo_limit;
  }
  bus_->set_return_delay(std::chrono::microseconds(config_.return_delay_us));
  for (int j = 0; j < 2; ++j) {
    const std::uint8_t id = config_.ids[j];
    ErrorByte e;
    // The mode switch set Goal Current to the limit: 0 before torque on.
    TxStatus s = Retry([&] { return bus_->WriteValue(id, addr::kGoalCurrent, 2, 0, &e); });
    if (const std::string err = step(s, e, "goal current 0"); !err.empty()) return fail(j, err);
    s = Retry([&] { return bus_->WriteValue(id, addr::kTorqueEnable, 1, 1, &e); });
    if (const std::string err = step(s, e, "torque on"); !err.empty()) return fail(j, err);
    std::int32_t mode = -1, torque = -1;
    Retry([&] { return bus_->ReadValue(id, addr::kOperatingMode, 1, false, &mode, &e); });
    s = Retry([&] { return bus_->ReadValue(id, addr::kTorqueEnable, 1, false, &torque, &e); });
    if (const std::string err = step(s, e, "read back"); !err.empty()) return fail(j, err);
    if (mode != 0 || torque != 1) {
      return fail(j, "read back operating mode " + std::to_string(mode) + ", torque enable " +
                         std::to_string(torque) + " (expected 0, 1)");
    }
  }
  // The watchdog last: from here on the cycle must keep the bus busy.
  const int watchdog_units = config_.watchdog_ms / 20;
  for (int j = 0; j < 2; ++j) {
    const std::uint8_t id = config_.ids[j];
    ErrorByte e;
    TxStatus s =
        Retry([&] { return bus_->WriteValue(id, addr::kBusWatchdog, 1, watchdog_units, &e); });
    if (const std::string err = step(s, e, "bus watchdog"); !err.empty()) return fail(j, err);
    std::int32_t wd = 0;
    s = Retry([&] { return bus_->ReadValue(id, addr::kBusWatchdog, 1, true, &wd, &e); });
    if (const std::string err = step(s, e, "read back"); !err.empty()) return fail(j, err);
    if (wd != watchdog_units) {
      return fail(j, "read back bus watchdog " + std::to_string(wd) + " (expected " +
                         std::to_string(watchdog_units) + ")");
    }
  }
  watchdog_expired_ = {};
  cycles_since_check_ = 0;
  set_up_ = true;
  health_ = {};
  return health_;
}

FingerHealth DxlFinger::Cycle(const std::array<double, 2>& tau, FingerFeedback* feedback) {
  ++stats_.cycles;
  if (!set_up_) {
    health_ = {false, health_.why.empty() ? "not set up" : health_.why};
    return health_;
  }
  std::uint8_t goals[4];
  for (int j = 0; j < 2; ++j) {
    PutU16(&goals[2 * j], static_cast<std::uint16_t>(GoalCounts(j, tau[j])));
  }
  std::array<std::uint8_t, 2 * kFeedbackLength> data{};
  std::array<ServoReply, 2> replies;
  const TxStatus s = bus_->SyncWriteRead(addr::kGoalCurrent, 2, goals, kFeedbackAddress,
                                         kFeedbackLength, config_.ids, data, replies);
  FingerFeedback fb;
  for (int j = 0; j < 2; ++j) {
    result_error_[j].clear();
    if (!replies[j].answered) {
      ++stats_.misses[j];
      if (++missed_in_row_[j] >= config_.miss_limit) silent_[j] = true;
      continue;
    }
    missed_in_row_[j] = 0;
    if (silent_[j]) back_[j] = true;
    const ErrorByte e = replies[j].error;
    if (e.result() != ResultCode::kOk) {
      result_error_[j] = std::string("status error: ") + ToString(e.result());
    }
    if (e.alert()) {
      if (hw_error_[j] == 0 || hw_error_[j] == kHwUnknown) {
        // Onset of a hardware error: read which (again next cycle if that read is lost; the
        // alert stays until a reboot).
        std::int32_t st = 0;
        ErrorByte e2;
        const TxStatus rs =
            bus_->ReadValue(config_.ids[j], addr::kHardwareErrorStatus, 1, false, &st, &e2);
        const bool known = (rs == TxStatus::kOk || rs == TxStatus::kStatusError) && st != 0;
        hw_error_[j] = known ? static_cast<std::uint8_t>(st) : kHwUnknown;
      }
    } else {
      hw_error_[j] = 0;
    }
    if (e.result() != ResultCode::kOk) continue;
    const std::uint8_t* p = &data[j * kFeedbackLength];
    const double amps = static_cast<std::int16_t>(GetU16(p)) * model_.current_unit_a;
    const double rpm = static_cast<std::int32_t>(GetU32(p + 2)) * kVelocityUnitRpm;
    const double theta = static_cast<std::int32_t>(GetU32(p + 6)) * kTwoPi / kPulsesPerRev;
    const int d = config_.direction[j];
    fb.q[j] = config_.zero_offset[j] + d * theta / config_.gear_ratio;
    fb.dq[j] = d * rpm * kTwoPi / 60.0 / config_.gear_ratio;
    fb.tau[j] = d * config_.gear_ratio * torque_per_amp_ * amps;
    fb.fresh[j] = true;
  }
  if (s == TxStatus::kLinkDown) {
    health_ = {false, "serial link: " + (link_->last_error().empty() ? std::string("down")
                                                                     : link_->last_error())};
    return health_;
  }
  if (feedback != nullptr) *feedback = fb;
  if (++cycles_since_check_ >= config_.watchdog_check_cycles) {
    // The sync read does not cover Bus Watchdog (98): a stall longer than the watchdog (the
    // servos stopped and refuse goals) is found here.
    cycles_since_check_ = 0;
    std::array<std::uint8_t, 2> wd{};
    std::array<ServoReply, 2> wr;
    bus_->SyncRead(addr::kBusWatchdog, 1, config_.ids, wd, wr);
    for (int j = 0; j < 2; ++j) {
      if (wr[j].answered && static_cast<std::int8_t>(wd[j]) == kBusWatchdogError) {
        watchdog_expired_[j] = true;
      }
    }
  }
  UpdateHealth();
  return health_;
}

void DxlFinger::UpdateHealth() {
  std::string why;
  auto add = [&](const std::string& s) {
    if (!why.empty()) why += "; ";
    why += s;
  };
  for (int j = 0; j < 2; ++j) {
    if (hw_error_[j] != 0) {
      add(Name(j) + ": " +
          (hw_error_[j] == kHwUnknown ? std::string("hardware error (alert)")
                                      : DescribeHardwareError(hw_error_[j])));
    }
    if (!result_error_[j].empty()) add(Name(j) + ": " + result_error_[j]);
    if (watchdog_expired_[j]) {
      add(Name(j) + ": bus watchdog expired (no packet for " + std::to_string(config_.watchdog_ms) +
          " ms; set up again)");
    }
    if (missed_in_row_[j] >= config_.miss_limit) {
      add(Name(j) + ": no answer (" + std::to_string(missed_in_row_[j]) + " cycles in a row)");
    }
  }
  health_ = {why.empty(), why};
}

FingerHealth DxlFinger::Shutdown() {
  set_up_ = false;
  std::string why;
  const std::uint8_t zero[4] = {0, 0, 0, 0};
  bus_->SyncWrite(addr::kGoalCurrent, 2, config_.ids, zero);
  for (int j = 0; j < 2; ++j) {
    ErrorByte e;
    const TxStatus s =
        Retry([&] { return bus_->WriteValue(config_.ids[j], addr::kTorqueEnable, 1, 0, &e); });
    if (s != TxStatus::kOk && !(s == TxStatus::kStatusError && e.result() == ResultCode::kOk)) {
      if (!why.empty()) why += "; ";
      why += Name(j) + ": torque off: " + ToString(s);
    }
  }
  health_ = {why.empty(), why.empty() ? "shut down" : why};
  if (health_.ok) health_.ok = false;  // not cycling any more
  return health_;
}

TxStatus DxlFinger::Reboot(int joint) {
  ErrorByte e;
  set_up_ = false;
  return bus_->Reboot(config_.ids[joint < 1 ? 0 : 1], &e);
}

}  // namespace palm::bridge::dxl
