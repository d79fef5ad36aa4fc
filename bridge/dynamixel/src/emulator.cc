#include "palm/bridge/dynamixel/emulator.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "palm/common/flags.h"

namespace palm::bridge::dxl {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
constexpr double kMaxStepS = 1e-3;  // motor model sub-step
constexpr std::uint8_t kFirmwareVersion = 45;

bool Contains(const std::vector<std::uint8_t>& v, std::uint8_t x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

bool IsGoalItem(std::uint16_t a) {
  return a == addr::kGoalPwm || a == addr::kGoalCurrent || a == addr::kGoalVelocity ||
         a == addr::kGoalPosition;
}

}  // namespace

namespace {

void ValidateFault(const ServoFault& f, const std::set<std::uint8_t>& ids) {
  if (!ids.count(f.id)) {
    throw std::invalid_argument("emulator: a fault of servo " + std::to_string(f.id) +
                                ", which is not on the bus");
  }
  if (!(f.at_s >= 0) || !(f.for_s >= 0) || !std::isfinite(f.at_s) || !std::isfinite(f.for_s)) {
    throw std::invalid_argument("emulator: a fault's time and duration must be >= 0 [s]");
  }
}

}  // namespace

ServoFault ParseServoFault(const std::string& flag, const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ':')) parts.push_back(item);
  if (parts.size() < 3 || parts.size() > 4) {
    throw std::invalid_argument(flag + ": ID:KIND:AT[:FOR], e.g. 3:power-off:1.5:0.5");
  }
  ServoFault f;
  f.id = static_cast<std::uint8_t>(core::ParseCount(flag, parts[0], 0, 252));
  const std::string& kind = parts[1];
  if (kind == "overheat") {
    f.bits = hw::kOverheating;
  } else if (kind == "overload") {
    f.bits = hw::kOverload;
  } else if (kind == "voltage") {
    f.bits = hw::kInputVoltage;
  } else if (kind == "power-off") {
    f.kind = ServoFault::Kind::kPowerOff;
  } else if (kind == "corrupt") {
    f.kind = ServoFault::Kind::kCorrupt;
  } else {
    throw std::invalid_argument(flag +
                                ": KIND is overheat, overload, voltage, power-off or corrupt");
  }
  f.at_s = core::ParseDouble(flag, parts[2]);
  if (parts.size() == 4) f.for_s = core::ParseDouble(flag, parts[3]);
  return f;
}

void EmulatorOptions::Validate() const {
  if (ids.empty()) throw std::invalid_argument("emulator: no servo ids");
  std::set<std::uint8_t> seen;
  for (std::uint8_t id : ids) {
    if (id > kMaxDeviceId) {
      throw std::invalid_argument("emulator: servo id " + std::to_string(id) + " is not 0..252");
    }
    if (!seen.insert(id).second) {
      throw std::invalid_argument("emulator: servo id " + std::to_string(id) + " given twice");
    }
  }
  if (model != nullptr && !model->current_mode) {
    throw std::invalid_argument("emulator: " + std::string(model->name) +
                                " has no current control mode");
  }
  if (baud <= 0) throw std::invalid_argument("emulator: baud must be > 0");
  if (!(inertia > 0) || !std::isfinite(inertia)) {
    throw std::invalid_argument("emulator: inertia must be > 0 [kg m^2]");
  }
  if (!(damping >= 0) || !std::isfinite(damping)) {
    throw std::invalid_argument("emulator: damping must be >= 0 [N m s/rad]");
  }
  for (const ServoFault& f : faults) ValidateFault(f, seen);
  for (const auto& [id, m] : model_of) {
    if (!seen.count(id)) {
      throw std::invalid_argument("emulator: a model for servo " + std::to_string(id) +
                                  ", which is not on the bus");
    }
    if (m == nullptr || !m->current_mode) {
      throw std::invalid_argument("emulator: servo " + std::to_string(id) +
                                  ": a model with current control mode");
    }
  }
}

ServoBusEmulator::ServoBusEmulator(EmulatorOptions options) : options_(std::move(options)) {
  options_.Validate();
  model_ = options_.model != nullptr ? options_.model : &ModelNamed("XM430-W350");
  fault_fired_.assign(options_.faults.size(), false);
  for (std::uint8_t id : options_.ids) {
    Servo& s = servos_[id];
    s.start_id = id;
    const auto m = options_.model_of.find(id);
    s.model = m != options_.model_of.end() ? m->second : model_;
    Boot(s, id);
    s.unplugged = Contains(options_.silent_ids, id);
    s.silent = s.unplugged && options_.silent_after_s <= 0;
    s.gets_fault = options_.fault_ids.empty() || Contains(options_.fault_ids, id);
  }
}

std::vector<std::string> ServoBusEmulator::TakeEvents() {
  std::vector<std::string> e;
  e.swap(events_);
  return e;
}

std::int32_t ServoBusEmulator::Value(const Servo& s, std::uint16_t address) const {
  const Item* it = FindItem(address);
  return GetValue(&s.mem[address], it->size, it->is_signed);
}

void ServoBusEmulator::SetValue(Servo& s, std::uint16_t address, std::int32_t v) {
  PutValue(&s.mem[address], FindItem(address)->size, v);
}

void ServoBusEmulator::Boot(Servo& s, std::uint8_t id) {
  // Initial values: e-Manual control tables of the model (Initial Value column).
  s.mem.fill(0);
  SetValue(s, addr::kModelNumber, s.model->model_number);
  SetValue(s, addr::kFirmwareVersion, kFirmwareVersion);
  SetValue(s, addr::kId, id);
  SetValue(s, addr::kBaudRate, 1);
  SetValue(s, addr::kReturnDelayTime, 250);
  SetValue(s, addr::kOperatingMode, static_cast<int>(OperatingMode::kPosition));
  SetValue(s, 12, 255);  // Secondary ID
  SetValue(s, 13, 2);    // Protocol Type
  SetValue(s, 24, 10);   // Moving Threshold
  SetValue(s, addr::kTemperatureLimit, 80);
  SetValue(s, 32, 160);  // Max Voltage Limit
  SetValue(s, 34, 95);   // Min Voltage Limit
  SetValue(s, 36, 885);  // PWM Limit
  SetValue(s, addr::kCurrentLimit, s.model->current_limit);
  SetValue(s, 44, s.model->velocity_limit);
  SetValue(s, addr::kShutdown, hw::kDefaultShutdown);
  SetValue(s, addr::kStatusReturnLevel, 2);
  SetValue(s, addr::kPresentInputVoltage, 120);
  SetValue(s, addr::kPresentTemperature, 30);
  s.faulted = false;
  UpdatePresent(s);
}

double ServoBusEmulator::WireTime(std::size_t bytes) const {
  return static_cast<double>(bytes) * 10.0 / options_.baud;
}

const std::array<std::uint8_t, addr::kEnd>* ServoBusEmulator::table(std::uint8_t id) const {
  for (const auto& [key, s] : servos_) {
    if (s.mem[addr::kId] == id) return &s.mem;
  }
  return nullptr;
}

double ServoBusEmulator::angle(std::uint8_t id) const {
  for (const auto& [key, s] : servos_) {
    if (s.mem[addr::kId] == id) return s.theta;
  }
  return 0;
}

bool ServoBusEmulator::SetMotorState(std::uint8_t id, const MotorState& state) {
  if (!std::isfinite(state.angle) || !std::isfinite(state.speed) || !std::isfinite(state.current))
    return false;
  for (auto& [key, s] : servos_) {
    if (s.mem[addr::kId] != id) continue;
    s.theta = state.angle;
    s.omega = state.speed;
    s.amps = state.current;
    UpdatePresent(s);
    return true;
  }
  return false;
}

void ServoBusEmulator::AddFault(const ServoFault& fault) {
  std::set<std::uint8_t> ids(options_.ids.begin(), options_.ids.end());
  ValidateFault(fault, ids);
  options_.faults.push_back(fault);
  fault_fired_.push_back(false);
}

double ServoBusEmulator::DriveCurrent(std::uint8_t id) const {
  for (const auto& [key, s] : servos_) {
    if (s.mem[addr::kId] != id) continue;
    if (!s.powered || s.mem[addr::kTorqueEnable] != 1) return 0;  // no power: no current
    return Value(s, addr::kGoalCurrent) * s.model->current_unit_a;
  }
  return 0;
}

double ServoBusEmulator::speed(std::uint8_t id) const {
  for (const auto& [key, s] : servos_) {
    if (s.mem[addr::kId] == id) return s.omega;
  }
  return 0;
}

void ServoBusEmulator::UpdatePresent(Servo& s) {
  const bool torque = s.mem[addr::kTorqueEnable] == 1;
  if (options_.external_motor) {
    const double limit = Value(s, addr::kCurrentLimit);
    const double counts = std::clamp(s.amps / s.model->current_unit_a, -limit, limit);
    SetValue(s, addr::kPresentCurrent, torque ? static_cast<std::int32_t>(std::lround(counts)) : 0);
  } else {
    SetValue(s, addr::kPresentCurrent, torque ? Value(s, addr::kGoalCurrent) : 0);
  }
  const double rpm = s.omega * 60.0 / kTwoPi;
  SetValue(s, addr::kPresentVelocity,
           static_cast<std::int32_t>(std::lround(rpm / kVelocityUnitRpm)));
  SetValue(s, addr::kPresentPosition,
           static_cast<std::int32_t>(std::llround(s.theta * kPulsesPerRev / kTwoPi)));
}

void ServoBusEmulator::ApplyFaults(Servo& s, double t_s) {
  const std::uint8_t id = s.mem[addr::kId];
  bool off = false, corrupt = false;
  for (std::size_t k = 0; k < options_.faults.size(); ++k) {
    const ServoFault& f = options_.faults[k];
    if (f.id != s.start_id) continue;
    const bool on = t_s >= f.at_s && (f.for_s <= 0 || t_s < f.at_s + f.for_s);
    switch (f.kind) {
      case ServoFault::Kind::kHardware:
        // Once, at its time.
        if (t_s >= f.at_s && !fault_fired_[k]) {
          fault_fired_[k] = true;
          s.mem[addr::kHardwareErrorStatus] |= f.bits;
          events_.push_back("servo " + std::to_string(id) + ": hardware error " +
                            DescribeHardwareError(f.bits) +
                            ((f.bits & s.mem[addr::kShutdown]) ? " (torque off)" : ""));
          if (f.bits & hw::kOverheating) {
            SetValue(s, addr::kPresentTemperature, s.mem[addr::kTemperatureLimit] + 1);
          }
        }
        break;
      case ServoFault::Kind::kPowerOff:
        off = off || on;
        break;
      case ServoFault::Kind::kCorrupt:
        corrupt = corrupt || on;
        break;
    }
  }
  if (s.powered && off) {
    s.powered = false;
    events_.push_back("servo " + std::to_string(id) + ": power off");
  } else if (!s.powered && !off) {
    // Back with power: EEPROM kept, RAM and the error state start afresh (torque off).
    std::array<std::uint8_t, addr::kTorqueEnable> eeprom;
    std::copy(s.mem.begin(), s.mem.begin() + addr::kTorqueEnable, eeprom.begin());
    Boot(s, id);
    std::copy(eeprom.begin(), eeprom.end(), s.mem.begin());
    s.omega = 0;
    UpdatePresent(s);
    s.powered = true;
    s.last_instruction_s = t_s;
    events_.push_back("servo " + std::to_string(id) + ": power on");
  }
  if (corrupt != s.corrupt) {
    events_.push_back("servo " + std::to_string(id) +
                      (corrupt ? ": answers corrupt" : ": answers valid again"));
  }
  s.corrupt = corrupt;
}

void ServoBusEmulator::Advance(double t_s) {
  if (!(t_s > now_s_)) return;
  for (auto& [key, s] : servos_) {
    if (s.unplugged && t_s >= options_.silent_after_s) s.silent = true;
    ApplyFaults(s, t_s);
    // Injected hardware error.
    if (s.gets_fault && options_.fault_after_s >= 0 && t_s >= options_.fault_after_s &&
        !s.faulted) {
      s.faulted = true;
      s.mem[addr::kHardwareErrorStatus] |= options_.fault_bits;
      events_.push_back("servo " + std::to_string(s.mem[addr::kId]) + ": hardware error " +
                        DescribeHardwareError(options_.fault_bits) +
                        ((options_.fault_bits & s.mem[addr::kShutdown]) ? " (torque off)" : ""));
      if (options_.fault_bits & hw::kOverheating) {
        SetValue(s, addr::kPresentTemperature, s.mem[addr::kTemperatureLimit] + 1);
      }
    }
    if (s.mem[addr::kHardwareErrorStatus] & s.mem[addr::kShutdown]) s.mem[addr::kTorqueEnable] = 0;
    // Bus watchdog.
    const auto wd = static_cast<std::int8_t>(s.mem[addr::kBusWatchdog]);
    if (s.mem[addr::kTorqueEnable] == 1 && wd > 0 &&
        t_s - s.last_instruction_s > wd * kBusWatchdogUnitS) {
      SetValue(s, addr::kGoalCurrent, 0);
      SetValue(s, addr::kGoalPwm, 0);
      SetValue(s, addr::kGoalVelocity, 0);
      s.mem[addr::kBusWatchdog] = static_cast<std::uint8_t>(kBusWatchdogError);
      events_.push_back("servo " + std::to_string(s.mem[addr::kId]) + ": bus watchdog expired");
    }
    if (options_.external_motor) {
      UpdatePresent(s);
      continue;
    }
    // Motor: J dw/dt = k i - b w, semi-implicit Euler in sub-steps.
    const bool torque = s.mem[addr::kTorqueEnable] == 1;
    const double amps = torque ? Value(s, addr::kGoalCurrent) * s.model->current_unit_a : 0.0;
    const double tau = s.model->torque_per_amp * amps;
    const double w_max = s.model->no_load_speed_rpm * kTwoPi / 60.0;
    double t = now_s_;
    while (t < t_s) {
      const double dt = std::min(kMaxStepS, t_s - t);
      s.omega += dt * (tau - options_.damping * s.omega) / options_.inertia;
      s.omega = std::clamp(s.omega, -w_max, w_max);
      s.theta += dt * s.omega;
      t += dt;
    }
    UpdatePresent(s);
  }
  now_s_ = t_s;
}

std::uint8_t ServoBusEmulator::ErrorFor(const Servo& s, ResultCode r) const {
  std::uint8_t e = static_cast<std::uint8_t>(r);
  if (s.mem[addr::kHardwareErrorStatus] != 0) e |= ErrorByte::kAlertBit;
  return e;
}

void ServoBusEmulator::Answer(Servo& s, std::uint8_t error, std::span<const std::uint8_t> params,
                              std::vector<EmulatorAnswer>* answers) {
  if (s.silent || !s.powered) return;
  EmulatorAnswer a;
  a.bytes.resize(kMaxPacketBytes);
  const std::size_t n = EncodeStatus(s.mem[addr::kId], error, params, a.bytes);
  a.bytes.resize(n);
  if (s.corrupt && n >= 2) a.bytes[n - 1] ^= 0x5A;  // the CRC's high byte: the packet is refused
  const double start = line_free_s_ + s.mem[addr::kReturnDelayTime] * kReturnDelayUnitS;
  a.ready_s = start + WireTime(n);
  line_free_s_ = a.ready_s;
  answers->push_back(std::move(a));
}

ResultCode ServoBusEmulator::Write(Servo& s, std::uint16_t address,
                                   std::span<const std::uint8_t> data) {
  if (data.empty()) return ResultCode::kDataLengthError;
  const std::size_t end = address + data.size();
  if (end > addr::kEnd) return ResultCode::kAccessError;
  const bool torque = s.mem[addr::kTorqueEnable] == 1;
  const bool wd_error = static_cast<std::int8_t>(s.mem[addr::kBusWatchdog]) == kBusWatchdogError;
  // Check every item first, apply only if all are fine.
  for (std::size_t pos = address; pos < end;) {
    const Item* it = FindItem(static_cast<std::uint16_t>(pos));
    if (it == nullptr || it->access == Access::kRead) return ResultCode::kAccessError;
    if (pos + it->size > end) return ResultCode::kDataLengthError;
    if (it->area == Area::kEeprom && torque) return ResultCode::kAccessError;
    const std::int32_t v = GetValue(&data[pos - address], it->size, it->is_signed);
    switch (it->address) {
      case addr::kTorqueEnable:
        if (v != 0 && v != 1) return ResultCode::kDataRangeError;
        if (v == 1 && (s.mem[addr::kHardwareErrorStatus] & s.mem[addr::kShutdown])) {
          return ResultCode::kResultFail;  // only a reboot clears a shutdown
        }
        break;
      case addr::kOperatingMode:
        if (!IsValidOperatingMode(static_cast<std::uint8_t>(v))) return ResultCode::kDataRangeError;
        break;
      case addr::kReturnDelayTime:
        if (v > 254) return ResultCode::kDataRangeError;
        break;
      case addr::kBusWatchdog:
        if (v < 0 || v > 127) return ResultCode::kDataRangeError;
        break;
      case addr::kCurrentLimit:
        if (v > s.model->current_limit) return ResultCode::kDataRangeError;
        break;
      case addr::kId:
        if (v > kMaxDeviceId) return ResultCode::kDataRangeError;
        break;
      case addr::kStatusReturnLevel:
        if (v > 2) return ResultCode::kDataRangeError;
        break;
      case addr::kGoalCurrent:
        if (std::abs(v) > Value(s, addr::kCurrentLimit)) return ResultCode::kDataLimitError;
        break;
      default:
        break;
    }
    if (wd_error && IsGoalItem(it->address)) return ResultCode::kDataRangeError;
    pos += it->size;
  }
  const bool mode_written = address <= addr::kOperatingMode && end > addr::kOperatingMode;
  if (address <= addr::kGoalCurrent && end > addr::kGoalCurrent) ++goal_writes_;
  std::copy(data.begin(), data.end(), s.mem.begin() + address);
  if (mode_written) {
    // e-Manual, Operating Mode note: switching mode resets Goal Current to Current Limit.
    SetValue(s, addr::kGoalCurrent, Value(s, addr::kCurrentLimit));
  }
  UpdatePresent(s);
  return ResultCode::kOk;
}

void ServoBusEmulator::Receive(std::span<const std::uint8_t> bytes, double t_s,
                               std::vector<EmulatorAnswer>* answers) {
  Advance(t_s);
  if (options_.deaf_after_s >= 0 && t_s >= options_.deaf_after_s &&
      t_s < options_.deaf_after_s + options_.deaf_for_s) {
    return;  // the bus is cut: nothing reaches the servos (their watchdogs run on)
  }
  while (!bytes.empty()) {
    const std::size_t n = decoder_.Feed(bytes);
    bytes = bytes.subspan(n);
    while (decoder_.Next(&packet_)) {
      // The packet's last byte is on the line its wire time after the line was free.
      const std::size_t wire_bytes =
          kPacketOverhead + packet_.param_count;  // stuffing bytes ignored in the timing
      line_free_s_ = std::max(line_free_s_, t_s) + WireTime(wire_bytes);
      ++instructions_;
      Handle(packet_, line_free_s_, answers);
    }
  }
}

void ServoBusEmulator::Handle(const Packet& p, double t_end, std::vector<EmulatorAnswer>* answers) {
  for (auto& [key, s] : servos_)
    s.last_instruction_s = t_end;  // any instruction feeds the watchdog
  const std::span<const std::uint8_t> prm = p.param_span();
  const bool broadcast = p.id == kBroadcastId;
  auto find = [&](std::uint8_t id) -> Servo* {
    for (auto& [key, s] : servos_) {
      if (s.powered && s.mem[addr::kId] == id) return &s;
    }
    return nullptr;
  };
  auto level = [](const Servo& s) { return s.mem[addr::kStatusReturnLevel]; };

  switch (p.instruction) {
    case Instruction::kPing: {
      for (auto& [key, s] : servos_) {
        if (!s.powered || (!broadcast && s.mem[addr::kId] != p.id)) continue;
        const std::uint8_t info[3] = {s.mem[0], s.mem[1], s.mem[addr::kFirmwareVersion]};
        Answer(s, ErrorFor(s, ResultCode::kOk), info, answers);
      }
      return;
    }
    case Instruction::kRead: {
      Servo* s = broadcast ? nullptr : find(p.id);
      if (s == nullptr || level(*s) < 1) return;
      if (prm.size() != 4)
        return Answer(*s, ErrorFor(*s, ResultCode::kDataLengthError), {}, answers);
      const std::uint16_t a = GetU16(&prm[0]), n = GetU16(&prm[2]);
      if (n == 0 || a + n > addr::kEnd) {
        return Answer(*s, ErrorFor(*s, ResultCode::kAccessError), {}, answers);
      }
      return Answer(*s, ErrorFor(*s, ResultCode::kOk), {s->mem.data() + a, n}, answers);
    }
    case Instruction::kWrite: {
      if (prm.size() < 3) {
        if (Servo* s = find(p.id); s != nullptr && level(*s) >= 2) {
          Answer(*s, ErrorFor(*s, ResultCode::kDataLengthError), {}, answers);
        }
        return;
      }
      const std::uint16_t a = GetU16(&prm[0]);
      for (auto& [key, s] : servos_) {
        if (!s.powered || (!broadcast && s.mem[addr::kId] != p.id)) continue;
        const ResultCode r = Write(s, a, prm.subspan(2));
        if (!broadcast && level(s) >= 2) Answer(s, ErrorFor(s, r), {}, answers);
      }
      return;
    }
    case Instruction::kSyncWrite: {
      if (!broadcast || prm.size() < 4) return;
      const std::uint16_t a = GetU16(&prm[0]), n = GetU16(&prm[2]);
      if (n == 0 || (prm.size() - 4) % (1u + n) != 0) return;
      ++sync_writes_;
      largest_sync_write_ = std::max(largest_sync_write_, (prm.size() - 4) / (1u + n));
      for (std::size_t k = 4; k + n < prm.size() + 1; k += 1u + n) {
        if (Servo* s = find(prm[k]); s != nullptr) Write(*s, a, prm.subspan(k + 1, n));
      }
      return;
    }
    case Instruction::kSyncRead: {
      if (!broadcast || prm.size() < 5) return;
      const std::uint16_t a = GetU16(&prm[0]), n = GetU16(&prm[2]);
      ++sync_reads_;
      largest_sync_read_ = std::max(largest_sync_read_, prm.size() - 4);
      for (std::size_t k = 4; k < prm.size(); ++k) {
        Servo* s = find(prm[k]);
        if (s == nullptr || level(*s) < 1) continue;
        if (n == 0 || a + n > addr::kEnd) {
          Answer(*s, ErrorFor(*s, ResultCode::kAccessError), {}, answers);
        } else {
          Answer(*s, ErrorFor(*s, ResultCode::kOk), {s->mem.data() + a, n}, answers);
        }
      }
      return;
    }
    case Instruction::kReboot: {
      for (auto& [key, s] : servos_) {
        if (!s.powered || (!broadcast && s.mem[addr::kId] != p.id)) continue;
        if (!broadcast && level(s) >= 2)
          Answer(s, static_cast<std::uint8_t>(ResultCode::kOk), {}, answers);
        events_.push_back("servo " + std::to_string(s.mem[addr::kId]) + ": reboot");
        // EEPROM keeps its values; RAM and the error state start afresh.
        std::array<std::uint8_t, addr::kTorqueEnable> eeprom;
        std::copy(s.mem.begin(), s.mem.begin() + addr::kTorqueEnable, eeprom.begin());
        Boot(s, s.mem[addr::kId]);
        std::copy(eeprom.begin(), eeprom.end(), s.mem.begin());
        s.gets_fault = false;  // an injected fault happens once
        s.omega = 0;
        UpdatePresent(s);
      }
      return;
    }
    default: {
      if (Servo* s = broadcast ? nullptr : find(p.id); s != nullptr) {
        Answer(*s, ErrorFor(*s, ResultCode::kInstructionError), {}, answers);
      }
      return;
    }
  }
}

}  // namespace palm::bridge::dxl
