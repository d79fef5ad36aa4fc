#include "palm/nodes/finger_host.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

#include "palm/common/config_file.h"
#include "palm/common/flags.h"
#include "palm/common/yaml_map.h"

namespace palm::nodes {

std::map<std::uint32_t, std::unique_ptr<plant::Plant>> SimulatedPlants(
    const std::vector<std::uint32_t>&) {
  return {};
}

namespace {
std::string List(const std::vector<std::uint32_t>& ids) {
  std::string s;
  for (std::uint32_t id : ids) s += (s.empty() ? "" : ",") + std::to_string(id);
  return s.empty() ? "none" : s;
}
}  // namespace

// Threads: the host's own (Run) starts, stops and joins the fingers; each finger runs on a
// thread of its own (FingerNode::Run, as in a process of its own) and only sets its slot's
// `done` and wakes the host when it ends.
struct FingerHost::Impl {
  struct Slot {
    std::atomic<bool> leave{false};  // the host stops this finger
    std::atomic<bool> done{false};
    int status = 0;  // written by the finger's thread before `done`
    std::thread thread;
  };

  Impl(FingerHostOptions o, const hand::Scenario& s, std::function<std::vector<std::uint32_t>()> l,
       PlantFactory p, std::function<bool()> r, std::function<bool()> st,
       std::shared_ptr<transport::InMemoryBus> b)
      : o_(std::move(o)),
        scenario_(s),
        list_(std::move(l)),
        plants_(std::move(p)),
        reload_(std::move(r)),
        stop_(std::move(st)),
        bus_(std::move(b)) {}

  int Run();
  void Apply(const std::vector<std::uint32_t>& wanted);
  void Start(const std::vector<std::uint32_t>& ids);
  void Reap();
  void Wake() {
    { std::lock_guard lock(mutex_); }
    cv_.notify_all();
  }

  const FingerHostOptions o_;
  const hand::Scenario& scenario_;
  const std::function<std::vector<std::uint32_t>()> list_;
  const PlantFactory plants_;
  const std::function<bool()> reload_, stop_;
  const std::shared_ptr<transport::InMemoryBus> bus_;
  std::map<std::uint32_t, std::unique_ptr<Slot>> slots_;  // the host thread's own
  std::set<std::uint32_t> restart_;  // listed again while leaving: started once it has left
  int worst_ = 0;
  mutable std::mutex mutex_;  // running_, and the wait below
  std::condition_variable cv_;
  std::vector<std::uint32_t> running_;
};

void FingerHost::Impl::Start(const std::vector<std::uint32_t>& ids) {
  if (ids.empty()) return;
  std::map<std::uint32_t, std::unique_ptr<plant::Plant>> plants;
  try {
    plants = plants_(ids);
  } catch (const std::exception& e) {
    node::Log("error: no plants for finger(s) %s: %s; they do not start", List(ids).c_str(),
              e.what());
    worst_ = std::max(worst_, 2);
    return;
  }
  for (std::uint32_t id : ids) {
    FingerOptions f = o_.finger;
    f.id = id;
    f.node.name = "palm_finger_" + std::to_string(id);
    f.process = o_.name;  // its descriptor names the host
    if (!f.node.report.empty()) f.node.report += "." + std::to_string(id);
    std::unique_ptr<plant::Plant> plant;
    if (auto it = plants.find(id); it != plants.end()) plant = std::move(it->second);
    auto slot = std::make_unique<Slot>();
    Slot* s = slot.get();
    // The node is made on its own thread: its runtime asks for realtime scheduling and CPU
    // affinity for the calling thread, which its participant's threads then inherit.
    s->thread = std::thread([this, s, f, plant = std::move(plant)]() mutable {
      node::SetThreadLogName(f.node.name);
      s->status = node::RunGuarded([&] {
        FingerNode finger(
            f, scenario_, std::move(plant), [this, s] { return s->leave.load() || stop_(); }, bus_);
        return finger.Run();
      });
      s->done = true;
      Wake();
    });
    slots_[id] = std::move(slot);
  }
}

void FingerHost::Impl::Apply(const std::vector<std::uint32_t>& wanted) {
  const std::set<std::uint32_t> want(wanted.begin(), wanted.end());
  std::vector<std::uint32_t> leaving, joining;
  for (auto& [id, slot] : slots_) {
    if (want.count(id) == 0 && !slot->leave) {
      slot->leave = true;
      leaving.push_back(id);
    }
  }
  restart_.clear();
  for (std::uint32_t id : want) {
    auto it = slots_.find(id);
    if (it == slots_.end()) {
      joining.push_back(id);
    } else if (it->second->leave) {
      restart_.insert(id);  // still leaving: back once it has left
    }
  }
  node::Log("fingers: %s (joining: %s; leaving: %s)", List(wanted).c_str(), List(joining).c_str(),
            List(leaving).c_str());
  Start(joining);
}

void FingerHost::Impl::Reap() {
  std::vector<std::uint32_t> again;
  for (auto it = slots_.begin(); it != slots_.end();) {
    Slot& s = *it->second;
    if (!s.done) {
      ++it;
      continue;
    }
    s.thread.join();
    const bool asked = s.leave && !stop_();
    node::Log("finger %u ended (exit status %d%s)", it->first, s.status,
              asked ? ", stopped by the host" : "");
    worst_ = std::max(worst_, s.status);
    if (restart_.erase(it->first) != 0) again.push_back(it->first);
    it = slots_.erase(it);
  }
  Start(again);
  std::vector<std::uint32_t> ids;
  for (const auto& [id, slot] : slots_) {
    if (!slot->leave) ids.push_back(id);
  }
  std::lock_guard lock(mutex_);
  running_ = std::move(ids);
}

int FingerHost::Impl::Run() {
  Apply(list_());
  Reap();
  while (!stop_()) {
    if (reload_()) {
      try {
        Apply(list_());
      } catch (const std::exception& e) {
        node::Log("error: the finger list was not reloaded: %s; the fingers run on as they are",
                  e.what());
      }
    }
    Reap();
    if (!o_.keep_running && slots_.empty()) break;
    std::unique_lock lock(mutex_);
    cv_.wait_for(lock, std::chrono::milliseconds(50));
  }
  // A stop: every finger sees it (its stop function) and leaves at once.
  for (auto& [id, slot] : slots_) slot->thread.join();
  for (auto& [id, slot] : slots_) worst_ = std::max(worst_, slot->status);
  node::Log("host %s ended (%zu fingers at the stop)", o_.name.c_str(), slots_.size());
  slots_.clear();
  return worst_;
}

FingerHost::FingerHost(FingerHostOptions options, const hand::Scenario& scenario,
                       std::function<std::vector<std::uint32_t>()> list, PlantFactory plants,
                       std::function<bool()> reload, std::function<bool()> stop,
                       std::shared_ptr<transport::InMemoryBus> bus)
    : impl_(std::make_unique<Impl>(std::move(options), scenario, std::move(list), std::move(plants),
                                   std::move(reload), std::move(stop), std::move(bus))) {}
FingerHost::~FingerHost() = default;
int FingerHost::Run() {
  return impl_->Run();
}
std::vector<std::uint32_t> FingerHost::running() const {
  std::lock_guard lock(impl_->mutex_);
  return impl_->running_;
}

std::vector<std::uint32_t> ParseFingerIds(const std::string& flag, const std::string& text) {
  std::vector<std::uint32_t> ids;
  std::size_t at = 0;
  while (true) {
    const std::size_t comma = text.find(',', at);
    const std::string part = text.substr(at, comma == std::string::npos ? comma : comma - at);
    const auto id = static_cast<std::uint32_t>(core::ParseCount(flag, part, 0, 65535));
    if (std::find(ids.begin(), ids.end(), id) != ids.end()) {
      throw std::invalid_argument(flag + ": finger " + part + " is listed twice");
    }
    ids.push_back(id);
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  return ids;
}

std::vector<std::uint32_t> LoadFingerList(const std::string& file) {
  YAML::Node root;
  try {
    root = YAML::Load(core::ReadConfigFile(file));
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(file + ": not YAML: " + e.what());
  }
  core::YamlMap top(root, "", file);
  YAML::Node list;
  if (!top.Find("fingers", &list) || !list.IsSequence()) {
    top.Fail("fingers", "expected a list of finger ids, e.g. [0, 1, 2, 3]");
  }
  std::vector<std::uint32_t> ids;
  for (const YAML::Node& n : list) {
    const long long id = top.As<long long>("fingers", n, "expected finger ids 0..65535");
    if (id < 0 || id > 65535)
      top.Fail("fingers", "finger id " + std::to_string(id) + " is not in 0..65535");
    if (std::find(ids.begin(), ids.end(), static_cast<std::uint32_t>(id)) != ids.end()) {
      top.Fail("fingers", "finger " + std::to_string(id) + " is listed twice");
    }
    ids.push_back(static_cast<std::uint32_t>(id));
  }
  top.Finish();
  return ids;
}

}  // namespace palm::nodes
