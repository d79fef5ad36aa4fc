#include "integration/node_set.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "palm/transport/topics.h"

namespace palm::testing {

NodeSet::NodeSet(std::string scenario, int domain, std::string clock, std::string dir)
    : scenario_(std::move(scenario)),
      clock_(std::move(clock)),
      dir_(std::move(dir)),
      domain_(domain) {}

NodeSet::~NodeSet() {
  for (auto& [name, p] : nodes_) p->Stop(std::chrono::milliseconds(3000));
}

Process& NodeSet::Start(const std::string& name, const std::string& exe,
                        std::vector<std::string> args) {
  const std::vector<std::string> common = {
      "--config", scenario_, "--domain", std::to_string(domain_), "--clock", clock_};
  args.insert(args.end(), common.begin(), common.end());
  args.insert(args.end(), common_.begin(), common_.end());
  const std::string report = dir_ + "/" + name + ".report.json";
  std::remove(report.c_str());  // a restarted node's report is its own
  args.insert(args.end(), {"--report", report});
  auto it = nodes_.find(name);
  if (it != nodes_.end()) it->second->Stop();
  auto p = std::make_unique<Process>(Process::Start(exe, args, dir_ + "/" + name + ".log"));
  auto& slot = nodes_[name];
  slot = std::move(p);
  return *slot;
}

Json NodeSet::Report(const std::string& name) {
  Process& p = Get(name);
  if (p.Running()) p.Stop(std::chrono::milliseconds(10000));
  return Json::ReadFile(dir_ + "/" + name + ".report.json");
}

Json NodeSet::Report(const std::string& name, std::uint32_t finger) {
  Process& p = Get(name);
  if (p.Running()) p.Stop(std::chrono::milliseconds(10000));
  return Json::ReadFile(dir_ + "/" + name + ".report.json." + std::to_string(finger));
}

Process& NodeSet::StartWorld(const std::string& dds, const std::vector<std::string>& extra) {
  std::vector<std::string> args = {"--dds", dds, "--record", dir_ + "/world.csv"};
  args.insert(args.end(), extra.begin(), extra.end());
  return Start("world", PALM_WORLD_EXE, args);
}

namespace {
std::vector<std::string> With(std::vector<std::string> args,
                              const std::vector<std::string>& extra) {
  args.insert(args.end(), extra.begin(), extra.end());
  return args;
}
}  // namespace

Process& NodeSet::StartPlanner(const std::string& dds, const std::string& name,
                               const std::vector<std::string>& extra) {
  return Start(name, PALM_PLANNER_EXE, With({"--dds", dds}, extra));
}

Process& NodeSet::StartCoordinator(const std::string& dds, const std::string& name,
                                   const std::vector<std::string>& extra) {
  return Start(name, PALM_COORDINATOR_EXE, With({"--dds", dds}, extra));
}

Process& NodeSet::StartFinger(std::uint32_t id, const std::string& dds,
                              const std::vector<std::string>& extra, const std::string& name) {
  return Start(name.empty() ? "finger" + std::to_string(id) : name, PALM_FINGER_EXE,
               With({"--id", std::to_string(id), "--dds", dds}, extra));
}

Process& NodeSet::StartFingerHost(const std::string& name, const std::vector<std::uint32_t>& ids,
                                  const std::string& dds, const std::vector<std::string>& extra,
                                  const std::string& file) {
  std::string list;
  for (std::uint32_t id : ids) list += (list.empty() ? "" : ",") + std::to_string(id);
  std::vector<std::string> args = ids.empty() ? std::vector<std::string>{"--fingers", file}
                                              : std::vector<std::string>{"--id", list};
  args.insert(args.end(), {"--host-name", name, "--dds", dds});
  return Start(name, PALM_FINGER_EXE, With(args, extra));
}

std::string NodeSet::Logs() const {
  std::string all;
  for (const auto& [name, p] : nodes_) {
    std::string log = p->Log();
    if (log.size() > 6000) log = "...\n" + log.substr(log.size() - 6000);
    all += "----- " + name + " -----\n" + log;
  }
  return all;
}

void Observer::Owners::Note(std::uint32_t replica, Clock::time_point now) {
  if (any && replica != owner) changes.push_back({owner, replica, last, now});
  any = true;
  owner = replica;
  last = now;
}

Observer::Observer(int domain, double exclusive_deadline_s, transport::SecurityOptions security,
                   transport::Backend backend) {
  transport::ParticipantOptions o;
  o.backend = backend;
  o.domain_id = domain;
  o.name = "palm_test_observer";
  o.security = std::move(security);
  participant_ = transport::Participant::Create(o);
  const transport::EndpointOptions exclusive{.deadline_s = exclusive_deadline_s};
  commands_ = participant_->CreateReader<msg::FingerCommand>(
      topics::kFingerCommand, topics::kMonitorExclusiveProfile,
      {.on_data =
           [this](const msg::FingerCommand& c, const transport::SampleInfo&) {
             std::lock_guard lock(mutex_);
             auto& f = fingers_[c.finger_id];
             const auto now = Clock::now();
             if (!f.first_command) f.first_command = now;
             f.last_command = now;
             f.command = c;
             command_owners_[c.finger_id].Note(c.replica, now);
             commands_of_[c.finger_id].emplace_back(now, c);
           }},
      transport::EndpointOptions{.deadline_s = exclusive_deadline_s,
                                 .partition = topics::kEveryFingerPartition});
  wrenches_ = participant_->CreateReader<msg::WrenchCommand>(
      topics::kWrench, topics::kMonitorExclusiveProfile,
      {.on_data =
           [this](const msg::WrenchCommand& w, const transport::SampleInfo&) {
             std::lock_guard lock(mutex_);
             wrench_owners_.Note(w.replica, Clock::now());
           }},
      exclusive);
  states_ = participant_->CreateReader<msg::FingerState>(
      topics::kFingerState, topics::kMonitorProfile,
      {.on_data =
           [this](const msg::FingerState& s, const transport::SampleInfo&) {
             std::lock_guard lock(mutex_);
             auto& f = fingers_[s.finger_id];
             f.state = s;
             f.last_state = Clock::now();
           }},
      {.partition = topics::kEveryFingerPartition});
  objects_ = participant_->CreateReader<msg::ObjectState>(
      topics::kObjectState, topics::kMonitorProfile,
      {.on_data = [this](const msg::ObjectState& s, const transport::SampleInfo&) {
        std::lock_guard lock(mutex_);
        object_ = s;
        ++object_samples_;
      }});
  health_ = participant_->CreateReader<msg::NodeDiagnostics>(
      topics::kDiagnostics, topics::kDiagnosticsProfile,
      {.on_data = [this](const msg::NodeDiagnostics& d, const transport::SampleInfo&) {
        std::lock_guard lock(mutex_);
        diagnostics_[d.node] = d;
      }});
}

std::optional<msg::NodeDiagnostics> Observer::Diagnostics(const std::string& node) const {
  std::lock_guard lock(mutex_);
  auto it = diagnostics_.find(node);
  if (it == diagnostics_.end()) return std::nullopt;
  return it->second;
}

Observer::FingerLog Observer::Finger(std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  auto it = fingers_.find(id);
  return it == fingers_.end() ? FingerLog{} : it->second;
}

std::vector<Observer::OwnerChange> Observer::CommandOwners(std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  auto it = command_owners_.find(id);
  return it == command_owners_.end() ? std::vector<OwnerChange>{} : it->second.changes;
}

std::vector<Observer::OwnerChange> Observer::WrenchOwners() const {
  std::lock_guard lock(mutex_);
  return wrench_owners_.changes;
}

std::uint32_t Observer::WrenchReplica() const {
  std::lock_guard lock(mutex_);
  return wrench_owners_.owner;
}

std::vector<std::pair<Clock::time_point, msg::FingerCommand>> Observer::Commands(
    std::uint32_t id) const {
  std::lock_guard lock(mutex_);
  auto it = commands_of_.find(id);
  return it == commands_of_.end() ? std::vector<std::pair<Clock::time_point, msg::FingerCommand>>{}
                                  : it->second;
}

msg::ObjectState Observer::Object() const {
  std::lock_guard lock(mutex_);
  return object_;
}

std::uint64_t Observer::object_samples() const {
  std::lock_guard lock(mutex_);
  return object_samples_;
}

void Observer::Reset(std::uint32_t id) {
  std::lock_guard lock(mutex_);
  fingers_.erase(id);
}

std::vector<std::vector<double>> ReadObjectTrajectory(const std::string& csv) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error("cannot read " + csv);
  std::string line;
  std::getline(in, line);  // header: t, step, x, y, theta, vx, vy, omega, ...
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string cell;
    std::vector<double> row;
    for (int c = 0; c < 8 && std::getline(s, cell, ','); ++c) {
      if (c >= 2) row.push_back(std::stod(cell));
    }
    rows.push_back(row);
  }
  return rows;
}

std::string LastJsonLine(const std::string& text) {
  std::stringstream s(text);
  std::string line, last;
  while (std::getline(s, line)) {
    if (!line.empty() && line[0] == '{') last = line;
  }
  return last;
}

void RecordInProcess(const std::string& scenario, const std::string& dir) {
  Process reference = Process::Start(
      PALM_RUN_EXE, {"--scenario", scenario, "--record", dir + "/inprocess.csv", "--quiet"},
      dir + "/palm_run.log");
  ASSERT_EQ(reference.WaitFor(std::chrono::seconds(60)), 0) << reference.Log();
}

double LargestStateDifference(const std::string& expected_csv, const std::string& actual_csv) {
  const auto expected = ReadObjectTrajectory(expected_csv);
  const auto actual = ReadObjectTrajectory(actual_csv);
  EXPECT_EQ(actual.size(), expected.size());
  double worst = actual.size() == expected.size() && !actual.empty() ? 0.0 : INFINITY;
  for (std::size_t k = 0; k < std::min(expected.size(), actual.size()); ++k) {
    for (std::size_t c = 0; c < expected[k].size(); ++c) {
      worst = std::max(worst, std::abs(actual[k][c] - expected[k][c]));
    }
  }
  return worst;
}

bool HeldFor(const Observer& o, double seconds) {
  return WaitUntil([&] { return o.Object().step >= seconds * 200; }, std::chrono::seconds(60));
}

void ExpectWorldNotDropped(NodeSet& nodes) {
  Process& world = nodes.Get("world");
  ASSERT_EQ(world.WaitFor(std::chrono::seconds(90)), 0) << nodes.Logs();
  const std::string summary = LastJsonLine(world.Log());
  EXPECT_NE(summary.find("\"dropped\":false"), std::string::npos) << summary;
}

std::optional<Takeover> MeasureTakeover(
    const std::vector<std::pair<Clock::time_point, msg::FingerCommand>>& commands,
    std::uint32_t from, std::uint32_t to, Clock::time_point since) {
  auto norm = [](const msg::FingerCommand& a, const msg::FingerCommand& b) {
    return std::hypot(a.force[0] - b.force[0], a.force[1] - b.force[1]);
  };
  for (std::size_t k = 1; k < commands.size(); ++k) {
    const auto& [at, first] = commands[k];
    const msg::FingerCommand& last = commands[k - 1].second;
    if (at <= since || first.replica != to || last.replica != from) continue;
    Takeover t;
    t.gap_steps = first.step > last.step ? first.step - last.step : 1;
    t.jump = norm(first, last);
    constexpr std::uint64_t kWindow = 200;
    for (std::size_t i = 0; i < k; ++i) {
      const msg::FingerCommand& a = commands[i].second;
      if (a.replica != from || a.step + kWindow < last.step) continue;
      for (std::size_t j = i + 1; j < k && commands[j].second.step <= a.step + t.gap_steps; ++j) {
        if (commands[j].second.replica == from)
          t.explained = std::max(t.explained, norm(commands[j].second, a));
      }
    }
    return t;
  }
  return std::nullopt;
}

}  // namespace palm::testing
