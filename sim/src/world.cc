#include "palm/sim/world.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace palm::sim {
namespace {

Eigen::Vector2d Perp(const Eigen::Vector2d& v) {
  return {-v.y(), v.x()};
}

Eigen::Matrix2d Rotation(double angle) {
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

void Require(bool ok, const std::string& field, const std::string& rule, double value) {
  if (!ok) {
    throw std::invalid_argument(field + " " + rule + ", got " + std::to_string(value));
  }
}

}  // namespace

void ObjectParams::Validate() const {
  Require(std::isfinite(mass) && mass > 0.0, "ObjectParams.mass", "must be positive", mass);
  Require(std::isfinite(inertia) && inertia > 0.0, "ObjectParams.inertia", "must be positive",
          inertia);
  shape.Validate();
}

void FingerConfig::Validate() const {
  Require(std::isfinite(mass) && mass > 0.0, "FingerConfig.mass", "must be positive", mass);
  Require(std::isfinite(radius) && radius > 0.0, "FingerConfig.radius", "must be positive", radius);
  Require(friction >= 0.0, "FingerConfig.friction", "must be >= 0 (infinity for no slip)",
          friction);
  Require(base_position.allFinite(), "FingerConfig.base_position", "must be finite",
          base_position.x());
  Require(std::isfinite(base_angle), "FingerConfig.base_angle", "must be finite", base_angle);
  const bool unset = std::isnan(initial_position.x()) && std::isnan(initial_position.y());
  Require(unset || initial_position.allFinite(), "FingerConfig.initial_position",
          "must be finite (or both NaN for the workspace centre)", initial_position.x());
  linkage.Validate();
}

void WorldConfig::Validate() const {
  Require(std::isfinite(time_step) && time_step > 0.0, "WorldConfig.time_step", "must be positive",
          time_step);
  Require(std::isfinite(gravity) && gravity >= 0.0, "WorldConfig.gravity", "must be >= 0", gravity);
  Require(initial_object_pose.allFinite(), "WorldConfig.initial_object_pose", "must be finite",
          initial_object_pose.x());
  Require(std::isfinite(contact_tolerance) && contact_tolerance >= 0.0,
          "WorldConfig.contact_tolerance", "must be >= 0", contact_tolerance);
  Require(stabilization >= 0.0 && stabilization <= 1.0, "WorldConfig.stabilization",
          "must be in [0, 1]", stabilization);
  Require(std::isfinite(slip_velocity) && slip_velocity > 0.0, "WorldConfig.slip_velocity",
          "must be positive", slip_velocity);
  Require(finger_restitution >= 0.0 && finger_restitution <= 1.0, "WorldConfig.finger_restitution",
          "must be in [0, 1]", finger_restitution);
  object.Validate();
}

namespace {

const WorldConfig& Validated(const WorldConfig& config) {
  config.Validate();
  return config;
}

}  // namespace

World::World(const WorldConfig& config)
    : config_(Validated(config)), shape_(ObjectShape::FromConfig(config.object.shape)) {
  object_.pose = config_.initial_object_pose;
  fingers_.reserve(kMaxFingers);
  states_.reserve(kMaxFingers);
  system_.resize(2 * kMaxFingers, 2 * kMaxFingers);
  rhs_.resize(2 * kMaxFingers);
  solution_.resize(2 * kMaxFingers);
}

int World::Find(int id) const {
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    if (fingers_[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

int World::FindOrThrow(int id) const {
  const int index = Find(id);
  if (index < 0) {
    throw std::invalid_argument("World: unknown finger id " + std::to_string(id));
  }
  return index;
}

void World::AddFinger(int id, const FingerConfig& config) {
  if (Find(id) >= 0) {
    throw std::invalid_argument("World::AddFinger: finger id " + std::to_string(id) +
                                " already exists");
  }
  if (num_fingers() >= kMaxFingers) {
    throw std::invalid_argument("World::AddFinger: at most " + std::to_string(kMaxFingers) +
                                " fingers are supported");
  }
  config.Validate();
  Finger finger{id, config, Linkage(config.linkage), Rotation(config.base_angle)};
  FingerState state;
  state.id = id;
  const LinkageParams& lp = config.linkage;
  state.joint_angles = {0.5 * (lp.q1_min + lp.q1_max), 0.5 * (lp.q4_min + lp.q4_max)};
  state.position = std::isnan(config.initial_position.x())
                       ? Eigen::Vector2d(config.base_position +
                                         finger.base_rotation * finger.linkage.WorkspaceCentre())
                       : config.initial_position;
  Eigen::Vector2d q;
  const Eigen::Vector2d local =
      finger.base_rotation.transpose() * (state.position - config.base_position);
  state.joints_valid = finger.linkage.InverseKinematics(local, state.joint_angles, &q);
  if (state.joints_valid) state.joint_angles = q;
  finger.reached = state.joints_valid;
  finger.last_reachable = state.position;
  const auto pos = std::lower_bound(fingers_.begin(), fingers_.end(), id,
                                    [](const Finger& f, int key) { return f.id < key; });
  const auto offset = pos - fingers_.begin();
  fingers_.insert(pos, std::move(finger));
  states_.insert(states_.begin() + offset, state);
}

void World::RemoveFinger(int id) {
  const int index = Find(id);
  if (index < 0) {
    throw std::invalid_argument("World::RemoveFinger: unknown finger id " + std::to_string(id));
  }
  fingers_.erase(fingers_.begin() + index);
  states_.erase(states_.begin() + index);
}

bool World::SetJointTorques(int id, const Eigen::Vector2d& tau) {
  const int index = Find(id);
  if (index < 0 || !tau.allFinite()) return false;
  fingers_[index].command = Command::kTorque;
  fingers_[index].command_value = tau;
  return true;
}

bool World::SetEndpointForce(int id, const Eigen::Vector2d& force) {
  const int index = Find(id);
  if (index < 0 || !force.allFinite()) return false;
  fingers_[index].command = Command::kForce;
  fingers_[index].command_value = force;
  return true;
}

const FingerState& World::finger(int id) const {
  return states_[FindOrThrow(id)];
}
const Linkage& World::linkage(int id) const {
  return fingers_[FindOrThrow(id)].linkage;
}
const FingerConfig& World::finger_config(int id) const {
  return fingers_[FindOrThrow(id)].config;
}

void World::SetFingerState(int id, const Eigen::Vector2d& position,
                           const Eigen::Vector2d& velocity) {
  const int index = FindOrThrow(id);
  FingerState& s = states_[index];
  Finger& f = fingers_[index];
  s.position = position;
  s.velocity = velocity;
  Eigen::Vector2d q;
  f.reached = f.linkage.InverseKinematics(ToBase(f, position), s.joint_angles, &q);
  f.last_reachable = position;
  s.in_contact = false;
  s.slipping = false;
  s.contact_force.setZero();
}

Eigen::Vector2d World::BodyToWorld(const Eigen::Vector2d& body) const {
  return object_.pose.head<2>() + Rotation(object_.pose.z()) * body;
}

Eigen::Vector2d World::WorldToBody(const Eigen::Vector2d& world) const {
  return Rotation(object_.pose.z()).transpose() * (world - object_.pose.head<2>());
}

void World::ComputeActuation() {
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    const Finger& f = fingers_[i];
    FingerState& s = states_[i];
    if (f.command == Command::kForce) {
      s.applied_force = f.command_value;
      s.applied_torques.setZero();
    } else {
      s.applied_torques = f.linkage.ClipTorques(f.command_value);
      if (s.applied_torques != f.command_value) ++limits_.torque_clips;
      s.applied_force =
          f.base_rotation * f.linkage.EndpointForce(s.joint_angles, s.applied_torques);
    }
  }
}

void World::CollideFingers() {
  const double e = config_.finger_restitution;
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    for (std::size_t j = i + 1; j < fingers_.size(); ++j) {
      FingerState& a = states_[i];
      FingerState& b = states_[j];
      if (a.in_contact && b.in_contact) continue;  // Both held by the object's constraint.
      const Eigen::Vector2d d = b.position - a.position;
      const double dist = d.norm();
      const double reach = fingers_[i].config.radius + fingers_[j].config.radius;
      if (dist >= reach || dist < 1e-12) continue;
      const Eigen::Vector2d n = d / dist;
      const double wa = 1.0 / fingers_[i].config.mass;
      const double wb = 1.0 / fingers_[j].config.mass;
      const double closing = (b.velocity - a.velocity).dot(n);
      if (closing < 0.0) {
        const double impulse = -(1.0 + e) * closing / (wa + wb);
        a.velocity -= wa * impulse * n;
        b.velocity += wb * impulse * n;
      }
      const double push = (reach - dist) / (wa + wb);
      a.position -= wa * push * n;
      b.position += wb * push * n;
    }
  }
}

bool World::DetectContacts() {
  bool onset = false;
  const Eigen::Vector2d x_o = object_.pose.head<2>();
  const double omega = object_.velocity.z();
  const Eigen::Matrix2d rot = Rotation(object_.pose.z());
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    FingerState& s = states_[i];
    onset_[i] = false;
    if (s.in_contact) continue;
    const double r = fingers_[i].config.radius;
    const Eigen::Vector2d body = rot.transpose() * (s.position - x_o);
    if (body.norm() > shape_.MaxRadius() + r + config_.contact_tolerance) continue;
    const ObjectShape::ClosestPointResult cp = shape_.ClosestPoint(body);
    if (cp.signed_distance - r > config_.contact_tolerance) continue;
    const Eigen::Vector2d n = rot * cp.normal;
    const Eigen::Vector2d rel =
        s.velocity - object_.velocity.head<2>() - omega * Perp(s.position - x_o);
    if (rel.dot(n) > 0.0) continue;  // Separating.
    s.in_contact = true;
    s.slipping = false;
    s.contact_angle = cp.theta;
    fingers_[i].attachment_body = cp.point + r * cp.normal;
    mode_[i] = Mode::kStick;
    onset_[i] = true;
    onset = true;
  }
  return onset;
}

bool World::SolveContacts(Solve kind) {
  const double inv_mo = config_.object_pinned ? 0.0 : 1.0 / config_.object.mass;
  const double inv_j = config_.object_pinned ? 0.0 : 1.0 / config_.object.inertia;
  const Eigen::Vector2d x_o = object_.pose.head<2>();
  const Eigen::Vector2d v_o = object_.velocity.head<2>();
  const double omega = object_.velocity.z();
  const Eigen::Matrix2d rot = Rotation(object_.pose.z());
  const double dt = config_.time_step;
  const Eigen::Vector2d g_object(0.0, config_.object_pinned ? 0.0 : -config_.gravity);
  const Eigen::Vector2d g_finger(0.0, config_.gravity_on_fingers ? -config_.gravity : 0.0);

  std::array<int, kMaxFingers> contact{};
  std::array<Eigen::Vector2d, kMaxFingers> lever{}, normal{}, tangent{}, target{};
  bool any = false;
  for (int pass = 0; pass <= 3 * kMaxFingers; ++pass) {
    int n = 0;
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      if (states_[i].in_contact && !at_limit_[i]) contact[n++] = static_cast<int>(i);
    }
    if (n == 0) return any;
    any = true;
    // Geometry and right-hand side per contact.
    int rows = 0;
    std::array<int, kMaxFingers> row{};
    for (int k = 0; k < n; ++k) {
      const int i = contact[k];
      const FingerState& s = states_[i];
      const Finger& f = fingers_[i];
      lever[k] = s.position - x_o;
      normal[k] = rot * shape_.Normal(s.contact_angle);
      tangent[k] = Perp(normal[k]);
      const Eigen::Vector2d rel = s.velocity - v_o - omega * Perp(lever[k]);
      if (kind == Solve::kImpulse) {
        target[k] = rel;
      } else {
        const Eigen::Vector2d error = s.position - (x_o + rot * f.attachment_body);
        // The object's free acceleration includes the limit contacts' bounded forces.
        const Eigen::Vector2d free_accel = s.applied_force / f.config.mass + g_finger - g_object -
                                           inv_mo * limit_wrench_.head<2>() -
                                           inv_j * limit_wrench_.z() * Perp(lever[k]) +
                                           omega * omega * lever[k];
        target[k] = free_accel + (rel + config_.stabilization * error / dt) / dt;
      }
      row[k] = rows;
      rows += mode_[i] == Mode::kStick ? 2 : 1;
    }
    // Reduced system C W B λ = C r, with W_kl = δ_kl I/m_k + I/m_o + (k×ρ_k)(k×ρ_l)ᵀ/J.
    system_.resize(rows, rows);
    rhs_.resize(rows);
    for (int k = 0; k < n; ++k) {
      const int ik = contact[k];
      const bool stick_k = mode_[ik] == Mode::kStick;
      const Eigen::Vector2d arm_k = Perp(lever[k]);
      for (int l = 0; l < n; ++l) {
        const int il = contact[l];
        Eigen::Matrix2d w =
            inv_mo * Eigen::Matrix2d::Identity() + inv_j * arm_k * Perp(lever[l]).transpose();
        if (k == l) w += Eigen::Matrix2d::Identity() / fingers_[ik].config.mass;
        const bool stick_l = mode_[il] == Mode::kStick;
        const Eigen::Vector2d basis_l =
            -normal[l] + fingers_[il].config.friction * fingers_[il].slip_sign * tangent[l];
        if (stick_k && stick_l) {
          system_.block<2, 2>(row[k], row[l]) = w;
        } else if (stick_k) {
          system_.block<2, 1>(row[k], row[l]) = w * basis_l;
        } else if (stick_l) {
          system_.block<1, 2>(row[k], row[l]) = normal[k].transpose() * w;
        } else {
          system_(row[k], row[l]) = normal[k].dot(w * basis_l);
        }
      }
      if (stick_k) {
        rhs_.segment<2>(row[k]) = target[k];
      } else {
        rhs_(row[k]) = normal[k].dot(target[k]);
      }
    }
    lu_.compute(system_);
    solution_ = lu_.solve(rhs_);
    // Contact forces (or impulses) on the object, and the worst violation.
    int worst_pull = -1;
    double pull = 1e-12;
    int worst_slip = -1;
    double excess = 1e-12;
    for (int k = 0; k < n; ++k) {
      const int i = contact[k];
      if (mode_[i] == Mode::kStick) {
        solved_[i] = solution_.segment<2>(row[k]);
      } else {
        solved_[i] = solution_(row[k]) * (-normal[k] + fingers_[i].config.friction *
                                                           fingers_[i].slip_sign * tangent[k]);
      }
      const double fn = solved_[i].dot(normal[k]);
      // The onset impulse only releases contacts that begin in this step: an established contact
      // carries a standing squeeze, and whether it must let go is decided by the force solve
      // that follows (otherwise one finger's touch-down, or a contact backing out of a
      // penetration, would knock the others off the object).
      if (fn > pull && (kind == Solve::kForce || onset_[i])) {
        pull = fn;
        worst_pull = i;
      }
      const double mu = fingers_[i].config.friction;
      if (mode_[i] == Mode::kStick && std::isfinite(mu)) {
        const double ft = solved_[i].dot(tangent[k]);
        const double over = std::abs(ft) - mu * std::max(-fn, 0.0);
        if (over > excess) {
          excess = over;
          worst_slip = i;
        }
      }
    }
    if (worst_pull >= 0) {
      FingerState& s = states_[worst_pull];
      s.in_contact = false;
      s.slipping = false;
      solved_[worst_pull].setZero();
      continue;
    }
    if (worst_slip >= 0) {
      mode_[worst_slip] = Mode::kSlip;
      const int k = static_cast<int>(std::find(contact.begin(), contact.begin() + n, worst_slip) -
                                     contact.begin());
      fingers_[worst_slip].slip_sign = solved_[worst_slip].dot(tangent[k]) >= 0.0 ? 1.0 : -1.0;
      continue;
    }
    break;
  }
  // Apply the solution.
  if (kind == Solve::kImpulse) {
    for (std::size_t i = 0; i < fingers_.size(); ++i) {
      FingerState& s = states_[i];
      if (!s.in_contact) continue;
      s.velocity -= solved_[i] / fingers_[i].config.mass;
      object_.velocity.head<2>() += inv_mo * solved_[i];
      object_.velocity.z() += inv_j * Perp(s.position - x_o).dot(solved_[i]);
    }
  }
  return any;
}

void World::Integrate() {
  const double dt = config_.time_step;
  const double inv_mo = config_.object_pinned ? 0.0 : 1.0 / config_.object.mass;
  const double inv_j = config_.object_pinned ? 0.0 : 1.0 / config_.object.inertia;
  const Eigen::Vector2d g_finger(0.0, config_.gravity_on_fingers ? -config_.gravity : 0.0);
  Eigen::Vector2d force = Eigen::Vector2d::Zero();
  double torque = 0.0;
  const Eigen::Vector2d x_o = object_.pose.head<2>();
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    FingerState& s = states_[i];
    const double m = fingers_[i].config.mass;
    Eigen::Vector2d accel = s.applied_force / m + g_finger;
    if (s.in_contact) {
      s.contact_force = solved_[i];
      accel -= solved_[i] / m;
      force += solved_[i];
      torque += Perp(s.position - x_o).dot(solved_[i]);
    } else {
      s.contact_force.setZero();
    }
    s.velocity += dt * accel;
    s.position += dt * s.velocity;
  }
  if (config_.object_pinned) {
    object_.velocity.setZero();
    return;
  }
  object_.velocity.head<2>() += dt * (inv_mo * force + Eigen::Vector2d(0.0, -config_.gravity));
  object_.velocity.z() += dt * inv_j * torque;
  object_.pose += dt * object_.velocity;
}

bool World::FlagLimitContacts() {
  const double dt = config_.time_step;
  const Eigen::Vector2d g_finger(0.0, config_.gravity_on_fingers ? -config_.gravity : 0.0);
  const Eigen::Matrix2d rot = Rotation(object_.pose.z());
  const Eigen::Vector2d x_o = object_.pose.head<2>();
  bool changed = false;
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    FingerState& s = states_[i];
    Finger& f = fingers_[i];
    if (!s.in_contact || at_limit_[i] || !f.reached) continue;
    // Where this step's no-slip motion takes the endpoint (the arithmetic of Integrate()).
    const Eigen::Vector2d accel =
        s.applied_force / f.config.mass + g_finger - solved_[i] / f.config.mass;
    const Eigen::Vector2d velocity = s.velocity + dt * accel;
    const Eigen::Vector2d position = s.position + dt * velocity;
    Eigen::Vector2d q;
    bool limited = !f.linkage.InverseKinematics(ToBase(f, position), s.joint_angles, &q);
    if (!limited) {
      const double step_max = f.config.linkage.joint_speed_max * dt;
      limited = (q - s.joint_angles).cwiseAbs().maxCoeff() > step_max;
    }
    if (!limited) continue;
    changed = true;
    // At its limit the finger gives the object only what its actuator force b_i gives through
    // the contact: the part into the surface, and along it within the friction cone.
    const Eigen::Vector2d n = rot * shape_.Normal(s.contact_angle);
    const Eigen::Vector2d t = Perp(n);
    const double press = -n.dot(s.applied_force);
    if (!(press > 0.0)) {
      s.in_contact = false;
      s.slipping = false;
      solved_[i].setZero();
      ++limits_.limit_breaks;
      continue;
    }
    const double mu = f.config.friction;
    double along = t.dot(s.applied_force);
    if (std::isfinite(mu)) along = std::clamp(along, -mu * press, mu * press);
    solved_[i] = -press * n + along * t;
    at_limit_[i] = true;
  }
  limit_wrench_.setZero();
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    if (!at_limit_[i] || !states_[i].in_contact) continue;
    limit_wrench_.head<2>() += solved_[i];
    limit_wrench_.z() += Perp(states_[i].position - x_o).dot(solved_[i]);
  }
  return changed;
}

void World::StopAtReach(Finger& f, FingerState& s) {
  // The step carried the endpoint out of the linkage's reach or joint ranges: a hard stop at the
  // last reachable point of its path (bisection, a fixed number of halvings).
  Eigen::Vector2d inside = f.last_reachable;
  Eigen::Vector2d outside = s.position;
  Eigen::Vector2d q_inside = s.joint_angles;
  Eigen::Vector2d q;
  for (int k = 0; k < 12; ++k) {
    const Eigen::Vector2d mid = 0.5 * (inside + outside);
    if (f.linkage.InverseKinematics(ToBase(f, mid), q_inside, &q)) {
      inside = mid;
      q_inside = q;
    } else {
      outside = mid;
    }
  }
  const Eigen::Vector2d out = s.position - inside;
  s.position = inside;
  if (out.norm() > 0.0) {
    const Eigen::Vector2d n = out.normalized();
    const double vn = s.velocity.dot(n);
    if (vn > 0.0) s.velocity -= vn * n;
  }
  s.joint_angles = q_inside;
  s.joints_valid = true;
}

void World::ClipToJointSpeed(Finger& f, FingerState& s, const Eigen::Vector2d& q_start) {
  // Joint angles are wrapped from the range's lower bound, so a plain difference is the turn.
  const double step_max = f.config.linkage.joint_speed_max * config_.time_step;
  double ratio = (s.joint_angles - q_start).cwiseAbs().maxCoeff() / step_max;
  if (!(ratio > 1.0)) return;
  // Along the endpoint's path, as far as the joints can turn in the step: the endpoint is moved
  // back until inverse kinematics from the step's start (the nearest solution, so no jump to
  // another assembly) turns no joint by more than the limit; if that fails, it stays.
  const Eigen::Vector2d start = f.last_reachable;
  const Eigen::Vector2d path = s.position - start;
  Eigen::Vector2d position = start;
  Eigen::Vector2d q_end = q_start;
  double fraction = 1.0;
  for (int k = 0; k < 16; ++k) {
    fraction /= std::max(ratio, 1.0 + 1e-9);
    const Eigen::Vector2d candidate = start + fraction * path;
    Eigen::Vector2d q;
    if (!f.linkage.InverseKinematics(ToBase(f, candidate), q_start, &q)) {
      ratio = 2.0;
      continue;
    }
    ratio = (q - q_start).cwiseAbs().maxCoeff() / step_max;
    if (ratio <= 1.0) {
      position = candidate;
      q_end = q;
      break;
    }
  }
  s.velocity = (position - start) / config_.time_step;
  s.position = position;
  s.joint_angles = q_end;
  ++limits_.speed_clips;
}

void World::UpdateContactGeometry() {
  const Eigen::Matrix2d rot = Rotation(object_.pose.z());
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    FingerState& s = states_[i];
    Finger& f = fingers_[i];
    const Eigen::Vector2d q_start = s.joint_angles;
    // Reach, joint ranges and joint speed.
    Eigen::Vector2d q;
    s.joints_valid = f.linkage.InverseKinematics(ToBase(f, s.position), s.joint_angles, &q);
    if (s.joints_valid) s.joint_angles = q;
    if (f.reached && config_.reach_stops) {
      if (!s.joints_valid) {
        if (!s.in_contact) {
          ++limits_.reach_stops;
        } else if (!at_limit_[i]) {
          ++limits_
                .contact_overruns;  // FlagLimitContacts() predicted otherwise; stopped all the same
        }
        StopAtReach(f, s);
      }
      ClipToJointSpeed(f, s, q_start);
    }
    // Contact geometry.
    s.at_limit = s.in_contact && at_limit_[i];
    if (s.at_limit) {
      // Held at its limit: the contact slides to the point nearest the stopped endpoint, or
      // breaks if the object has moved away from it.
      ++limits_.limit_contacts;
      const ObjectShape::ClosestPointResult cp =
          shape_.ClosestPointNear(WorldToBody(s.position), s.contact_angle);
      if (cp.signed_distance - f.config.radius > config_.contact_tolerance) {
        s.in_contact = false;
        s.slipping = false;
        ++limits_.limit_breaks;
      } else {
        if ((shape_.Point(cp.theta) - shape_.Point(s.contact_angle)).norm() > 1e-9) {
          ++limits_.limit_slips;
        }
        s.contact_angle = cp.theta;
        f.attachment_body = WorldToBody(s.position);
        s.slipping = true;
      }
    } else if (s.in_contact) {
      if (mode_[i] == Mode::kSlip) {
        const ObjectShape::ClosestPointResult cp =
            shape_.ClosestPointNear(WorldToBody(s.position), s.contact_angle);
        s.contact_angle = cp.theta;
        f.attachment_body = cp.point + f.config.radius * cp.normal;
      }
      s.slipping = mode_[i] == Mode::kSlip;
    }
    if (s.in_contact) {
      s.contact_point = BodyToWorld(shape_.Point(s.contact_angle));
      s.contact_normal = rot * shape_.Normal(s.contact_angle);
    }
    if (s.joints_valid) {
      f.reached = true;
      f.last_reachable = s.position;
    }
  }
}

Eigen::Vector2d World::ToBase(const Finger& f, const Eigen::Vector2d& world) const {
  return f.base_rotation.transpose() * (world - f.config.base_position);
}

void World::Step() {
  ComputeActuation();
  CollideFingers();
  // Contact modes: a finite-friction contact that is sliding keeps slipping; others try to stick.
  const Eigen::Vector2d x_o = object_.pose.head<2>();
  const Eigen::Matrix2d rot = Rotation(object_.pose.z());
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    const FingerState& s = states_[i];
    mode_[i] = Mode::kStick;
    if (!s.in_contact || !std::isfinite(fingers_[i].config.friction)) continue;
    const Eigen::Vector2d t = Perp(rot * shape_.Normal(s.contact_angle));
    const double slide = t.dot(s.velocity - object_.velocity.head<2>() -
                               object_.velocity.z() * Perp(s.position - x_o));
    if (std::abs(slide) > config_.slip_velocity) {
      mode_[i] = Mode::kSlip;
      fingers_[i].slip_sign = slide > 0.0 ? 1.0 : -1.0;
    }
  }
  // Onset impulse (over all contacts, so the impact is shared consistently), then forces.
  // Every contact takes part in the onset impulse and first tries to stick (a limit contact of
  // the last step too: its flag must not leave a stale force in solved_ to be applied as an
  // impulse).
  at_limit_.fill(false);
  limit_wrench_.setZero();
  if (DetectContacts()) SolveContacts(Solve::kImpulse);
  SolveContacts(Solve::kForce);
  // Contacts whose no-slip motion would pass their finger's limit leave the constraint with a
  // bounded force (each round removes at least one; the others are solved again without it).
  for (int round = 0; config_.reach_stops && round < kMaxFingers; ++round) {
    if (!FlagLimitContacts()) break;
    SolveContacts(Solve::kForce);
  }
  Integrate();
  UpdateContactGeometry();
  ++step_count_;
}

Eigen::Vector2d World::LinearMomentum() const {
  Eigen::Vector2d p = config_.object_pinned
                          ? Eigen::Vector2d::Zero()
                          : Eigen::Vector2d(config_.object.mass * object_.velocity.head<2>());
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    p += fingers_[i].config.mass * states_[i].velocity;
  }
  return p;
}

double World::AngularMomentum() const {
  const auto cross = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() * b.y() - a.y() * b.x();
  };
  double l = config_.object.inertia * object_.velocity.z() +
             config_.object.mass * cross(object_.pose.head<2>(), object_.velocity.head<2>());
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    l += fingers_[i].config.mass * cross(states_[i].position, states_[i].velocity);
  }
  return l;
}

double World::KineticEnergy() const {
  double e = 0.5 * config_.object.mass * object_.velocity.head<2>().squaredNorm() +
             0.5 * config_.object.inertia * object_.velocity.z() * object_.velocity.z();
  for (std::size_t i = 0; i < fingers_.size(); ++i) {
    e += 0.5 * fingers_[i].config.mass * states_[i].velocity.squaredNorm();
  }
  return e;
}

FingerConfig PlaceFingerBase(const FingerConfig& finger, const Eigen::Vector2d& target,
                             double approach_angle) {
  if (!target.allFinite() || !std::isfinite(approach_angle)) {
    throw std::invalid_argument("PlaceFingerBase: target and approach_angle must be finite");
  }
  const Linkage linkage(finger.linkage);
  const Eigen::Vector2d c = linkage.WorkspaceCentre();
  FingerConfig placed = finger;
  placed.base_angle = approach_angle - std::atan2(c.y(), c.x());
  placed.base_position = target - Rotation(placed.base_angle) * c;
  placed.initial_position = target;
  return placed;
}

}  // namespace palm::sim
