#include "palm/hand/recorder.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <ostream>
#include <sstream>

#include "palm/common/json.h"
#include "palm/common/quantile.h"

namespace palm::hand {

namespace {

Stats MakeStats(std::vector<double> v) {
  Stats s;
  s.count = v.size();
  if (v.empty()) return s;
  double sq = 0.0;
  for (double x : v) sq += x * x;
  s.rms = std::sqrt(sq / static_cast<double>(v.size()));
  std::sort(v.begin(), v.end());
  s.median = core::QuantileOfSorted(v, 0.5);
  s.p99 = core::QuantileOfSorted(v, 0.99);
  s.max = v.back();
  return s;
}

// The element of `items` with this finger id, or nullptr.
template <class T>
const T* FindId(std::span<const T> items, std::uint32_t id) {
  for (const T& item : items) {
    if (item.finger_id == id) return &item;
  }
  return nullptr;
}

double WrapAngle(double a) {
  return std::remainder(a, 2.0 * std::numbers::pi);
}

const char* ModeName(msg::FingerMode m) {
  // The IDL's enum values, as the CSV's mode columns have always written them.
  static constexpr const char* kNames[] = {"0", "1", "2", "3", "4", "5", "6", "7", "8"};
  const auto i = static_cast<std::size_t>(m);
  return i < std::size(kNames) ? kNames[i] : "-1";
}

}  // namespace

RunRecorder::RunRecorder(const Scenario& scenario, std::ostream* csv)
    : scenario_(scenario), csv_(csv) {
  const double g = scenario.world.gravity_on_fingers ? scenario.world.gravity : 0.0;
  for (const FingerSpec& f : scenario.fingers) info_.push_back({f.id, f.mass * g});
  if (csv_ == nullptr) return;
  *csv_ << "t,step,x,y,theta,vx,vy,omega,ref_x,ref_y,ref_theta,ref_vx,ref_vy,ref_omega,fx,fy,mz,"
           "sum_fx,sum_fy,contact_fx,contact_fy,contact_mz,force_err,contact_force_err,contacts,"
           "supported,t_world,t_planner,t_coordinator,t_finger";
  ForEachCounter(RunCounters{}, [&](const char* name, std::uint64_t) { *csv_ << ',' << name; });
  for (const FingerInfo& f : info_) {
    const std::string p = "f" + std::to_string(f.id) + "_";
    *csv_ << ',' << p << "mode," << p << "x," << p << "y," << p << "contact," << p << "bx," << p
          << "by," << p << "cx," << p << "cy," << p << "limit";
  }
  *csv_ << '\n';
}

RunRecorder::FingerInfo* RunRecorder::Info(std::uint32_t id) {
  for (FingerInfo& f : info_) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

void RunRecorder::Record(const StepSample& s) {
  const msg::ObjectState& o = *s.object;
  const msg::ObjectReference& r = *s.reference;
  const msg::WrenchCommand& w = *s.wrench;
  const WorldReport& world = *s.world;
  const double t = static_cast<double>(o.step) * scenario_.time_step;

  // Force sums over the fingers the coordinator put in contact mode.
  double sum_x = 0.0, sum_y = 0.0, c_x = 0.0, c_y = 0.0, c_m = 0.0;
  int in_contact_mode = 0, touching = 0;
  for (const WorldFingerReport& f : world.fingers) {
    touching += f.in_contact ? 1 : 0;
    const msg::FingerCommand* cmd = FindId(s.commands, f.id);
    const msg::FingerState* st = FindId(s.fingers, f.id);
    if (f.in_contact && st != nullptr) {
      c_x += f.contact_force[0];
      c_y += f.contact_force[1];
      c_m += (st->position[0] - o.x) * f.contact_force[1] -
             (st->position[1] - o.y) * f.contact_force[0];
    }
    if (cmd == nullptr || cmd->mode != msg::FingerMode::kContact) continue;
    ++in_contact_mode;
    const FingerInfo* info = Info(f.id);
    sum_x += f.actuator_force[0];
    sum_y += f.actuator_force[1] - (info != nullptr ? info->weight : 0.0);
  }
  const double force_err = std::hypot(w.fx - sum_x, w.fy - sum_y);
  const double contact_err = std::hypot(w.fx - c_x, w.fy - c_y);
  const bool held = !world.object_supported && in_contact_mode >= 2;
  if (held) {
    force_err_.push_back(force_err);
    contact_err_.push_back(contact_err);
  }
  if (touching > 0 && first_contact_ < 0.0) first_contact_ = t;
  if (grasp_ < 0.0 && !world.object_supported && touching >= 2) grasp_ = t;

  counters_ = world.counters;  // contact breaks and regrasps after the grasp among them

  // Tracking after settling; drop detection after the grasp.
  const double err[3] = {r.x - o.x, r.y - o.y, WrapAngle(r.theta - o.theta)};
  if (grasp_ >= 0.0 && std::hypot(err[0], err[1]) > scenario_.measures.drop_distance) {
    dropped_ = true;
  }
  if (t >= scenario_.measures.settle_time) {
    for (int i = 0; i < 3; ++i) track_[i].push_back(std::abs(err[i]));
    centre_dev_ = std::max(centre_dev_, std::hypot(err[0], err[1]));
    if (settle_t_ < 0.0) {
      settle_t_ = t;
      settle_theta_ = o.theta;
      settle_ref_theta_ = r.theta;
    }
    last_t_ = t;
    last_theta_ = o.theta;
    last_ref_theta_ = r.theta;
  }
  const bool paused = s.feasibility != nullptr && s.feasibility->pause;
  if (paused) {
    ++paused_steps_;
    if (!paused_) ++pauses_;
  }
  paused_ = paused;
  t_world_.push_back(s.times.world);
  if (s.times.levels_measured) {
    t_planner_.push_back(s.times.planner);
    t_coordinator_.push_back(s.times.coordinator);
    t_finger_.push_back(s.times.finger);
    t_loop_.push_back(s.times.world + s.times.planner + s.times.coordinator + s.times.finger);
  }

  if (csv_ == nullptr) return;
  char buf[768];
  std::snprintf(
      buf, sizeof(buf),
      // The object's state with every bit (round-trip precision), so that runs can be
      // compared exactly; the rest to 7 digits.
      "%.4f,%llu,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,"
      "%.7g,%.7g,%.7g,%.7g,%.7g,%.7g,%.5g,%.5g,%d,%d,%.4g,%.4g,%.4g,%.4g",
      t, static_cast<unsigned long long>(o.step), o.x, o.y, o.theta, o.vx, o.vy, o.omega, r.x, r.y,
      r.theta, r.vx, r.vy, r.omega, w.fx, w.fy, w.mz, sum_x, sum_y, c_x, c_y, c_m, force_err,
      contact_err, touching, world.object_supported ? 1 : 0, s.times.world, s.times.planner,
      s.times.coordinator, s.times.finger);
  *csv_ << buf;
  ForEachCounter(counters_, [&](const char*, std::uint64_t v) { *csv_ << ',' << v; });
  for (const FingerInfo& f : info_) {
    const msg::FingerState* st = FindId(s.fingers, f.id);
    const msg::FingerCommand* cmd = FindId(s.commands, f.id);
    const WorldFingerReport* wr = nullptr;
    for (const WorldFingerReport& c : world.fingers) {
      if (c.id == f.id) wr = &c;
    }
    if (st == nullptr || wr == nullptr) {
      *csv_ << ",nan,nan,nan,nan,nan,nan,nan,nan,nan";
      continue;
    }
    std::snprintf(buf, sizeof(buf), ",%s,%.7g,%.7g,%d,%.6g,%.6g,%.6g,%.6g,%d",
                  cmd != nullptr ? ModeName(cmd->mode) : "0", st->position[0], st->position[1],
                  wr->in_contact ? 1 : 0, wr->actuator_force[0], wr->actuator_force[1],
                  wr->contact_force[0], wr->contact_force[1], wr->at_limit ? 1 : 0);
    *csv_ << buf;
  }
  *csv_ << '\n';
}

RunSummary RunRecorder::Summarize(std::uint64_t rejected) const {
  RunSummary s;
  s.name = scenario_.name;
  s.duration = scenario_.duration;
  s.force_sum_error = MakeStats(force_err_);
  s.contact_force_error = MakeStats(contact_err_);
  for (int i = 0; i < 3; ++i) s.tracking_error[i] = MakeStats(track_[i]);
  s.counters = counters_;
  s.contact_breaks = static_cast<int>(counters_.contact_breaks);
  s.regrasps = static_cast<int>(counters_.regrasps);
  s.first_contact_time = first_contact_;
  s.grasp_time = grasp_;
  s.dropped = dropped_ || grasp_ < 0.0;
  if (settle_t_ >= 0.0 && last_t_ > settle_t_) {
    s.mean_angular_velocity = (last_theta_ - settle_theta_) / (last_t_ - settle_t_);
    s.mean_reference_angular_velocity =
        (last_ref_theta_ - settle_ref_theta_) / (last_t_ - settle_t_);
    s.turns = (last_theta_ - settle_theta_) / (2.0 * std::numbers::pi);
  }
  s.centre_deviation = centre_dev_;
  s.time_world = MakeStats(t_world_);
  s.time_planner = MakeStats(t_planner_);
  s.time_coordinator = MakeStats(t_coordinator_);
  s.time_finger = MakeStats(t_finger_);
  s.time_loop = MakeStats(t_loop_);
  s.rejected = rejected;
  s.reference_pauses = pauses_;
  s.paused_time = static_cast<double>(paused_steps_) * scenario_.time_step;
  return s;
}

std::string FormatSummary(const RunSummary& s) {
  std::ostringstream os;
  os.precision(4);
  os << "scenario " << s.name << " (" << s.duration << " s)\n"
     << "  force-sum error while in contact [mN]: median " << 1e3 * s.force_sum_error.median
     << ", p99 " << 1e3 * s.force_sum_error.p99 << ", max " << 1e3 * s.force_sum_error.max << " ("
     << s.force_sum_error.count << " steps)\n"
     << "  world contact-force sum error [mN]: median " << 1e3 * s.contact_force_error.median
     << ", p99 " << 1e3 * s.contact_force_error.p99 << "\n";
  const char* axis[3] = {"x [mm]", "y [mm]", "theta [mrad]"};
  for (int i = 0; i < 3; ++i) {
    os << "  tracking error " << axis[i] << ": rms " << 1e3 * s.tracking_error[i].rms << ", p99 "
       << 1e3 * s.tracking_error[i].p99 << ", max " << 1e3 * s.tracking_error[i].max << "\n";
  }
  os << "  first contact " << s.first_contact_time << " s, grasp " << s.grasp_time << " s, breaks "
     << s.contact_breaks << ", regrasps " << s.regrasps << ", dropped "
     << (s.dropped ? "YES" : "no") << "\n"
     << "  counters:";
  ForEachCounter(s.counters,
                 [&](const char* name, std::uint64_t v) { os << ' ' << name << ' ' << v; });
  os << "\n"
     << "  mean angular velocity " << s.mean_angular_velocity << " rad/s (reference "
     << s.mean_reference_angular_velocity << "), turns " << s.turns << ", centre deviation "
     << 1e3 * s.centre_deviation << " mm\n";
  // Compute times measured in this process; the others (the nodes of a distributed run) are in
  // each node's own report, named once.
  std::string elsewhere;
  auto t = [&](const char* name, const Stats& st) {
    if (st.count == 0) {
      elsewhere += std::string(elsewhere.empty() ? "" : ", ") + name;
      return;
    }
    os << "  " << name << " [us]: median " << 1e6 * st.median << ", p99 " << 1e6 * st.p99 << "\n";
  };
  t("world step", s.time_world);
  t("planner", s.time_planner);
  t("coordinator", s.time_coordinator);
  t("fingers", s.time_finger);
  t("loop", s.time_loop);
  if (!elsewhere.empty())
    os << "  compute times of " << elsewhere << ": in each node's own report\n";
  os << "  reference pauses " << s.reference_pauses << " (" << s.paused_time << " s paused)\n";
  os << "  rejected inputs " << s.rejected << "\n";
  return os.str();
}

std::string SummaryJson(const RunSummary& s) {
  core::JsonWriter j;  // escapes the name; a non-finite measure is written as null
  auto stats = [&](const char* name, const Stats& st) {
    j.Key(name)
        .BeginObject()
        .Field("median", st.median)
        .Field("p99", st.p99)
        .Field("max", st.max)
        .Field("rms", st.rms)
        .Field("count", st.count)
        .EndObject();
  };
  j.BeginObject().Field("name", s.name).Field("duration", s.duration);
  stats("force_sum_error", s.force_sum_error);
  stats("contact_force_error", s.contact_force_error);
  stats("tracking_error_x", s.tracking_error[0]);
  stats("tracking_error_y", s.tracking_error[1]);
  stats("tracking_error_theta", s.tracking_error[2]);
  stats("time_world", s.time_world);
  stats("time_planner", s.time_planner);
  stats("time_coordinator", s.time_coordinator);
  stats("time_finger", s.time_finger);
  stats("time_loop", s.time_loop);
  j.Field("contact_breaks", s.contact_breaks)
      .Field("regrasps", s.regrasps)
      .Field("first_contact_time", s.first_contact_time)
      .Field("grasp_time", s.grasp_time)
      .Field("dropped", s.dropped)
      .Field("mean_angular_velocity", s.mean_angular_velocity)
      .Field("mean_reference_angular_velocity", s.mean_reference_angular_velocity)
      .Field("turns", s.turns)
      .Field("centre_deviation", s.centre_deviation)
      .Field("rejected", s.rejected)
      .Field("reference_pauses", s.reference_pauses)
      .Field("paused_time", s.paused_time)
      .Key("counters")
      .BeginObject();
  ForEachCounter(s.counters, [&](const char* name, std::uint64_t v) { j.Field(name, v); });
  j.EndObject().EndObject();
  return j.str();
}

}  // namespace palm::hand
