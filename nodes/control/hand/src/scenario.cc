#include "palm/hand/scenario.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Geometry>
#include <cmath>
#include <iomanip>
#include <iterator>
#include <limits>
#include <numbers>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include "palm/common/config_file.h"
#include "palm/common/yaml_map.h"

namespace palm::hand {
namespace {

constexpr double kPi = std::numbers::pi;

[[noreturn]] void Fail(const std::string& where, const std::string& reason) {
  throw std::invalid_argument(where + ": " + reason);
}

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kMaxFingerCount = sim::kMaxFingers;

// The physical range of every numeric key of a scenario, in one place: a hand of fingers a few
// centimetres long, an object of grams to kilograms, runs of seconds to a day, gains of a
// controller that stays stable at 0.1-10 ms steps, with an order of magnitude to spare. A key of
// fingers[i] is written fingers[].key. `infinite` also takes .inf (a documented meaning).
constexpr ConfigRange kRanges[] = {
    // key                                   min      max     open   unit          infinite
    {"duration", 0.0, 86400, true, "s"},
    {"time_step", 1e-4, 0.1, false, "s"},
    {"seed", 0, 1 << 30, false, ""},
    {"world.gravity", 0.0, 100.0, false, "m/s^2"},
    {"world.contact_tolerance", 0.0, 0.01, false, "m"},
    {"world.stabilization", 0.0, 1.0, false, ""},
    {"world.finger_restitution", 0.0, 1.0, false, ""},
    {"world.initial_pose", -10.0, 10.0, false, "m, m, rad"},
    {"world.object.mass", 1e-4, 100.0, false, "kg"},
    {"world.object.inertia", 1e-9, 10.0, false, "kg m^2"},
    {"world.object.shape.radius", 0.0, 1.0, true, "m"},
    {"world.object.shape.semi_axis_x", 0.0, 1.0, true, "m"},
    {"world.object.shape.semi_axis_y", 0.0, 1.0, true, "m"},
    {"world.object.shape.half_width", 0.0, 1.0, true, "m"},
    {"world.object.shape.half_height", 0.0, 1.0, true, "m"},
    {"world.object.shape.corner_radius", 0.0, 1.0, false, "m"},
    {"world.support.until_contacts", 0, kMaxFingerCount, false, "fingers"},
    {"world.support.max_time", 0.0, 3600, false, "s"},
    {"hand.count", 1, kMaxFingerCount, false, "fingers"},
    {"hand.first_angle", -10.0, 10.0, false, "rad"},
    {"hand.standoff", -0.1, 0.1, false, "m"},
    {"hand.start_offset", 0.0, 0.1, false, "m"},
    {"hand.start_clearance", 0.0, 0.1, false, "m"},
    {"hand.finger.linkage.l1", 0.0, 1.0, true, "m"},
    {"hand.finger.linkage.l2", 0.0, 1.0, true, "m"},
    {"hand.finger.linkage.l3", 0.0, 1.0, true, "m"},
    {"hand.finger.linkage.l4", 0.0, 1.0, true, "m"},
    {"hand.finger.linkage.extension", 0.0, 1.0, false, "m"},
    {"hand.finger.linkage.ground_length", 0.0, 1.0, false, "m"},
    {"hand.finger.linkage.assembly_branch", -1, 1, false, "(+1 or -1)"},
    {"hand.finger.linkage.q1_min", -10.0, 10.0, false, "rad"},
    {"hand.finger.linkage.q1_max", -10.0, 10.0, false, "rad"},
    {"hand.finger.linkage.q4_min", -10.0, 10.0, false, "rad"},
    {"hand.finger.linkage.q4_max", -10.0, 10.0, false, "rad"},
    {"hand.finger.linkage.tau1_max", 0.0, 100.0, true, "N m"},
    {"hand.finger.linkage.tau4_max", 0.0, 100.0, true, "N m"},
    {"hand.finger.mass", 1e-4, 10.0, false, "kg"},
    {"hand.finger.radius", 0.0, 0.1, true, "m"},
    {"hand.finger.friction", 0.0, 10.0, false, "(Coulomb; .inf: sticky)", true},
    {"hand.finger.max_force", 0.0, 1000.0, true, "N"},
    {"hand.finger.control.pd.kp", 0.0, 1e4, false, "N m/rad"},
    {"hand.finger.control.pd.kd", 0.0, 1e3, false, "N m s/rad"},
    {"planner.pd.kp", 0.0, 1e6, false, "N/m, N/m, N m/rad"},
    {"planner.pd.kd", 0.0, 1e5, false, "N s/m, N s/m, N m s/rad"},
    {"planner.ilqg.horizon", 1, 200, false, "steps"},
    {"planner.ilqg.max_iterations", 1, 1000, false, ""},
    {"planner.ilqg.weights.pose", 0.0, 1e9, false, ""},
    {"planner.ilqg.weights.velocity", 0.0, 1e9, false, ""},
    {"planner.ilqg.weights.control", 0.0, 1e9, false, ""},
    {"planner.ilqg.weights.terminal_factor", 0.0, 1e6, false, ""},
    {"coordinator.free_damping", 0.0, 1e4, false, "N s/m"},
    {"coordinator.break_hold_steps", 0, 100000, false, "steps"},
    {"coordinator.edge_margin", -1.0, 0.1, false, "m (< 0: off)"},
    {"coordinator.min_holding_contacts", 0, kMaxFingerCount, false, "fingers"},
    {"coordinator.break_lift", 0.0, 0.1, false, "m"},
    {"coordinator.lift_off_force", 0.0, 1000.0, false, "N"},
    {"coordinator.settle_steps", 0, 1000000, false, "steps"},
    {"coordinator.estimated_contact_steps", 0, 1000000, false, "steps"},
    {"coordinator.travel_limit", -1.0, 1.0, false, "m (< 0: off)"},
    {"coordinator.clearance", 0.0, 0.1, false, "m"},
    {"coordinator.reach_margin", 0.0, 0.1, false, "m"},
    {"coordinator.break_lead_time", 0.0, 10.0, false, "s"},
    {"coordinator.regrasp_time", 1e-3, 10.0, false, "s"},
    {"coordinator.prediction_horizon", 1e-3, 100.0, false, "s"},
    {"coordinator.closure_margin", 0.0, 0.99, false, ""},
    {"coordinator.slow_time", 0.0, 100.0, false, "s"},
    {"coordinator.slow_distance", 1e-4, 0.5, false, "m"},
    {"coordinator.pause_fraction", 0.0, 0.99, false, ""},
    {"coordinator.qp.regularization", 0.0, 1e3, false, ""},
    {"coordinator.qp.wrench_weights", 0.0, 1e9, false, ""},
    {"coordinator.qp.min_normal_force", 0.0, 1000.0, false, "N"},
    {"coordinator.qp.friction_coefficient", 0.0, 10.0, false, ""},
    {"coordinator.qp.max_evaluations", 1, 100000, false, ""},
    {"coordinator.qp.max_iterations", 1, 100000, false, ""},
    {"coordinator.field.k_e", 0.0, 1e6, false, ""},
    {"coordinator.field.length_scale", 0.0, 10.0, true, "m"},
    {"coordinator.field.k_s", 0.0, 1e6, false, ""},
    {"coordinator.field.a", 0.0, 1e6, false, ""},
    {"coordinator.field.k_k", 0.0, 1e6, false, ""},
    {"coordinator.field.break_weight", 0.0, 1e6, true, ""},
    {"coordinator.contact_point.lookahead_time", 0.0, 10.0, false, "s"},
    {"coordinator.contact_point.blend", 0.0, 1.0, false, ""},
    {"reference.pose", -10.0, 10.0, false, "m, m, rad"},
    {"reference.start_time", 0.0, 86400, false, "s"},
    {"reference.ramp_time", 0.0, 3600, false, "s"},
    {"reference.pause_ramp_time", 0.0, 100.0, false, "s"},
    {"reference.amplitude", -10.0, 10.0, false, "m, m, rad"},
    {"reference.frequency", 0.0, 100.0, false, "Hz"},
    {"reference.phase", -100.0, 100.0, false, "rad"},
    {"reference.radius", 0.0, 1.0, false, "m"},
    {"reference.circle_frequency", -100.0, 100.0, false, "Hz"},
    {"reference.angular_velocity", -100.0, 100.0, false, "rad/s"},
    {"measures.settle_time", 0.0, 86400, false, "s"},
    {"measures.drop_distance", 0.0, 10.0, true, "m"},
    {"fingers[].id", 0, kMaxFingerCount - 1, false, ""},
    {"fingers[].angle", -10.0, 10.0, false, "rad"},
    {"fingers[].join_time", 0.0, 86400, false, "s"},
    {"fingers[].leave_time", 0.0, 86400, true, "s (.inf: never)", true},
};

// "fingers[3].angle" -> "fingers[].angle"
std::string TableKey(const std::string& path) {
  std::string out;
  bool in_index = false;
  for (char c : path) {
    if (c == '[') {
      in_index = true;
      out += "[]";
    } else if (c == ']') {
      in_index = false;
    } else if (!in_index) {
      out += c;
    }
  }
  return out;
}

const ConfigRange& RangeOf(const std::string& path) {
  const std::string key = TableKey(path);
  for (const ConfigRange& r : kRanges) {
    if (key == r.key) return r;
  }
  throw std::logic_error("scenario key " + key + " has no range in kRanges");
}

bool InRange(const ConfigRange& r, double v) {
  if (std::isinf(v)) return r.infinite && v > 0;
  return (r.open_min ? v > r.min : v >= r.min) && v <= r.max;
}

std::string Format(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string Describe(const ConfigRange& r) {
  std::string d = "must be in " + std::string(r.open_min ? "(" : "[") + Format(r.min) + ", " +
                  Format(r.max) + "]";
  if (*r.unit != '\0') d += std::string(" ") + r.unit;
  return d;
}

// A YAML mapping of a scenario (core::YamlMap), its numbers checked against their ranges (kRanges).
class Section : public core::YamlMap {
 public:
  using core::YamlMap::YamlMap;

  Section Child(const std::string& key) { return Section(Take(key), Path(key), source()); }
  YAML::Node Raw(const std::string& key) { return Take(key); }

  /// A number within the key's range (kRanges).
  void Number(const std::string& key, double* out) {
    YAML::Node n;
    if (!Find(key, &n)) return;
    const ConfigRange& r = RangeOf(Path(key));
    const double v = As<double>(key, n, "must be a number (" + Describe(r) + ")");
    if (std::isnan(v)) Fail(key, "must not be NaN (" + Describe(r) + ")");
    if (!InRange(r, v)) Fail(key, "out of range: " + Format(v) + " (" + Describe(r) + ")");
    *out = v;
  }

  /// An integer within the key's range (kRanges).
  void Integer(const std::string& key, int* out) {
    YAML::Node n;
    if (!Find(key, &n)) return;
    const ConfigRange& r = RangeOf(Path(key));
    // Read as a number, then checked whole: 3.5 and 1e300 are refused, not cut.
    const double v = As<double>(key, n, "must be an integer (" + Describe(r) + ")");
    if (!InRange(r, v)) Fail(key, "out of range: " + Format(v) + " (" + Describe(r) + ")");
    if (v != std::floor(v)) Fail(key, "must be an integer, not " + Format(v));
    *out = static_cast<int>(v);
  }
  void Bool(const std::string& key, bool* out) { Get(key, out, "must be true or false"); }
  void Text(const std::string& key, std::string* out) { Get(key, out, "must be a string"); }
  /// N numbers, each within the key's range (kRanges).
  template <int N>
  void Vector(const std::string& key, Eigen::Matrix<double, N, 1>* out) {
    YAML::Node v;
    if (!Find(key, &v)) return;
    const ConfigRange& r = RangeOf(Path(key));
    if (!v.IsSequence() || v.size() != static_cast<std::size_t>(N)) {
      Fail(key, "must be a list of " + std::to_string(N) + " numbers");
    }
    for (int i = 0; i < N; ++i) {
      const double x = As<double>(key, v[static_cast<std::size_t>(i)],
                                  "must be a list of " + std::to_string(N) + " numbers");
      if (std::isnan(x) || !InRange(r, x)) {
        Fail(key, "out of range: entry " + std::to_string(i) + " is " + Format(x) + " (" +
                      Describe(r) + ")");
      }
      (*out)[i] = x;
    }
  }
  /// One of `names`; returns its index, or -1 when the key is absent.
  int Choice(const std::string& key, const std::vector<std::string>& names) {
    std::string value;
    if (!Get(key, &value, "must be a string")) return -1;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == value) return static_cast<int>(i);
    }
    std::string all;
    for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
    Fail(key, "unknown value '" + value + "' (one of: " + all + ")");
  }
};

void ReadShape(Section s, sim::ShapeConfig* shape) {
  switch (s.Choice("kind", {"circle", "ellipse", "rounded_rectangle"})) {
    case 0:
      shape->kind = sim::ShapeConfig::Kind::kCircle;
      break;
    case 1:
      shape->kind = sim::ShapeConfig::Kind::kEllipse;
      break;
    case 2:
      shape->kind = sim::ShapeConfig::Kind::kRoundedRectangle;
      break;
    default:
      break;
  }
  s.Number("radius", &shape->radius);
  s.Number("semi_axis_x", &shape->semi_axis_x);
  s.Number("semi_axis_y", &shape->semi_axis_y);
  s.Number("half_width", &shape->half_width);
  s.Number("half_height", &shape->half_height);
  s.Number("corner_radius", &shape->corner_radius);
  s.Finish();
}

void ReadWorld(Section s, Scenario* sc) {
  sim::WorldConfig& w = sc->world;
  s.Number("gravity", &w.gravity);
  s.Bool("gravity_on_fingers", &w.gravity_on_fingers);
  s.Number("contact_tolerance", &w.contact_tolerance);
  s.Number("stabilization", &w.stabilization);
  s.Number("finger_restitution", &w.finger_restitution);
  s.Bool("reach_stops", &w.reach_stops);
  s.Vector<3>("initial_pose", &w.initial_object_pose);
  Section o = s.Child("object");
  o.Number("mass", &w.object.mass);
  o.Number("inertia", &w.object.inertia);
  ReadShape(o.Child("shape"), &w.object.shape);
  o.Finish();
  Section sup = s.Child("support");
  sup.Integer("until_contacts", &sc->support.until_contacts);
  sup.Number("max_time", &sc->support.max_time);
  sup.Finish();
  s.Finish();
}

void ReadFinger(Section s, FingerSpec* f) {
  Section l = s.Child("linkage");
  sim::LinkageParams& p = f->linkage;
  l.Number("l1", &p.l1);
  l.Number("l2", &p.l2);
  l.Number("l3", &p.l3);
  l.Number("l4", &p.l4);
  l.Number("extension", &p.extension);
  l.Number("ground_length", &p.ground_length);
  l.Integer("assembly_branch", &p.assembly_branch);
  if (p.assembly_branch == 0) Fail(l.Where("assembly_branch"), "must be +1 or -1");
  l.Number("q1_min", &p.q1_min);
  l.Number("q1_max", &p.q1_max);
  l.Number("q4_min", &p.q4_min);
  l.Number("q4_max", &p.q4_max);
  l.Number("tau1_max", &p.tau1_max);
  l.Number("tau4_max", &p.tau4_max);
  l.Finish();
  s.Number("mass", &f->mass);
  s.Number("radius", &f->radius);
  s.Number("friction", &f->friction);
  s.Number("max_force", &f->max_force);
  Section c = s.Child("control");
  c.Bool("bounded_newton", &f->control.use_bounded_newton);
  Section pd = c.Child("pd");
  switch (pd.Choice("mode", {"off", "torque", "impedance"})) {
    case 0:
      f->control.pd.mode = finger::JointPdMode::kOff;
      break;
    case 1:
      f->control.pd.mode = finger::JointPdMode::kTorqueTracking;
      break;
    case 2:
      f->control.pd.mode = finger::JointPdMode::kJointImpedance;
      break;
    default:
      break;
  }
  pd.Vector<2>("kp", &f->control.pd.kp);
  pd.Vector<2>("kd", &f->control.pd.kd);
  pd.Finish();
  c.Finish();
  s.Finish();
}

void ReadPlanner(Section s, Scenario* sc) {
  switch (s.Choice("kind", {"pd", "ilqg"})) {
    case 0:
      sc->planner = Scenario::PlannerChoice::kPd;
      break;
    case 1:
      sc->planner = Scenario::PlannerChoice::kIlqg;
      break;
    default:
      break;
  }
  Section pd = s.Child("pd");
  pd.Vector<3>("kp", &sc->pd.kp);
  pd.Vector<3>("kd", &sc->pd.kd);
  pd.Bool("derivative_from_velocity", &sc->pd.derivative_from_velocity);
  pd.Bool("gravity_feedforward", &sc->pd.gravity_feedforward);
  pd.Bool("acceleration_feedforward", &sc->pd.acceleration_feedforward);
  pd.Finish();
  Section il = s.Child("ilqg");
  il.Integer("horizon", &sc->ilqg.horizon);
  il.Integer("max_iterations", &sc->ilqg.solver.max_iterations);
  il.Bool("warm_start", &sc->ilqg.warm_start);
  Section w = il.Child("weights");
  w.Vector<3>("pose", &sc->ilqg.weights.pose);
  w.Vector<3>("velocity", &sc->ilqg.weights.velocity);
  w.Vector<3>("control", &sc->ilqg.weights.control);
  w.Number("terminal_factor", &sc->ilqg.weights.terminal_factor);
  w.Finish();
  il.Finish();
  s.Finish();
}

void ReadCoordinator(Section s, coordinator::CoordinatorSettings* c) {
  s.Number("free_damping", &c->free_damping);
  s.Integer("break_hold_steps", &c->break_hold_steps);
  s.Number("edge_margin", &c->edge_margin);
  s.Integer("min_holding_contacts", &c->min_holding_contacts);
  s.Number("break_lift", &c->break_lift);
  s.Number("lift_off_force", &c->lift_off_force);
  s.Integer("settle_steps", &c->settle_steps);
  s.Integer("estimated_contact_steps", &c->estimated_contact_steps);
  s.Number("travel_limit", &c->travel_limit);
  s.Number("clearance", &c->clearance);
  s.Number("reach_margin", &c->reach_margin);
  s.Number("break_lead_time", &c->break_lead_time);
  s.Number("regrasp_time", &c->regrasp_time);
  s.Number("prediction_horizon", &c->prediction_horizon);
  s.Number("closure_margin", &c->closure_margin);
  s.Number("slow_time", &c->slow_time);
  s.Number("slow_distance", &c->slow_distance);
  s.Number("pause_fraction", &c->pause_fraction);
  Section qp = s.Child("qp");
  qp.Number("regularization", &c->qp.regularization);
  qp.Vector<3>("wrench_weights", &c->qp.wrench_weights);
  qp.Number("min_normal_force", &c->qp.min_normal_force);
  qp.Number("friction_coefficient", &c->qp.friction_coefficient);
  qp.Integer("max_evaluations", &c->qp.max_evaluations);
  qp.Integer("max_iterations", &c->qp.max_iterations);
  switch (qp.Choice("solver", {"active_set", "slsqp"})) {
    case 0:
      c->qp.solver = coordinator::QpSolver::kActiveSet;
      break;
    case 1:
      c->qp.solver = coordinator::QpSolver::kSlsqp;
      break;
    default:
      break;  // absent: the default
  }
  qp.Finish();
  Section f = s.Child("field");
  f.Number("k_e", &c->field.k_e);
  f.Number("length_scale", &c->field.length_scale);
  f.Number("k_s", &c->field.k_s);
  f.Number("a", &c->field.a);
  f.Number("k_k", &c->field.k_k);
  f.Number("break_weight", &c->field.break_weight);
  f.Finish();
  Section cp = s.Child("contact_point");
  cp.Number("lookahead_time", &c->contact_point.lookahead_time);
  cp.Number("blend", &c->contact_point.blend);
  cp.Finish();
  s.Finish();
}

void ReadReference(Section s, ReferenceSettings* r) {
  switch (s.Choice("kind", {"hold", "sinusoid", "circle", "rotation"})) {
    case 0:
      r->kind = ReferenceSettings::Kind::kHold;
      break;
    case 1:
      r->kind = ReferenceSettings::Kind::kSinusoid;
      break;
    case 2:
      r->kind = ReferenceSettings::Kind::kCircle;
      break;
    case 3:
      r->kind = ReferenceSettings::Kind::kRotation;
      break;
    default:
      break;
  }
  s.Vector<3>("pose", &r->pose);
  s.Number("start_time", &r->start_time);
  s.Number("ramp_time", &r->ramp_time);
  s.Number("pause_ramp_time", &r->pause_ramp_time);
  s.Vector<3>("amplitude", &r->amplitude);
  s.Vector<3>("frequency", &r->frequency);
  s.Vector<3>("phase", &r->phase);
  s.Number("radius", &r->radius);
  s.Number("circle_frequency", &r->circle_frequency);
  s.Number("angular_velocity", &r->angular_velocity);
  s.Finish();
}

void ReadOverrides(const YAML::Node& list, const Section& parent, Scenario* sc) {
  if (!list || list.IsNull()) return;
  if (!list.IsSequence()) Fail(parent.Where("fingers"), "must be a list");
  std::set<std::uint32_t> seen;
  for (std::size_t i = 0; i < list.size(); ++i) {
    Section s(list[i], "fingers[" + std::to_string(i) + "]", parent.source());
    if (!s.Has("id")) Fail(s.Where("id"), "required");
    int id = 0;
    s.Integer("id", &id);
    if (id >= sc->layout.count) {
      Fail(s.Where("id"), "unknown finger id " + std::to_string(id) + " (the hand has fingers 0.." +
                              std::to_string(sc->layout.count - 1) + ")");
    }
    if (!seen.insert(static_cast<std::uint32_t>(id)).second) {
      Fail(s.Where("id"), "duplicate finger id " + std::to_string(id));
    }
    FingerOverride o;
    o.id = static_cast<std::uint32_t>(id);
    s.Number("angle", &o.angle);
    s.Number("join_time", &o.join_time);
    s.Number("leave_time", &o.leave_time);
    if (!(o.leave_time > o.join_time)) Fail(s.Where("leave_time"), "must be after join_time");
    s.Finish();
    sc->overrides.push_back(o);
  }
}

double Smoothstep(double u) {
  return u * u * (3.0 - 2.0 * u);
}

}  // namespace

std::vector<ConfigRange> ConfigRanges() {
  return {std::begin(kRanges), std::end(kRanges)};
}

const FingerSpec* Scenario::Finger(std::uint32_t id) const {
  for (const FingerSpec& f : fingers) {
    if (f.id == id) return &f;
  }
  return nullptr;
}

void Scenario::Validate() const {
  auto fail = [](const std::string& what) { throw std::invalid_argument("Scenario: " + what); };
  if (!(duration > 0.0 && std::isfinite(duration))) fail("duration must be finite and > 0");
  if (!(time_step > 0.0 && std::isfinite(time_step))) fail("time_step must be finite and > 0");
  world.Validate();
  if (layout.count < 1 || layout.count > sim::kMaxFingers) {
    fail("hand.count must be in 1.." + std::to_string(sim::kMaxFingers));
  }
  if (fingers.empty()) fail("no fingers (ResolveFingers not called?)");
  for (const FingerSpec& f : fingers) {
    sim::FingerConfig fc;
    fc.linkage = f.linkage;
    fc.mass = f.mass;
    fc.radius = f.radius;
    fc.friction = f.friction;
    fc.Validate();
    f.control.Validate();
    if (!(f.max_force > 0.0)) fail("finger max_force must be > 0");
  }
  const planner::ObjectParams params{world.object.mass, world.object.inertia, world.gravity,
                                     time_step};
  params.Validate();
  pd.Validate();
  ilqg.Validate();
  coordinator.Validate();
}

void ResolveFingers(Scenario* sc) {
  if (sc->layout.count < 1 || sc->layout.count > sim::kMaxFingers) {
    throw std::invalid_argument("Scenario: hand.count must be in 1.." +
                                std::to_string(sim::kMaxFingers));
  }
  const sim::ObjectShape shape = sim::ObjectShape::FromConfig(sc->world.object.shape);
  const Eigen::Vector3d pose = sc->world.initial_object_pose;
  std::mt19937_64 rng(sc->seed);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  sc->fingers.clear();
  for (int i = 0; i < sc->layout.count; ++i) {
    FingerSpec f = sc->finger_defaults;
    f.id = static_cast<std::uint32_t>(i);
    double angle = sc->layout.first_angle + 2.0 * kPi * i / sc->layout.count;
    for (const FingerOverride& o : sc->overrides) {
      if (o.id != f.id) continue;
      if (!std::isnan(o.angle)) angle = o.angle;
      f.join_time = o.join_time;
      f.leave_time = o.leave_time;
    }
    const double body_angle = angle - pose.z();
    const double r = shape.Radius(body_angle) + f.radius + sc->layout.standoff;
    const Eigen::Vector2d centre =
        pose.head<2>() + r * Eigen::Vector2d(std::cos(angle), std::sin(angle));
    sim::FingerConfig fc;
    fc.linkage = f.linkage;
    const sim::FingerConfig placed = sim::PlaceFingerBase(fc, centre, angle + kPi);
    f.base_position = placed.base_position;
    f.base_angle = placed.base_angle;
    // Initial endpoint: random within start_offset of the workspace centre, inside the
    // workspace and clear of the object by start_clearance (rejection sampling, seeded).
    const sim::Linkage linkage(f.linkage);
    const Eigen::Rotation2Dd rot(f.base_angle);
    Eigen::Vector2d start = centre;
    for (int attempt = 0; attempt < 1000; ++attempt) {
      const Eigen::Vector2d p =
          centre + sc->layout.start_offset * Eigen::Vector2d(unit(rng), unit(rng));
      const Eigen::Vector2d local = rot.inverse() * (p - f.base_position);
      const Eigen::Vector2d body = Eigen::Rotation2Dd(-pose.z()) * (p - pose.head<2>());
      const double gap = shape.ClosestPoint(body).signed_distance;
      const bool clear = gap >= f.radius + sc->layout.start_clearance && !shape.Contains(body);
      if (clear && linkage.WorkspaceDistance(local) > 0.002) {
        start = p;
        break;
      }
    }
    f.initial_position = start;
    sc->fingers.push_back(f);
  }
}

void ResizeHand(Scenario* sc, int n) {
  if (n < 1 || n > sim::kMaxFingers) {
    throw std::invalid_argument("--fingers must be in 1.." + std::to_string(sim::kMaxFingers));
  }
  sc->layout.count = n;
  std::erase_if(sc->overrides,
                [n](const FingerOverride& o) { return o.id >= static_cast<std::uint32_t>(n); });
  ResolveFingers(sc);
}

Scenario ParseScenario(const std::string& text, const std::string& source) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    Fail(source, std::string("malformed YAML: ") + e.what());
  }
  if (!root.IsMap()) Fail(source, "(top level): must be a mapping");
  Scenario sc;
  Section top(root, "", source);
  top.Text("name", &sc.name);
  if (!top.Has("duration")) Fail(top.Where("duration"), "required");
  top.Number("duration", &sc.duration);
  top.Number("time_step", &sc.time_step);
  int seed = 1;
  top.Integer("seed", &seed);
  sc.seed = static_cast<std::uint64_t>(seed);
  ReadWorld(top.Child("world"), &sc);
  sc.world.time_step = sc.time_step;
  sc.coordinator.time_step = sc.time_step;
  Section hand = top.Child("hand");
  hand.Integer("count", &sc.layout.count);
  hand.Number("first_angle", &sc.layout.first_angle);
  hand.Number("standoff", &sc.layout.standoff);
  hand.Number("start_offset", &sc.layout.start_offset);
  hand.Number("start_clearance", &sc.layout.start_clearance);
  ReadFinger(hand.Child("finger"), &sc.finger_defaults);
  hand.Finish();
  ReadOverrides(top.Raw("fingers"), top, &sc);
  ReadPlanner(top.Child("planner"), &sc);
  ReadCoordinator(top.Child("coordinator"), &sc.coordinator);
  ReadReference(top.Child("reference"), &sc.reference);
  Section m = top.Child("measures");
  m.Number("settle_time", &sc.measures.settle_time);
  m.Number("drop_distance", &sc.measures.drop_distance);
  m.Finish();
  top.Finish();
  sc.finger_defaults.control.pd.dt = sc.time_step;
  try {
    ResolveFingers(&sc);
    sc.Validate();
    CheckCanCarry(sc);
  } catch (const std::invalid_argument& e) {
    Fail(source, e.what());
  }
  return sc;
}

void CheckCanCarry(const Scenario& sc) {
  const double weight = sc.world.object.mass * sc.world.gravity;
  if (!(weight > 0.0)) return;
  auto fail = [](const std::string& why) {
    throw std::invalid_argument("Scenario: the hand cannot carry the object: " + why);
  };
  auto n = [](double v) {
    std::ostringstream o;
    o << std::setprecision(4) << v;
    return o.str();
  };
  const std::string w = n(weight) + " N (mass " + n(sc.world.object.mass) + " kg, gravity " +
                        n(sc.world.gravity) + " m/s^2)";
  if (sc.fingers.size() < 2) {
    fail("one finger cannot hold it against its weight of " + w + "; hand.count must be >= 2");
  }
  double total = 0.0, upward = 0.0;
  const Eigen::Vector2d centre = sc.world.initial_object_pose.head<2>();
  for (const FingerSpec& f : sc.fingers) {
    total += f.max_force;
    // The inward normal at the finger's place, and the friction cone's half-angle about it.
    const Eigen::Vector2d d = f.initial_position - centre;
    const double normal = std::atan2(-d.y(), -d.x());
    const double half = std::isinf(f.friction) ? std::numbers::pi / 2 : std::atan(f.friction);
    // The most upward direction within the cone: straight up when the cone holds it.
    const double up = std::numbers::pi / 2;
    const double off = std::remainder(up - normal, 2 * std::numbers::pi);
    const double best =
        std::abs(off) <= half ? 1.0 : std::max(std::sin(normal - half), std::sin(normal + half));
    upward += f.max_force * std::max(0.0, best);
  }
  if (total < weight) {
    fail("its " + std::to_string(sc.fingers.size()) + " fingers' max_force sum to " + n(total) +
         " N, less than its weight of " + w);
  }
  if (upward < weight) {
    fail("at their places in the layout and with their friction, its fingers can push it up by " +
         n(upward) + " N at most, less than its weight of " + w);
  }
}

Scenario LoadScenario(const std::string& path) {
  // A size limit, and no blocking: /dev/zero, a FIFO or a 1 GB file is refused before reading.
  return ParseScenario(core::ReadConfigFile(path), path);
}

ReferenceSample SampleReference(const ReferenceSettings& r, double t) {
  ReferenceSample out;
  out.pose = r.pose;
  const double tau = t - r.start_time;
  if (tau <= 0.0 || r.kind == ReferenceSettings::Kind::kHold) return out;
  // Ramp s(tau) (smoothstep over ramp_time) and its derivatives; S = integral of s.
  double s = 1.0, ds = 0.0, dds = 0.0, integral = tau;
  if (r.ramp_time > 0.0) {
    const double T = r.ramp_time;
    if (tau < T) {
      const double u = tau / T;
      s = Smoothstep(u);
      ds = 6.0 * u * (1.0 - u) / T;
      dds = (6.0 - 12.0 * u) / (T * T);
      integral = T * (u * u * u - 0.5 * u * u * u * u);
    } else {
      integral = 0.5 * T + (tau - T);
    }
  }
  Eigen::Vector3d amplitude = r.amplitude;
  Eigen::Vector3d frequency = r.frequency;
  Eigen::Vector3d phase = r.phase;
  switch (r.kind) {
    case ReferenceSettings::Kind::kHold:
      return out;
    case ReferenceSettings::Kind::kRotation:
      out.pose.z() += r.angular_velocity * integral;
      out.velocity.z() = r.angular_velocity * s;
      out.acceleration.z() = r.angular_velocity * ds;
      return out;
    case ReferenceSettings::Kind::kCircle:
      amplitude = {r.radius, r.radius, 0.0};
      frequency = {r.circle_frequency, r.circle_frequency, 0.0};
      phase = {0.5 * kPi, 0.0, 0.0};
      // A circle about the base pose; the ramp spirals out onto it.
      break;
    case ReferenceSettings::Kind::kSinusoid:
      break;
  }
  for (int i = 0; i < 3; ++i) {
    const double w = 2.0 * kPi * frequency[i];
    const double sn = std::sin(w * tau + phase[i]);
    const double cs = std::cos(w * tau + phase[i]);
    const double a = amplitude[i];
    out.pose[i] += a * s * sn;
    out.velocity[i] = a * (ds * sn + s * w * cs);
    out.acceleration[i] = a * (dds * sn + 2.0 * ds * w * cs - s * w * w * sn);
  }
  return out;
}

}  // namespace palm::hand
