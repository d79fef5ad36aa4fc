#include "palm/coordinator/coordinator.h"

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace palm::coordinator {

void CoordinatorSettings::Validate() const {
  qp.Validate();
  field.Validate();
  contact_point.Validate();
  if (!(free_damping >= 0.0 && std::isfinite(free_damping))) {
    throw std::invalid_argument("CoordinatorSettings: free_damping must be finite and >= 0");
  }
  if (!(gravity >= 0.0 && std::isfinite(gravity))) {
    throw std::invalid_argument("CoordinatorSettings: gravity must be finite and >= 0");
  }
  if (break_hold_steps < 0) {
    throw std::invalid_argument("CoordinatorSettings: break_hold_steps must be >= 0");
  }
  if (!std::isfinite(edge_margin)) {
    throw std::invalid_argument("CoordinatorSettings: edge_margin must be finite");
  }
  if (min_holding_contacts < 0) {
    throw std::invalid_argument("CoordinatorSettings: min_holding_contacts must be >= 0");
  }
  if (!(break_lift >= 0.0 && std::isfinite(break_lift))) {
    throw std::invalid_argument("CoordinatorSettings: break_lift must be finite and >= 0");
  }
  if (!(lift_off_force >= 0.0 && std::isfinite(lift_off_force))) {
    throw std::invalid_argument("CoordinatorSettings: lift_off_force must be finite and >= 0");
  }
  if (settle_steps < 0) {
    throw std::invalid_argument("CoordinatorSettings: settle_steps must be >= 0");
  }
  if (estimated_contact_steps < 0) {
    throw std::invalid_argument("CoordinatorSettings: estimated_contact_steps must be >= 0");
  }
  if (!std::isfinite(travel_limit)) {
    throw std::invalid_argument("CoordinatorSettings: travel_limit must be finite");
  }
  if (!(clearance >= 0.0 && std::isfinite(clearance))) {
    throw std::invalid_argument("CoordinatorSettings: clearance must be finite and >= 0");
  }
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  auto non_negative = [](double v) { return v >= 0.0 && std::isfinite(v); };
  if (!positive(time_step)) {
    throw std::invalid_argument("CoordinatorSettings: time_step must be finite and > 0");
  }
  if (!non_negative(reach_margin)) {
    throw std::invalid_argument("CoordinatorSettings: reach_margin must be finite and >= 0");
  }
  if (!non_negative(break_lead_time)) {
    throw std::invalid_argument("CoordinatorSettings: break_lead_time must be finite and >= 0");
  }
  if (!positive(regrasp_time)) {
    throw std::invalid_argument("CoordinatorSettings: regrasp_time must be finite and > 0");
  }
  if (!positive(prediction_horizon)) {
    throw std::invalid_argument("CoordinatorSettings: prediction_horizon must be finite and > 0");
  }
  if (!(closure_margin >= 0.0 && closure_margin < 1.0)) {
    throw std::invalid_argument("CoordinatorSettings: closure_margin must be in [0, 1)");
  }
  if (!non_negative(slow_time)) {
    throw std::invalid_argument("CoordinatorSettings: slow_time must be finite and >= 0");
  }
  if (!positive(slow_distance)) {
    throw std::invalid_argument("CoordinatorSettings: slow_distance must be finite and > 0");
  }
  if (!(pause_fraction >= 0.0 && pause_fraction < 1.0)) {
    throw std::invalid_argument("CoordinatorSettings: pause_fraction must be in [0, 1)");
  }
}

double TimeToLimit(const Workspace& workspace, const Eigen::Vector2d& point,
                   const Eigen::Vector3d& object_pose, const Eigen::Vector3d& object_velocity,
                   double margin, double horizon, int samples) {
  const Eigen::Vector2d c0 = object_pose.head<2>();
  const Eigen::Vector2d v = object_velocity.head<2>();
  const Eigen::Vector2d r0 = point - c0;
  const double omega = object_velocity.z();
  auto excess = [&](double t) {  // >= 0: within margin of the boundary (or outside)
    const double a = omega * t;
    const double c = std::cos(a), s = std::sin(a);
    const Eigen::Vector2d p =
        c0 + t * v + Eigen::Vector2d(c * r0.x() - s * r0.y(), s * r0.x() + c * r0.y());
    return workspace.SignedDistance(p) + margin;
  };
  if (!(excess(0.0) < 0.0)) return 0.0;
  if (!(horizon > 0.0) || samples < 1) return std::numeric_limits<double>::infinity();
  double lo = 0.0;
  for (int k = 1; k <= samples; ++k) {
    const double hi = horizon * k / samples;
    if (excess(hi) >= 0.0) {
      double a = lo, b = hi;
      while (b - a > 1e-9 * horizon) {
        const double mid = 0.5 * (a + b);
        (excess(mid) >= 0.0 ? b : a) = mid;
      }
      return b;
    }
    lo = hi;
  }
  return std::numeric_limits<double>::infinity();
}

namespace {
const CoordinatorSettings& Validated(const CoordinatorSettings& s) {
  s.Validate();
  return s;
}

bool FingerValid(const FingerInput& f) {
  if (f.workspace == nullptr || !f.position.allFinite() || !f.velocity.allFinite()) return false;
  if (std::isnan(f.max_force) || !(f.max_force > 0.0)) return false;
  if (!(f.mass >= 0.0 && std::isfinite(f.mass))) return false;
  if (f.in_contact) {
    return f.contact_point.allFinite() && f.contact_normal.allFinite() &&
           f.contact_normal.norm() > 1e-9;
  }
  return true;
}
}  // namespace

namespace {
// The closure test's QP: the friction cone and force bounds shrunk by the margin (the minimum
// normal force as it is), no warm start (each test is a different contact set).
ContactForceQpSettings ClosureSettings(const CoordinatorSettings& s) {
  ContactForceQpSettings q = s.qp;
  if (std::isfinite(q.friction_coefficient)) q.friction_coefficient *= 1.0 - s.closure_margin;
  q.warm_start = false;
  return q;
}
}  // namespace

Coordinator::Coordinator(const CoordinatorSettings& settings, const sim::ObjectShape* shape)
    : settings_(Validated(settings)),
      shape_(shape),
      qp_(settings.qp),
      field_(settings.field),
      closure_qp_(ClosureSettings(settings)),
      regrasp_time_(settings.regrasp_time) {}

void Coordinator::Reset() {
  memory_ = {};
  qp_.Reset();
  closure_qp_.Reset();
  regrasp_time_ = settings_.regrasp_time;
  feasibility_ = {};
}

bool Coordinator::Closes(const Eigen::Vector3d& wrench, int m,
                         const std::array<bool, kMaxFingers>& removed) {
  int k = 0;
  for (int s = 0; s < m; ++s) {
    if (removed[s] || !holds_[s]) continue;
    closure_contacts_[k] = contacts_[s];
    closure_contacts_[k].max_force = contacts_[s].max_force * (1.0 - settings_.closure_margin);
    ++k;
  }
  if (k == 0) return wrench.norm() <= settings_.qp.residual_tolerance;
  closure_qp_.Reset();
  const QpResult r =
      closure_qp_.Solve(wrench, std::span<const ContactInput>(closure_contacts_.data(), k),
                        std::span<Eigen::Vector2d>(closure_forces_.data(), k));
  ++diagnostics_.closure_solves;
  return r.status == QpStatus::kOk;
}

Coordinator::FingerMemory* Coordinator::Memory(int id) {
  for (FingerMemory& m : next_memory_) {
    if (m.used && m.id == id) return &m;
  }
  for (FingerMemory& m : next_memory_) {
    if (!m.used) {
      m = {};
      for (const FingerMemory& old : memory_) {
        if (old.used && old.id == id) m = old;
      }
      m.id = id;
      m.used = true;
      return &m;
    }
  }
  return nullptr;  // unreachable: at most max_fingers fingers per step
}

CoordinatorStatus Coordinator::Step(const CoordinatorInput& input,
                                    std::span<FingerCommand> commands) {
  const auto start = std::chrono::steady_clock::now();
  diagnostics_ = {};
  auto finish = [&](CoordinatorStatus status) {
    diagnostics_.step_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return status;
  };
  const std::size_t n = input.fingers.size();
  if (n > static_cast<std::size_t>(settings_.qp.max_fingers) || commands.size() < n ||
      !input.wrench.allFinite() || !input.object_pose.allFinite() ||
      !input.object_velocity.allFinite()) {
    for (std::size_t i = 0; i < std::min(n, commands.size()); ++i) {
      commands[i] = {};
      commands[i].id = input.fingers[i].id;
    }
    diagnostics_.invalid_fingers = static_cast<int>(std::min(n, commands.size()));
    return finish(CoordinatorStatus::kInvalidInput);
  }

  next_memory_ = {};
  const Eigen::Vector2d x_o = input.object_pose.head<2>();
  const Eigen::Rotation2Dd rot(input.object_pose.z());

  // Field, contact target and normal for every finger.
  for (std::size_t i = 0; i < n; ++i) {
    const FingerInput& f = input.fingers[i];
    FingerCommand& cmd = commands[i];
    cmd = {};
    cmd.id = f.id;
    candidate_[i] = false;
    if (!FingerValid(f)) {
      ++diagnostics_.invalid_fingers;
      continue;
    }
    FingerMemory* mem = Memory(f.id);
    Eigen::Vector2d attractor = x_o;
    Eigen::Vector2d normal;
    gap_[i] = std::numeric_limits<double>::infinity();
    target_[i] = f.contact_point;
    if (f.in_contact) {
      normal = f.contact_normal.normalized();
      gap_[i] = 0.0;
    } else if (shape_ != nullptr) {
      const auto cp = shape_->ClosestPoint(rot.inverse() * (f.position - x_o));
      normal = rot * cp.normal;
      gap_[i] = cp.signed_distance;
    } else {
      const Eigen::Vector2d radial = f.position - x_o;
      normal =
          radial.norm() > 1e-12 ? Eigen::Vector2d(radial.normalized()) : Eigen::Vector2d::UnitX();
    }
    lift_target_[i] = f.workspace->centre();
    if (shape_ != nullptr) {
      const ContactTarget target =
          ChooseContactPoint(*shape_, input.object_pose, input.object_velocity,
                             f.workspace->centre(), settings_.contact_point);
      cmd.target_theta = target.theta;
      attractor = x_o + settings_.contact_point.blend * (target.point - x_o);
      lift_target_[i] = target.point + settings_.break_lift * target.normal;
      target_[i] = target.point;
    }
    normals_[i] = normal;
    const FieldOutput field = field_.Evaluate({f.position, attractor, x_o, normal}, *f.workspace);
    cmd.field_force = field.force;
    if (field.region == FieldRegion::kOutside) {
      cmd.mode = FingerMode::kReturnToWorkspace;
    } else if (mem != nullptr && mem->break_hold > 0) {
      cmd.mode = FingerMode::kBreak;
    } else {
      cmd.mode = FingerMode::kApproach;
    }
    candidate_[i] = f.in_contact && (mem == nullptr || mem->break_hold == 0);
  }

  // QP over the contact candidates, then the breaks (each allowed only if the others keep the
  // grasp closed), then the QP again over the contacts left.
  auto solve = [&] {  // the QP over the candidates; returns their number
    int count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!candidate_[i]) continue;
      const FingerInput& f = input.fingers[i];
      contacts_[count].id = f.id;
      contacts_[count].offset = f.contact_point - x_o;
      contacts_[count].normal = normals_[i];
      contacts_[count].max_force = f.max_force;
      contact_index_[count] = static_cast<int>(i);
      ++count;
    }
    diagnostics_.qp =
        qp_.Solve(input.wrench, std::span<const ContactInput>(contacts_.data(), count),
                  std::span<Eigen::Vector2d>(forces_.data(), count));
    ++diagnostics_.qp_solves;
    return count;
  };
  int m = solve();

  // Per contact: the break limits (edge, travel), its distance and time to its reach, whether it
  // holds (an estimated contact once it has lasted) and whether it has settled.
  int holding = 0;
  for (int s = 0; s < m; ++s) {
    const int i = contact_index_[s];
    const FingerInput& f = input.fingers[i];
    const FingerMemory* mem = Memory(f.id);
    removed_[s] = false;
    refused_[s] = false;
    holds_[s] = !f.contact_estimated || mem == nullptr ||
                mem->contact_steps >= settings_.estimated_contact_steps;
    holding += holds_[s] ? 1 : 0;
    settled_[s] = mem == nullptr || mem->contact_steps >= settings_.settle_steps;
    distance_[s] = -(f.workspace->SignedDistance(f.position) + settings_.reach_margin);
    time_limit_[s] = TimeToLimit(*f.workspace, f.position, input.object_pose, input.object_velocity,
                                 settings_.reach_margin, settings_.prediction_horizon);
    urgency_[s] = -std::numeric_limits<double>::infinity();
    if (!settled_[s]) continue;
    if (settings_.edge_margin >= 0.0) {
      urgency_[s] = f.workspace->SignedDistance(f.position) + settings_.edge_margin;
    }
    if (settings_.travel_limit >= 0.0 && shape_ != nullptr) {
      urgency_[s] =
          std::max(urgency_[s], (f.contact_point - target_[i]).norm() - settings_.travel_limit);
    }
  }

  // The regrasp schedule: contacts ranked by their time to the limit; `away` fingers can regrasp
  // at once (those beyond the holding bound, two contacts being the least that close a grasp);
  // when none is free now, the first waits for the finger that returns soonest.
  const int floor_contacts = std::max(settings_.min_holding_contacts, 2);
  int live = 0;
  double returning = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < n; ++i) {
    if (!FingerValid(input.fingers[i])) continue;
    ++live;
    const FingerMemory* mem = Memory(input.fingers[i].id);
    if (mem != nullptr && mem->regrasp_steps >= 0 && !candidate_[i]) {
      returning = std::min(returning,
                           std::max(0.0, regrasp_time_ - mem->regrasp_steps * settings_.time_step));
    }
  }
  const int away = std::max(1, live - floor_contacts);
  const double first_wait =
      holding - floor_contacts > 0 || !std::isfinite(returning) ? 0.0 : returning;
  auto due = [&](int s) {
    if (!settled_[s] || !std::isfinite(time_limit_[s])) return false;
    int rank = 0;
    for (int o = 0; o < m; ++o) {
      if (o != s && settled_[o] &&
          (time_limit_[o] < time_limit_[s] || (time_limit_[o] == time_limit_[s] && o < s))) {
        ++rank;
      }
    }
    return time_limit_[s] <= settings_.break_lead_time + first_wait + (rank / away) * regrasp_time_;
  };

  // Breaks, most urgent first: past a break limit (farthest first), then due (soonest at its
  // limit first), then where the field wins. Each only if the contacts left still close the grasp
  // and the holding bound keeps.
  bool broke = false;
  for (;;) {
    int pick = -1;
    double best = std::numeric_limits<double>::infinity();
    for (int s = 0; s < m; ++s) {
      if (removed_[s] || refused_[s]) continue;
      const int i = contact_index_[s];
      double key;
      if (urgency_[s] > 0.0) {
        key = -urgency_[s];
      } else if (due(s)) {
        key = time_limit_[s];
      } else if (field_.FieldWins(commands[i].field_force, forces_[s], normals_[i])) {
        key = settings_.prediction_horizon + 1.0;
      } else {
        continue;
      }
      if (pick < 0 || key < best) {
        pick = s;
        best = key;
      }
    }
    if (pick < 0) break;
    const int left = holds_[pick] ? holding - 1 : holding;
    removed_[pick] = true;
    if (left < settings_.min_holding_contacts || !Closes(input.wrench, m, removed_)) {
      removed_[pick] = false;
      refused_[pick] = true;
      continue;
    }
    holding = left;
    const int i = contact_index_[pick];
    candidate_[i] = false;
    commands[i].mode = FingerMode::kBreak;
    commands[i].contact_force = forces_[pick];
    if (FingerMemory* mem = Memory(input.fingers[i].id)) {
      mem->break_hold = settings_.break_hold_steps;
      mem->regrasp_steps = 0;
    }
    broke = true;
  }

  // The grasp's feasibility over the contacts left: which may break now, how soon each reaches
  // its limit, and how fast the reference may go.
  feasibility_ = {};
  feasibility_.regrasp_time = regrasp_time_;
  double scale = 1.0;
  for (int s = 0; s < m; ++s) {
    if (removed_[s]) continue;
    const int i = contact_index_[s];
    FingerMemory* mem = Memory(input.fingers[i].id);
    ContactFeasibility& c = feasibility_.contacts[feasibility_.contact_count++];
    c.id = input.fingers[i].id;
    c.distance = distance_[s];
    c.time_to_limit = time_limit_[s];
    const int left = holds_[s] ? holding - 1 : holding;
    if (settled_[s] && left >= settings_.min_holding_contacts) {
      removed_[s] = true;
      c.may_break = Closes(input.wrench, m, removed_);
      removed_[s] = false;
    }
    feasibility_.regrasp_possible = feasibility_.regrasp_possible || c.may_break;
    double own = 1.0;
    if (!c.may_break) {
      // It slows the reference unless a finger on its way back frees it in time.
      const bool freed_in_time =
          std::isfinite(returning) && c.time_to_limit > returning + settings_.break_lead_time;
      if (c.time_to_limit <= settings_.slow_time && !freed_in_time) {
        own = std::clamp(c.distance / settings_.slow_distance, 0.0, 1.0);
      }
      if (mem != nullptr) {
        if (own < settings_.pause_fraction) mem->paused = true;
        if (c.distance > settings_.slow_distance) mem->paused = false;
        if (mem->paused) own = 0.0;
      }
    } else if (mem != nullptr) {
      mem->paused = false;
    }
    scale = std::min(scale, own);
  }
  feasibility_.speed_scale = scale;
  feasibility_.pause = scale <= 0.0;

  if (broke) solve();
  int slot = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const FingerInput& f = input.fingers[i];
    FingerCommand& cmd = commands[i];
    if (cmd.mode == FingerMode::kInvalid) continue;
    const Eigen::Vector2d weight(0.0, f.mass * settings_.gravity);
    if (candidate_[i]) {
      cmd.mode = FingerMode::kContact;
      cmd.contact_force = forces_[slot++];
      cmd.force = cmd.contact_force + weight;
      ++diagnostics_.contacts;
    } else {
      const bool lift = cmd.mode == FingerMode::kBreak && settings_.break_lift > 0.0;
      const Eigen::Vector2d drive =
          lift ? Eigen::Vector2d(settings_.field.k_k * (lift_target_[i] - f.position))
               : cmd.field_force;
      Eigen::Vector2d force = drive - settings_.free_damping * f.velocity;
      if (f.in_contact && settings_.lift_off_force > 0.0) {
        force = settings_.lift_off_force * normals_[i];
      } else if (cmd.mode != FingerMode::kApproach && gap_[i] < settings_.clearance) {
        const double inward = force.dot(normals_[i]);
        if (inward < 0.0) force -= inward * normals_[i];
      }
      const double norm = force.norm();
      if (std::isfinite(f.max_force) && norm > f.max_force) force *= f.max_force / norm;
      cmd.force = force + weight;
      if (cmd.mode == FingerMode::kBreak) ++diagnostics_.breaks;
    }
    if (FingerMemory* mem = Memory(f.id); mem != nullptr) {
      if (mem->break_hold > 0 && cmd.mode != FingerMode::kContact) --mem->break_hold;
      mem->contact_steps = cmd.mode == FingerMode::kContact ? mem->contact_steps + 1 : 0;
      if (cmd.mode != FingerMode::kContact) mem->paused = false;
      // The regrasp time, measured from the break until the finger holds in contact again.
      if (mem->regrasp_steps >= 0) {
        const int holds_after = f.contact_estimated ? settings_.estimated_contact_steps : 0;
        if (cmd.mode == FingerMode::kContact && mem->contact_steps > holds_after) {
          regrasp_time_ = 0.7 * regrasp_time_ + 0.3 * mem->regrasp_steps * settings_.time_step;
          mem->regrasp_steps = -1;
        } else {
          ++mem->regrasp_steps;
        }
      }
    }
  }
  memory_ = next_memory_;

  switch (diagnostics_.qp.status) {
    case QpStatus::kOk:
      return finish(CoordinatorStatus::kOk);
    case QpStatus::kNoContacts:
      return finish(input.wrench.norm() <= settings_.qp.residual_tolerance
                        ? CoordinatorStatus::kOk
                        : CoordinatorStatus::kWrenchNotAchievable);
    case QpStatus::kWrenchNotAchievable:
      return finish(CoordinatorStatus::kWrenchNotAchievable);
    case QpStatus::kSolverFailed:
    case QpStatus::kInvalidInput:
      return finish(CoordinatorStatus::kQpFailed);
  }
  return finish(CoordinatorStatus::kOk);
}

}  // namespace palm::coordinator
