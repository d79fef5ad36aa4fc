#include "board_emulator.h"

#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace palm::bridge::modbot {
namespace {

using std::chrono::duration;
using std::chrono::duration_cast;
using std::chrono::microseconds;
using std::chrono::nanoseconds;

constexpr double kPi = std::numbers::pi;
constexpr nanoseconds kIntegrationStep = microseconds(200);

nanoseconds Secs(double s) {
  return duration_cast<nanoseconds>(duration<double>(s));
}

// Wire bytes of a frame whose raw size is below 254 bytes (every 1.0 frame): one COBS code byte
// and the delimiter.
std::size_t WireBytes(std::size_t payload) {
  return kHeaderSize + payload + kCrcSize + 2;
}

}  // namespace

IdentifyAnswer EmulatorOptions::DefaultIdentity() {
  // sim::LinkageParams' defaults: the scenarios' ModBot.
  IdentifyAnswer a;
  a.board_id = 1;
  a.firmware_major = 1;
  a.firmware_minor = 0;
  a.firmware_patch = 0;
  a.encoder_cpr = {4096, 4096};
  a.link_lengths = {0.05f, 0.07f, 0.05f, 0.07f};
  a.ground_length = 0.0f;
  a.effector_offset = 0.03f;
  a.assembly_branch = +1;
  a.joint_min = {static_cast<float>(kPi / 3.0), static_cast<float>(-kPi / 6.0)};
  a.joint_max = {static_cast<float>(7.0 * kPi / 9.0), static_cast<float>(5.0 * kPi / 18.0)};
  a.torque_max = {1.0f, 1.0f};
  return a;
}

void EmulatorOptions::Validate() const {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("emulator: ") + what);
  };
  need(IsSupportedBaud(baud), "--baud: not a supported rate (57600..3000000, standard values)");
  if (const ParseResult r = ValidateIdentify(identity); !r.ok()) {
    throw std::invalid_argument(std::string("emulator: identity: ") + r.field + ": " +
                                ToString(r.error));
  }
  need(std::isfinite(rotor_inertia) && rotor_inertia > 0 && rotor_inertia < 1,
       "--rotor-inertia must be in (0, 1) kg m^2");
  need(std::isfinite(damping) && damping >= 0 && damping < 10, "--damping must be in [0, 10)");
  need(std::isfinite(torque_constant) && torque_constant > 0 && torque_constant < 100,
       "--torque-constant must be in (0, 100) N m/A");
  need(stream_rate_hz <= 10000, "--state-rate must be in [0, 10000] Hz");
  need(corrupt_fraction >= 0 && corrupt_fraction <= 1, "--corrupt must be in [0, 1]");
  need(drop_fraction >= 0 && drop_fraction <= 1, "--drop must be in [0, 1]");
  need(std::isfinite(latency_s) && latency_s >= 0 && latency_s < 10,
       "--latency-ms must be in [0, 10000)");
  need(stall_for_s >= 0 && unplug_for_s >= 0 && fault_for_s >= 0, "durations must be >= 0");
}

BoardEmulator::BoardEmulator(EmulatorOptions options)
    : options_((options.Validate(), std::move(options))), pty_(options_.link), rng_(options_.seed) {
  if (options_.external_step_tag) {
    wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd_ < 0) throw std::runtime_error("board emulator: eventfd failed");
  }
  config_.mode = ControlMode::kIdle;
  config_.stream_rate_hz = options_.stream_rate_hz;
  config_.torque_limit = options_.identity.torque_max;
  for (int j = 0; j < kJoints; ++j) {
    q_[j] = 0.5 * (options_.identity.joint_min[j] + options_.identity.joint_max[j]);
  }
  external_q_ = q_;
}

BoardEmulator::~BoardEmulator() {
  if (wake_fd_ >= 0) ::close(wake_fd_);
}

void BoardEmulator::SetJointState(const std::array<double, kJoints>& angle,
                                  const std::array<double, kJoints>& velocity, std::uint32_t tag) {
  {
    std::lock_guard lock(external_mutex_);
    external_q_ = angle;
    external_qd_ = velocity;
    external_tag_ = tag;
    external_new_ = true;
  }
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);  // wakes Poll()
  }
}

double BoardEmulator::Seconds(Clock::time_point t) const {
  return duration<double>(t - start_).count();
}

std::uint64_t BoardEmulator::BoardTimeUs(Clock::time_point t) const {
  return static_cast<std::uint64_t>(duration_cast<microseconds>(t - start_).count());
}

void BoardEmulator::Integrate(Clock::time_point now) {
  // Applied torque: zero unless enabled, armed and fault-free.
  const bool enabled = configured_ && config_.mode == ControlMode::kTorque;
  torque_limited_ = false;
  for (int j = 0; j < kJoints; ++j) {
    double tau = 0;
    if (enabled && !watchdog_tripped_ && faults_ == 0) {
      const double lim = config_.torque_limit[j];
      tau = std::clamp(commanded_[j], -lim, lim);
      torque_limited_ |= tau != commanded_[j];
    }
    applied_[j] = tau;
  }
  if (options_.external_motor) {
    {
      std::lock_guard lock(external_mutex_);
      q_ = external_q_;
      qd_ = external_qd_;
    }
    at_limit_ = false;
    for (int j = 0; j < kJoints; ++j) {
      at_limit_ |=
          q_[j] <= options_.identity.joint_min[j] || q_[j] >= options_.identity.joint_max[j];
    }
    last_integrate_ = now;
    return;
  }
  while (now - last_integrate_ >= kIntegrationStep) {
    const double h = duration<double>(kIntegrationStep).count();
    at_limit_ = false;
    for (int j = 0; j < kJoints; ++j) {
      const double qdd = (applied_[j] - options_.damping * qd_[j]) / options_.rotor_inertia;
      qd_[j] += h * qdd;
      q_[j] += h * qd_[j];
      const double lo = options_.identity.joint_min[j], hi = options_.identity.joint_max[j];
      if (q_[j] <= lo) {
        q_[j] = lo;
        qd_[j] = std::max(qd_[j], 0.0);
        at_limit_ = true;
      } else if (q_[j] >= hi) {
        q_[j] = hi;
        qd_[j] = std::min(qd_[j], 0.0);
        at_limit_ = true;
      }
    }
    last_integrate_ += kIntegrationStep;
  }
}

void BoardEmulator::CheckWatchdog(Clock::time_point now) {
  const bool enabled = configured_ && config_.mode == ControlMode::kTorque;
  if (enabled && !watchdog_tripped_ &&
      now - last_command_ > microseconds(config_.watchdog_timeout_us)) {
    watchdog_tripped_ = true;
    ++stats_.watchdog_trips;
    applied_.fill(0.0);
  }
}

JointState BoardEmulator::MakeState(Clock::time_point now) const {
  JointState s;
  s.board_time_us = BoardTimeUs(now);
  s.command_seq = last_command_seq_;
  if (options_.external_step_tag) {
    std::lock_guard lock(external_mutex_);
    s.command_seq = external_tag_;
  }
  s.faults = faults_;
  if (configured_ && config_.mode == ControlMode::kTorque) s.status |= kStatusEnabled;
  if (watchdog_tripped_) s.status |= kStatusWatchdogTripped;
  if (torque_limited_) s.status |= kStatusTorqueLimited;
  if (faults_ != 0) s.status |= kStatusFaultActive;
  if (at_limit_) s.status |= kStatusAtJointLimit;
  for (int j = 0; j < kJoints; ++j) {
    const double step = 2.0 * kPi / options_.identity.encoder_cpr[j];
    s.angle[j] = static_cast<float>(std::round(q_[j] / step) * step);
    s.velocity[j] = static_cast<float>(qd_[j]);
    s.current[j] = static_cast<float>(applied_[j] / options_.torque_constant);
    s.torque[j] = static_cast<float>(applied_[j]);
  }
  return s;
}

void BoardEmulator::Queue(std::size_t size, const std::array<std::uint8_t, kMaxWireFrame>& bytes,
                          Clock::time_point ready) {
  if (size == 0) return;
  Outgoing o;
  o.ready = ready;
  o.bytes = bytes;
  o.size = size;
  outgoing_.push_back(o);
}

template <class M>
void BoardEmulator::Answer(MessageType type, const M& m, std::uint16_t seq, Clock::time_point now) {
  std::array<std::uint8_t, kMaxWireFrame> buf;
  Queue(EncodeMessage(type, m, seq, buf), buf, now + Secs(options_.latency_s));
}

void BoardEmulator::Handle(const Incoming& in, Clock::time_point now) {
  const std::span<const std::uint8_t> payload(in.payload.data(), in.size);
  auto nack = [&](ParseError e) {
    ++stats_.refused_in;
    Answer(MessageType::kNack,
           Nack{static_cast<std::uint8_t>(in.type), static_cast<std::uint8_t>(e), in.sequence},
           in.sequence, now);
  };
  switch (in.type) {
    case MessageType::kIdentifyRequest:
      if (in.size != 0) return nack(ParseError::kBadLength);
      Answer(MessageType::kIdentifyAnswer, options_.identity, in.sequence, now);
      return;
    case MessageType::kConfigure: {
      modbot::Configure c;
      ParseResult r = ParseConfigure(payload, &c);
      if (r.error == ParseError::kBadLength) return nack(r.error);
      if (r.ok()) {
        for (int j = 0; j < kJoints; ++j) {
          if (c.torque_limit[j] > options_.identity.torque_max[j]) {
            r = {ParseError::kUnsupported, "torque_limit"};
          }
        }
      }
      ConfigureAck ack;
      if (r.ok()) {
        config_ = c;
        configured_ = true;
        last_command_ = now;
        watchdog_tripped_ = false;
        next_stream_ = now;
      } else {
        ++stats_.refused_in;
        ack.result = static_cast<std::uint8_t>(r.error);
      }
      ack.applied = config_;
      Answer(MessageType::kConfigureAck, ack, in.sequence, now);
      return;
    }
    case MessageType::kTorqueCommand: {
      TorqueCommand c;
      if (const ParseResult r = ParseTorqueCommand(payload, &c); !r.ok()) return nack(r.error);
      ++stats_.commands;
      last_command_seq_ = c.command_seq;
      for (int j = 0; j < kJoints; ++j) commanded_[j] = c.torque[j];
      last_command_ = now;
      watchdog_tripped_ = false;
      Integrate(now);
      if (config_.stream_rate_hz == 0) {
        Answer(MessageType::kJointState, MakeState(now), in.sequence, now);
      }
      return;
    }
    case MessageType::kStateRequest:
      if (in.size != 0) return nack(ParseError::kBadLength);
      Integrate(now);
      CheckWatchdog(now);
      Answer(MessageType::kJointState, MakeState(now), in.sequence, now);
      return;
    case MessageType::kHeartbeat: {
      Heartbeat h;
      if (const ParseResult r = ParseHeartbeat(payload, &h); !r.ok()) return nack(r.error);
      Integrate(now);
      CheckWatchdog(now);
      const JointState s = MakeState(now);
      Answer(MessageType::kBoardHeartbeat, Heartbeat{s.board_time_us, s.status, s.faults},
             in.sequence, now);
      return;
    }
    default:
      return nack(ParseError::kUnsupported);  // a board-to-host type sent to the board
  }
}

void BoardEmulator::UpdateFaults(Clock::time_point now) {
  if (options_.fault_after_s < 0) return;
  const double t = Seconds(now);
  const bool raised =
      t >= options_.fault_after_s &&
      (options_.fault_for_s == 0 || t < options_.fault_after_s + options_.fault_for_s);
  const std::uint16_t want = raised ? options_.fault_flags : 0;
  if (want == faults_) return;
  FaultReport r;
  r.board_time_us = BoardTimeUs(now);
  r.faults = want;
  r.raised = static_cast<std::uint16_t>(want & ~faults_);
  r.cleared = static_cast<std::uint16_t>(faults_ & ~want);
  faults_ = want;
  Answer(MessageType::kFaultReport, r, own_seq_++, now);
}

void BoardEmulator::Transmit(Clock::time_point now) {
  while (!outgoing_.empty()) {
    Outgoing& o = outgoing_.front();
    if (o.ready > now) return;
    const Clock::time_point begin = std::max(o.ready, line_free_);
    const Clock::time_point end = begin + WireTime(o.size, options_.baud);
    if (end > now) return;  // its last byte is not on the line yet
    line_free_ = end;
    std::bernoulli_distribution drop(options_.drop_fraction);
    if (options_.drop_fraction > 0 && drop(rng_)) {
      ++stats_.dropped_frames;
      outgoing_.pop_front();
      continue;
    }
    if (options_.corrupt_fraction > 0) {
      std::bernoulli_distribution corrupt(options_.corrupt_fraction);
      std::uniform_int_distribution<int> bit(0, 7);
      bool any = false;
      for (std::size_t i = 0; i < o.size; ++i) {
        if (corrupt(rng_)) {
          o.bytes[i] ^= static_cast<std::uint8_t>(1u << bit(rng_));
          any = true;
        }
      }
      stats_.corrupted_frames += any;
    }
    // A full pty buffer (no reader) drops the frame, as a line without a listener would.
    pty_.Write(std::span<const std::uint8_t>(o.bytes.data(), o.size), microseconds(0));
    ++stats_.frames_out;
    outgoing_.pop_front();
  }
}

BoardEmulator::Clock::time_point BoardEmulator::NextWake(Clock::time_point now) const {
  Clock::time_point t = now + IdleCap();
  if (!incoming_.empty()) t = std::min(t, incoming_.front().at);
  if (!outgoing_.empty()) {
    const auto& o = outgoing_.front();
    t = std::min(t, std::max(o.ready, line_free_) + WireTime(o.size, options_.baud));
  }
  if (configured_ && config_.stream_rate_hz > 0) t = std::min(t, next_stream_);
  if (configured_ && !watchdog_tripped_) {
    t = std::min(t, last_command_ + microseconds(config_.watchdog_timeout_us) + microseconds(1));
  }
  return t;
}

void BoardEmulator::Run(const std::atomic<bool>& stop) {
  while (!stop.load(std::memory_order_relaxed)) Poll();
}

void BoardEmulator::Poll() {
  if (!started_) {
    start_ = Clock::now();
    last_integrate_ = last_command_ = next_stream_ = line_free_ = rx_free_ = start_;
    started_ = true;
  }
  auto& buf = read_buf_;
  {
    Clock::time_point now = Clock::now();
    const double t = Seconds(now);
    UpdateFaults(now);

    if (!unplugged_ && !unplug_done_ && options_.unplug_after_s >= 0 &&
        t >= options_.unplug_after_s) {
      pty_.Unplug();
      unplugged_ = unplug_done_ = true;
      std::printf("unplugged\n");
      std::fflush(stdout);
      incoming_.clear();
      outgoing_.clear();
      decoder_.Reset();
    }
    if (unplugged_ && options_.unplug_for_s > 0 &&
        t >= options_.unplug_after_s + options_.unplug_for_s) {
      pty_.Replug();
      unplugged_ = false;
      std::printf("pty: %s (plugged in again)\n", pty_.path().c_str());
      std::fflush(stdout);
    }
    if (unplugged_) {
      Integrate(now);
      CheckWatchdog(now);
      std::this_thread::sleep_for(microseconds(1000));
      return;
    }
    if (options_.stall_after_s >= 0 && t >= options_.stall_after_s &&
        t < options_.stall_after_s + options_.stall_for_s) {
      std::this_thread::sleep_for(microseconds(1000));  // hung firmware: nothing at all
      return;
    }

    // Bytes from the host (and a tagged sample's eventfd) end the wait at once, timed events are
    // in NextWake(): the bound is a safety net (a tagged board idles longer: it is woken).
    auto wait =
        std::clamp(duration_cast<microseconds>(NextWake(now) - now), microseconds(0), IdleCap());
    // A punctual board: within --spin-us of an event, poll without sleeping (a sleep's wake-up
    // is late by tens of microseconds on a loaded machine).
    if (wait < options_.spin) wait = microseconds(0);
    // A tagged external motor's sample wakes the wait (SetJointState), and is sent at once.
    const ReadResult r = pty_.Read(buf.data(), buf.size(), wait, wake_fd_);
    now = Clock::now();
    if (r.status == IoStatus::kOk) {
      decoder_.Feed(std::span<const std::uint8_t>(buf.data(), r.count), [&](const Frame& f) {
        ++stats_.frames_in;
        Incoming in;
        // Its last byte arrives one wire time after it started, and it starts once the line
        // from the host is free (frames on a real line come one after another).
        in.at = std::max(now, rx_free_) + WireTime(WireBytes(f.payload.size()), options_.baud);
        rx_free_ = in.at;
        in.type = f.type;
        in.sequence = f.sequence;
        in.size = f.payload.size();
        std::copy(f.payload.begin(), f.payload.end(), in.payload.begin());
        incoming_.push_back(in);
      });
    }
    now = Clock::now();
    // Handled at once, as of the time its last byte arrives (the model is integrated up to that
    // time; nothing else reaches the board before it): the answer then needs one timed wake-up,
    // at the end of its own wire time, not two.
    while (!incoming_.empty()) {
      Integrate(incoming_.front().at);
      Handle(incoming_.front(), incoming_.front().at);
      incoming_.pop_front();
    }
    Integrate(now);
    CheckWatchdog(now);
    if (options_.external_step_tag && configured_) {
      bool fresh = false;
      {
        std::lock_guard lock(external_mutex_);
        fresh = external_new_;
        external_new_ = false;
      }
      if (fresh) {
        Answer(MessageType::kJointState, MakeState(now), own_seq_++, now);
        // The external motor's samples are the stream (e.g. palm_world's steps); the board's own
        // clock sends the last sample again only when none came for one and a half periods (a
        // board keeps streaming whatever its motors do: a late world is not a silent board).
        if (config_.stream_rate_hz > 0) {
          next_stream_ =
              now + duration_cast<nanoseconds>(duration<double>(1.5 / config_.stream_rate_hz));
        }
      }
    }
    if (configured_ && config_.stream_rate_hz > 0 && now >= next_stream_) {
      Answer(MessageType::kJointState, MakeState(now), own_seq_++, now);
      const auto period =
          duration_cast<nanoseconds>(duration<double>(1.0 / config_.stream_rate_hz));
      next_stream_ += period;
      if (next_stream_ < now) next_stream_ = now + period;
    }
    Transmit(Clock::now());
  }
}

}  // namespace palm::bridge::modbot
