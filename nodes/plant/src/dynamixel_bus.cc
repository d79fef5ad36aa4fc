#include "palm/plant/dynamixel_bus.h"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "dxl_common.h"
#include "palm/bridge/dynamixel/hand_bus.h"

namespace palm::plant {
namespace {

namespace dxl = bridge::dxl;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

// How long Configure/Activate/Deactivate wait for their job on the bus thread: a set-up is about
// 30 transactions, each tried for up to 300 ms when it goes unanswered.
constexpr auto kJobWait = 15s;
// A finger whose servos stopped on their own is set up again at most this often.
constexpr auto kSetupAgainEvery = 500ms;
// Set-up transactions run back to back (up to this many between cycles) while no finger cycles.
constexpr int kIdleSteps = 50;

class BusImpl;

// One finger's plant: a view of its slot of the bus.
class BusFingerPlant final : public Plant {
 public:
  BusFingerPlant(std::shared_ptr<BusImpl> bus, std::size_t index)
      : bus_(std::move(bus)), i_(index) {}
  ~BusFingerPlant() override;
  Status Configure(msg::FingerDescriptor* descriptor) override;
  Status Activate(Callbacks callbacks) override;
  Status Write(const msg::FingerActuation& actuation) override;
  Status Deactivate() override;
  Health health() const override;
  msg::FingerKind kind() const override { return msg::FingerKind::kDynamixel; }

 private:
  std::shared_ptr<BusImpl> bus_;
  const std::size_t i_;
};

class BusImpl final : public DynamixelBus, public std::enable_shared_from_this<BusImpl> {
 public:
  enum class Request : std::uint8_t { kNone, kIdentify, kActivate, kDeactivate };

  BusImpl(dxl::BusConfig config, bridge::SerialLink link)
      : hand_(std::move(config), std::move(link)), slots_(hand_.finger_count()) {
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      slots_[i].id = hand_.config().fingers[i].finger_id;
    }
  }
  void Start() {
    thread_ = std::thread([this] { Loop(); });
  }
  ~BusImpl() override {
    {
      std::lock_guard lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
    // Every plant is gone (each deactivated its finger); a finger still cycling is stopped here.
    for (std::size_t i = 0; i < hand_.finger_count(); ++i) {
      if (hand_.state(i) == dxl::HandBus::State::kActive) hand_.StartShutdown(i);
    }
    for (int k = 0; k < 1000 && hand_.Step(); ++k) {
    }
  }

  std::vector<std::uint32_t> finger_ids() const override {
    std::vector<std::uint32_t> ids;
    for (const Slot& s : slots_) ids.push_back(s.id);
    return ids;
  }
  std::unique_ptr<Plant> MakePlant(std::uint32_t finger_id) override {
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (slots_[i].id != finger_id) continue;
      if (slots_[i].plant) return nullptr;
      slots_[i].plant = true;
      slots_[i].configured = false;
      slots_[i].health = {false, Status::kNotActive, "not configured"};
      return std::make_unique<BusFingerPlant>(shared_from_this(), i);
    }
    return nullptr;
  }
  DynamixelBusStats stats() const override {
    std::lock_guard lock(mutex_);
    return stats_;
  }
  const dxl::BusConfig& config() const override { return hand_.config(); }

  // --- for the plants ---
  std::uint32_t id(std::size_t i) const { return slots_[i].id; }
  void Release(std::size_t i) {
    std::lock_guard lock(mutex_);
    slots_[i].plant = false;
    slots_[i].callbacks = {};  // the plant's callbacks go with it
    ++slots_[i].callbacks_version;
  }

  Status Configure(std::size_t i, msg::FingerDescriptor* d) {
    {
      std::lock_guard lock(mutex_);
      if (slots_[i].active) return Status::kRefused;
    }
    double tau_max = 0;
    const Status s = Run(i, Request::kIdentify, &tau_max);
    if (s != Status::kOk) return s;
    std::lock_guard lock(mutex_);
    Slot& slot = slots_[i];
    if (d != nullptr) {
      d->finger_id = slot.id;
      d->kind = msg::FingerKind::kDynamixel;
      for (double& t : d->torque_max) t = t > 0 ? std::min(t, tau_max) : tau_max;
      slot.geometry = detail::FingerGeometry(*d);
    }
    slot.configured = true;
    slot.health = {false, Status::kNotActive, "configured, not active"};
    return Status::kOk;
  }

  Status Activate(std::size_t i, Callbacks cb) {
    {
      std::lock_guard lock(mutex_);
      Slot& slot = slots_[i];
      if (!slot.configured || slot.active) return Status::kNotActive;
      slot.callbacks = std::move(cb);
      ++slot.callbacks_version;
      slot.newest = msg::FingerActuation{};
      slot.newest.finger_id = slot.id;
      slot.samples = 0;
    }
    return Run(i, Request::kActivate, nullptr);
  }

  Status Deactivate(std::size_t i) {
    {
      std::lock_guard lock(mutex_);
      if (!slots_[i].active) return Status::kNotActive;
    }
    const Status s = Run(i, Request::kDeactivate, nullptr);
    std::lock_guard lock(mutex_);
    return s == Status::kOk && slots_[i].health.why == "shut down" ? Status::kOk : Status::kTimeout;
  }

  Status Write(std::size_t i, const msg::FingerActuation& a) {
    std::lock_guard lock(mutex_);
    Slot& slot = slots_[i];
    if (!slot.active) return Status::kNotActive;
    if (!std::isfinite(a.torque[0]) || !std::isfinite(a.torque[1])) return Status::kRefused;
    slot.newest = a;
    return slot.health.ok ? Status::kOk : slot.health.status;
  }

  Health health(std::size_t i) const {
    std::lock_guard lock(mutex_);
    return slots_[i].health;
  }

 private:
  struct Slot {
    std::uint32_t id = 0;
    bool plant = false, configured = false;
    bool active = false;  // delivering joint states and taking writes
    Callbacks callbacks;
    std::uint64_t callbacks_version = 0;
    msg::FingerActuation newest;
    Health health{false, Status::kNotActive, "not configured"};
    detail::FingerGeometry geometry;
    std::uint64_t samples = 0;
    // A request of the plant and its answer (the bus thread runs it).
    Request request = Request::kNone;
    std::uint64_t request_seq = 0, done_seq = 0;
    Status done_status = Status::kOk;
    double torque_limit = 0;
    // The bus thread's own.
    std::uint64_t taken_seq = 0, ticket = 0;
    Request running = Request::kNone;
    Clock::time_point last_setup{};
  };

  // Hands a request to the bus thread and waits for its end (bounded).
  Status Run(std::size_t i, Request r, double* tau_max) {
    std::unique_lock lock(mutex_);
    Slot& slot = slots_[i];
    slot.request = r;
    const std::uint64_t seq = ++slot.request_seq;
    cv_.notify_all();
    if (!cv_.wait_for(lock, kJobWait, [&] { return slot.done_seq >= seq || stop_; }) ||
        slot.done_seq < seq) {
      return Status::kTimeout;
    }
    if (tau_max != nullptr) *tau_max = slot.torque_limit;
    return slot.done_status;
  }

  // The bus thread: requests in, set-up steps, one cycle, results and joint states out.
  void Loop() {
    const auto period = std::chrono::microseconds(hand_.config().period_us);
    auto next = Clock::now();
    // What a cycle delivers, per finger, run outside the lock through the thread's own copy of the
    // finger's callbacks (copied when the plant gives new ones, not per cycle).
    out_.resize(slots_.size());
    done_.reserve(slots_.size());
    while (true) {
      bool any_active = false;
      {
        std::unique_lock lock(mutex_);
        if (stop_) break;
        for (std::size_t i = 0; i < slots_.size(); ++i) {
          Slot& s = slots_[i];
          if (s.request != Request::kNone && s.request_seq != s.taken_seq) {
            s.taken_seq = s.request_seq;
            s.running = s.request;
            s.request = Request::kNone;
            switch (s.running) {
              case Request::kIdentify:
                s.ticket = hand_.StartIdentify(i);
                break;
              case Request::kActivate:
                s.ticket = hand_.StartSetup(i);
                s.last_setup = Clock::now();
                break;
              case Request::kDeactivate:
                s.active = false;  // no joint state or write from here on
                s.ticket = hand_.StartShutdown(i);
                break;
              case Request::kNone:
                break;
            }
          }
          if (s.active) hand_.SetTorque(i, {s.newest.torque[0], s.newest.torque[1]});
          any_active = any_active || hand_.state(i) == dxl::HandBus::State::kActive;
        }
        if (!any_active && !hand_.JobsPending()) {
          // Nothing to cycle: wait for a request.
          cv_.wait_for(lock, 100ms);
          next = Clock::now();
          continue;
        }
      }
      // Set-up transactions ride between cycles; while nothing cycles they run back to back.
      for (int k = 0; k < (any_active ? 1 : kIdleSteps) && hand_.Step(); ++k) {
      }
      hand_.Cycle();
      Deliver();
      for (Out& o : out_) {
        if (o.health_changed && o.callbacks.on_health) o.callbacks.on_health(o.health);
        if (o.joints && o.callbacks.on_joints) o.callbacks.on_joints(o.js);
        o.health_changed = o.joints = false;
      }
      if (!done_.empty()) {
        // A request is answered after the callbacks it caused: once Deactivate() returns, its
        // finger's callbacks are not called any more.
        std::lock_guard lock(mutex_);
        for (std::size_t i : done_) slots_[i].done_seq = slots_[i].taken_seq;
        done_.clear();
        cv_.notify_all();
      }
      next += period;
      const auto now = Clock::now();
      if (next < now) {
        if (any_active) {
          std::lock_guard lock(mutex_);
          ++stats_.overruns;
        }
        next = now;  // a stall: no burst of catch-up cycles
      }
      std::this_thread::sleep_until(next);
    }
  }

  // After a cycle: finished jobs answer their requests, fingers that stopped on their own are set
  // up again, health changes and joint states are put out for the callbacks (out_).
  void Deliver() {
    std::lock_guard lock(mutex_);
    const dxl::HandBusStats& hs = hand_.stats();
    stats_.cycles = hs.cycles;
    stats_.sync_writes = hs.sync_writes;
    stats_.sync_reads = hs.sync_reads;
    stats_.servos_last = hs.servos_last;
    stats_.setup_steps = hs.steps;
    stats_.watchdog_reads = hs.watchdog_reads;
    stats_.probes = hs.probes;
    const auto now = Clock::now();
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      Slot& s = slots_[i];
      if (out_[i].version != s.callbacks_version) {
        out_[i].callbacks = s.callbacks;
        out_[i].version = s.callbacks_version;
      }
      Health h = s.health;
      if (s.running != Request::kNone && hand_.finished_job(i) >= s.ticket) {
        const bool ok = hand_.finished_ok(i);
        const Health fh = detail::HealthOf(hand_.health(i));
        if (s.running == Request::kIdentify) {
          s.torque_limit = hand_.TorqueLimit(i);
          s.done_status = ok ? Status::kOk : fh.status;
          if (!ok) h = fh;
        } else if (s.running == Request::kActivate) {
          s.done_status = ok ? Status::kOk : fh.status;
          s.active = ok;
          h = ok ? Health{} : fh;
          if (!ok) hand_.StartShutdown(i);  // torque off, as after any failed set-up
        } else {
          s.done_status = Status::kOk;
          h = {false, Status::kNotActive, hand_.health(i).why};
        }
        s.running = Request::kNone;
        done_.push_back(i);  // answered once this Deliver's callbacks have run
      } else if (s.active && s.running == Request::kNone) {
        const dxl::HandBus::State st = hand_.state(i);
        if (st == dxl::HandBus::State::kActive) {
          h = detail::HealthOf(hand_.health(i));
          // Servos that stopped on their own (bus watchdog) or came back from a power loss are set
          // up again, at most twice a second; the finger stays safe until then.
          if (hand_.NeedsSetup(i) && now - s.last_setup >= kSetupAgainEvery) {
            s.last_setup = now;
            hand_.StartSetup(i);
          }
        } else if (st == dxl::HandBus::State::kIdle && hand_.finished_job(i) > 0 &&
                   !hand_.finished_ok(i)) {
          // A set-up again that failed: try again later (the finger stays safe meanwhile).
          const Health fh = detail::HealthOf(hand_.health(i));
          h = {false, fh.status, "set up again failed: " + fh.why};
          if (now - s.last_setup >= kSetupAgainEvery) {
            s.last_setup = now;
            hand_.StartSetup(i);
          }
        }
      }
      if (!(h == s.health)) {
        s.health = h;
        out_[i].health = h;
        out_[i].health_changed = true;
      }
      if (!s.active || hand_.state(i) != dxl::HandBus::State::kActive) continue;
      const dxl::FingerFeedback& fb = hand_.feedback(i);
      if (!fb.fresh[0] || !fb.fresh[1] || !out_[i].callbacks.on_joints) continue;
      msg::JointState js;
      js.finger_id = s.id;
      // A hardware finger has no world step: each sample is a step of its own.
      js.step = ++s.samples;
      js.stamp_ns =
          std::chrono::duration_cast<std::chrono::nanoseconds>(now.time_since_epoch()).count();
      js.position = {fb.q[0], fb.q[1]};
      js.velocity = {fb.dq[0], fb.dq[1]};
      js.torque = {fb.tau[0], fb.tau[1]};
      s.geometry.Place(fb.q, fb.dq, &js);
      out_[i].js = js;
      out_[i].joints = true;
    }
  }

  dxl::HandBus hand_;  // the bus thread's (and the destructor's once it stopped)
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<Slot> slots_;  // under mutex_
  bool stop_ = false;
  DynamixelBusStats stats_;
  std::vector<std::size_t> done_;  // the bus thread's: requests finished, to answer
  struct Out {
    Callbacks callbacks;  // the thread's copy of the slot's
    std::uint64_t version = 0;
    bool health_changed = false, joints = false;
    Health health;
    msg::JointState js;
  };
  std::vector<Out> out_;  // the bus thread's
  std::thread thread_;
};

BusFingerPlant::~BusFingerPlant() {
  bus_->Deactivate(i_);
  bus_->Release(i_);
}
Status BusFingerPlant::Configure(msg::FingerDescriptor* d) {
  return bus_->Configure(i_, d);
}
Status BusFingerPlant::Activate(Callbacks callbacks) {
  return bus_->Activate(i_, std::move(callbacks));
}
Status BusFingerPlant::Write(const msg::FingerActuation& a) {
  return bus_->Write(i_, a);
}
Status BusFingerPlant::Deactivate() {
  return bus_->Deactivate(i_);
}
Health BusFingerPlant::health() const {
  return bus_->health(i_);
}

}  // namespace

std::shared_ptr<DynamixelBus> DynamixelBus::Open(dxl::BusConfig config,
                                                 std::optional<int> link_baud) {
  config.Validate();
  const int baud = link_baud.value_or(config.baud);
  if (!bridge::IsSupportedBaud(baud)) {
    throw std::invalid_argument("baud: " + std::to_string(baud) +
                                " is not a rate the serial link supports");
  }
  bridge::SerialLink link = bridge::SerialLink::Open(config.port, baud);
  auto bus = std::make_shared<BusImpl>(std::move(config), std::move(link));
  bus->Start();
  return bus;
}

std::shared_ptr<DynamixelBus> DynamixelBus::Open(const std::string& config_file,
                                                 std::optional<int> link_baud) {
  return Open(dxl::LoadBusConfig(config_file), link_baud);
}

std::map<std::uint32_t, std::unique_ptr<Plant>> OpenDynamixelBus(const std::string& config_file,
                                                                 std::optional<int> link_baud) {
  const std::shared_ptr<DynamixelBus> bus = DynamixelBus::Open(config_file, link_baud);
  std::map<std::uint32_t, std::unique_ptr<Plant>> plants;
  for (std::uint32_t id : bus->finger_ids()) plants.emplace(id, bus->MakePlant(id));
  return plants;
}

}  // namespace palm::plant
