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

Coordinator::Coordinator(const CoordinatorSettings& settings, const sim::ObjectShape* shape)
    : settings_(Validated(settings)), shape_(shape), qp_(settings.qp), field_(settings.field) {}

void Coordinator::Reset() {
  memory_ = {};
  qp_.Reset();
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

  // QP over the contact candidates; fingers whose field wins the normal comparison break and the
  // wrench is redistributed over the others (at most three solves).
  bool undone = false;
  pending_.fill(false);
  for (int pass = 0;; ++pass) {
    int m = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (!candidate_[i]) continue;
      const FingerInput& f = input.fingers[i];
      contacts_[m].id = f.id;
      contacts_[m].offset = f.contact_point - x_o;
      contacts_[m].normal = normals_[i];
      contacts_[m].max_force = f.max_force;
      contact_index_[m] = static_cast<int>(i);
      ++m;
    }
    diagnostics_.qp = qp_.Solve(input.wrench, std::span<const ContactInput>(contacts_.data(), m),
                                std::span<Eigen::Vector2d>(forces_.data(), m));
    ++diagnostics_.qp_solves;
    // With min_holding_contacts > 0, breaks that leave a wrench the remaining contacts cannot
    // carry are undone (the finger keeps holding; it breaks on a later step).
    if (pass > 0 && !undone && settings_.min_holding_contacts > 0 &&
        diagnostics_.qp.status != QpStatus::kOk) {
      for (std::size_t i = 0; i < n; ++i) {
        if (!pending_[i]) continue;
        candidate_[i] = true;
        commands[i].mode = pending_mode_[i];
        if (FingerMemory* mem = Memory(input.fingers[i].id)) mem->break_hold = 0;
      }
      undone = true;
      continue;
    }
    if (pass >= 2 || undone) break;
    pending_.fill(false);
    // How far each contact is past the edge or travel limit (< 0: within both).
    for (int s = 0; s < m; ++s) {
      const int i = contact_index_[s];
      const FingerInput& f = input.fingers[i];
      const FingerMemory* mem = Memory(f.id);
      urgency_[s] = -std::numeric_limits<double>::infinity();
      if (mem != nullptr && mem->contact_steps < settings_.settle_steps) continue;
      if (settings_.edge_margin >= 0.0) {
        urgency_[s] = f.workspace->SignedDistance(f.position) + settings_.edge_margin;
      }
      if (settings_.travel_limit >= 0.0 && shape_ != nullptr) {
        urgency_[s] =
            std::max(urgency_[s], (f.contact_point - target_[i]).norm() - settings_.travel_limit);
      }
    }
    bool broke = false;
    // The contacts that hold the object up: an estimated one only once it has lasted.
    auto holds = [&](int s) {
      const FingerInput& f = input.fingers[contact_index_[s]];
      const FingerMemory* mem = Memory(f.id);
      return !f.contact_estimated || mem == nullptr ||
             mem->contact_steps >= settings_.estimated_contact_steps;
    };
    int holding = 0;
    for (int s = 0; s < m; ++s) holding += holds(s) ? 1 : 0;
    for (;;) {
      // The most urgent contact that wants to break (limit passed or field wins).
      int pick = -1;
      double best = -std::numeric_limits<double>::infinity();
      for (int s = 0; s < m; ++s) {
        const int i = contact_index_[s];
        if (pending_[i]) continue;
        const bool wins = field_.FieldWins(commands[i].field_force, forces_[s], normals_[i]);
        if (!(urgency_[s] > 0.0) && !wins) continue;
        const double score = urgency_[s] > 0.0 ? urgency_[s] : 0.0;
        if (pick < 0 || score > best) {
          pick = s;
          best = score;
        }
      }
      if (pick < 0 || (holds(pick) ? holding - 1 : holding) < settings_.min_holding_contacts) {
        break;
      }
      const int i = contact_index_[pick];
      if (holds(pick)) --holding;
      pending_[i] = true;
      pending_mode_[i] = commands[i].mode;
      candidate_[i] = false;
      commands[i].mode = FingerMode::kBreak;
      commands[i].contact_force = forces_[pick];
      if (FingerMemory* mem = Memory(input.fingers[i].id))
        mem->break_hold = settings_.break_hold_steps;
      broke = true;
    }
    if (!broke) break;
  }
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
