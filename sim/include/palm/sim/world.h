#pragma once

/// @file
/// The simulated physical world of palm: one rigid object and any number of ModBot fingers whose
/// end effectors are point masses (paper Section II, eqs. 1-11).
///
/// Overview for users of this API (planner/coordinator/finger libraries, the in-process runner and
/// the palm_world node):
///   - Build a `World` from a `WorldConfig` (object mass, inertia, boundary shape; time step;
///     gravity; contact parameters). Every config struct has defaults and a `Validate()` that
///     throws std::invalid_argument naming the bad field.
///   - `AddFinger(id, FingerConfig)` / `RemoveFinger(id)` between steps. A finger has a base pose
///     in the world, a `LinkageParams` (ModBot geometry and limits), an effective point mass (the
///     rotor inertia seen at the endpoint), an end-effector radius and a Coulomb friction
///     coefficient (infinite by default: the paper's complete "stickiness").
///   - Each step, command each finger with either `SetJointTorques(id, tau)` (clipped to the torque
///     limits and mapped to an endpoint force b = J⁻ᵀτ through the linkage Jacobian) or
///     `SetEndpointForce(id, b)` (an ideal force source). A command holds until replaced.
///   - `Step()` advances by `time_step` with symplectic Euler. Read back `object()` (pose x, y, θ
///   in
///     the world frame and its velocity) and `finger(id)` (endpoint position/velocity, joint
///     angles, contact flag, contact angle θ_i on the object, contact point, normal, force f_i).
///
/// Frames and units: SI throughout (m, kg, s, N, rad). World frame: x right, y up, gravity along
/// -y. The object's body frame has its origin at the centre of mass, rotated by θ. A finger's
/// base frame is at `base_position`, rotated by `base_angle`; joint angles are in that frame.
///
/// Contact model. A finger is in contact when its end-effector sphere touches the object boundary
/// and is not separating. In contact, the finger and the object obey the no-slip constraint of
/// eq. 2 (finger acceleration equals that of the material point it touches). The unknowns of
/// eqs. 7-10 — contact forces f_i and object accelerations (a_o, θ̈) — are solved exactly each
/// step; eliminating the accelerations from Aw = b leaves a 2n×2n symmetric positive definite
/// system W f = r (the "Delassus" form of the same equations), so A⁺b = A⁻¹b is computed without
/// forming A and without heap allocation (A is square and non-singular whenever the finger masses
/// are positive). The right-hand side includes a velocity- and position-level correction so that
/// contacts do not drift under symplectic Euler. At contact onset an impulse makes the velocities
/// match (perfectly plastic contact, momentum conserved). A contact whose force would pull the
/// finger onto the object is released (the paper's "objects moving apart"). With a finite friction
/// coefficient μ, a contact whose tangential force exceeds μ·|normal force| slips: only the
/// normal constraint is kept and the friction force is μ·|normal force| against the sliding.
///
/// Deviations from the paper's printed equations (which carry sign slips): the no-slip constraint
/// uses the rigid-body relation a_i = a_o + θ̈ k×d_i - θ̇² d_i (the printed eq. 2 omits the cross
/// product and the centripetal term), and gravity acts downward on both the object and the finger
/// point masses (eq. 3; `gravity_on_fingers` can switch the latter off). The lever arm of a finger
/// force is the vector from the object's centre of mass to the finger's endpoint centre, so that
/// linear and angular momentum are conserved exactly by contact forces and impulses.
///
/// End effectors also collide with each other (spheres, plastic or with `finger_restitution`) and
/// are pushed apart.
///
/// Real-time properties: `Step()` is deterministic (same state and inputs give bit-identical
/// results: fingers are processed in increasing id order, no threads, no randomness) and performs
/// no heap allocation (all scratch memory is fixed-size, sized for kMaxFingers). AddFinger may
/// allocate (it builds the finger's Linkage).

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>
#include <limits>
#include <span>
#include <vector>

#include "palm/sim/linkage.h"
#include "palm/sim/object_shape.h"

namespace palm::sim {

/// Largest number of fingers a World holds at once (fixes the size of the solver's workspace).
inline constexpr int kMaxFingers = 16;

/// Physical parameters of the manipulated object.
struct ObjectParams {
  double mass = 0.5;         ///< [kg] m_o, > 0.
  double inertia = 6.25e-4;  ///< [kg·m²] J about the centre of mass, > 0 (default: 5 cm disc).
  ShapeConfig shape;         ///< Boundary about the centre of mass (default: 5 cm circle).

  /// @throws std::invalid_argument naming the field ("ObjectParams.mass", ".inertia", or the
  ///         ShapeConfig field).
  void Validate() const;
};

/// Static description of one finger.
struct FingerConfig {
  Eigen::Vector2d base_position{0.0, 0.0};  ///< [m] joint 1 position in the world frame.
  double base_angle = 0.0;  ///< [rad] rotation of the base frame relative to the world frame.
  LinkageParams linkage;    ///< ModBot geometry and limits (base frame).
  double mass = 0.05;       ///< [kg] effective endpoint point mass m_i, > 0.
  double radius = 0.005;    ///< [m] end-effector sphere radius, > 0.
  double friction = std::numeric_limits<double>::infinity();  ///< Coulomb μ >= 0; ∞ = no slip.
  /// [m] initial endpoint in the world frame; NaN (default) = the linkage's workspace centre.
  Eigen::Vector2d initial_position{std::numeric_limits<double>::quiet_NaN(),
                                   std::numeric_limits<double>::quiet_NaN()};

  /// @throws std::invalid_argument naming the field ("FingerConfig.mass", ".radius", ".friction",
  ///         ".base_position", ".base_angle", or a LinkageParams field).
  void Validate() const;
};

/// Parameters of the world as a whole.
struct WorldConfig {
  double time_step = 0.005;        ///< [s] symplectic Euler step, > 0 (paper: 5 ms).
  double gravity = 9.81;           ///< [m/s²] magnitude, acting along -y, >= 0.
  bool gravity_on_fingers = true;  ///< Apply gravity to the finger point masses too (eq. 3).
  ObjectParams object;             ///< The manipulated object.
  bool object_pinned = false;      ///< Hold the object fixed (infinite mass), for tests.
  Eigen::Vector3d initial_object_pose{0.0, 0.0, 0.0};  ///< [m, m, rad] x, y, θ.
  double contact_tolerance = 1e-4;  ///< [m] gap below which a sphere touches the object, >= 0.
  double stabilization = 0.2;       ///< Fraction of contact position error removed per step,
                                    ///< in [0, 1].
  double slip_velocity = 1e-4;      ///< [m/s] sliding speed above which a finite-μ contact
                                    ///< keeps slipping instead of trying to stick, > 0.
  double finger_restitution = 0.0;  ///< Restitution of finger-finger collisions, in [0, 1].
  bool reach_stops = true;  ///< Stop endpoints at their linkage's reach and joint ranges (see
                            ///< World::limits()); false lets them pass it with frozen joints.

  /// @throws std::invalid_argument naming the field ("WorldConfig.time_step", ...).
  void Validate() const;
};

/// Object state in the world frame.
struct ObjectState {
  Eigen::Vector3d pose{0.0, 0.0, 0.0};      ///< [m, m, rad] x, y, θ of the centre of mass.
  Eigen::Vector3d velocity{0.0, 0.0, 0.0};  ///< [m/s, m/s, rad/s] ẋ, ẏ, θ̇.
};

/// Everything the world reports about one finger after a step.
struct FingerState {
  int id = -1;                         ///< Finger id.
  Eigen::Vector2d position{0, 0};      ///< [m] endpoint (sphere centre), world frame.
  Eigen::Vector2d velocity{0, 0};      ///< [m/s] endpoint velocity, world frame.
  Eigen::Vector2d joint_angles{0, 0};  ///< [rad] (q1, q4) in the base frame, from IK.
  bool joints_valid = false;  ///< False if the endpoint is outside the linkage's reach (then
                              ///< joint_angles hold the last valid solution).
  Eigen::Vector2d applied_force{0, 0};    ///< [N] actuator force b_i used in the last step, world.
  Eigen::Vector2d applied_torques{0, 0};  ///< [N·m] clipped torques (zero in force mode).
  bool in_contact = false;     ///< Touching the object with a compressive (or zero) force.
  bool slipping = false;       ///< In contact and sliding (finite friction, or at its limit).
  bool at_limit = false;       ///< In contact and held at its linkage's limit in the last step
                               ///< (a limit contact, see World::limits()).
  double contact_angle = 0.0;  ///< [rad] θ_i: contact location angle on the object (body).
  Eigen::Vector2d contact_point{0, 0};   ///< [m] contact point on the boundary, world frame.
  Eigen::Vector2d contact_normal{0, 0};  ///< Outward unit normal at the contact, world frame.
  Eigen::Vector2d contact_force{0, 0};   ///< [N] f_i, force of the finger on the object, world.
};

/// The simulated world. See the file comment for the model.
class World {
 public:
  /// @throws std::invalid_argument from WorldConfig::Validate() or the object shape.
  explicit World(const WorldConfig& config);

  /// Adds a finger with a unique id. Its endpoint starts at config.initial_position (or the
  /// workspace centre) at rest, out of contact, with zero command.
  /// @throws std::invalid_argument if the id exists, kMaxFingers fingers exist, or the config is
  ///         invalid.
  void AddFinger(int id, const FingerConfig& config);
  /// Removes a finger (in contact or not); the object keeps its state.
  /// @throws std::invalid_argument if the id is unknown.
  void RemoveFinger(int id);
  /// True if a finger with this id exists.
  bool HasFinger(int id) const { return Find(id) >= 0; }
  /// Number of fingers.
  int num_fingers() const { return static_cast<int>(fingers_.size()); }

  /// Commands joint torques [N·m] (q1, q4 joints) for the next steps. Returns false and ignores
  /// the command if the id is unknown or a value is not finite. Never throws, never allocates.
  [[nodiscard]] bool SetJointTorques(int id, const Eigen::Vector2d& tau);
  /// Commands an endpoint force b_i [N] (world frame), bypassing the linkage. Returns false and
  /// ignores the command if the id is unknown or a value is not finite.
  [[nodiscard]] bool SetEndpointForce(int id, const Eigen::Vector2d& force);

  /// Advances the world by one time step. Allocation-free and deterministic.
  void Step();

  /// The object's state.
  const ObjectState& object() const { return object_; }
  /// A finger's state. @throws std::invalid_argument if the id is unknown.
  const FingerState& finger(int id) const;
  /// All fingers' states, in increasing id order (valid until the next Add/RemoveFinger).
  std::span<const FingerState> fingers() const { return states_; }
  /// A finger's linkage. @throws std::invalid_argument if the id is unknown.
  const Linkage& linkage(int id) const;
  /// A finger's static configuration. @throws std::invalid_argument if the id is unknown.
  const FingerConfig& finger_config(int id) const;

  /// Sets the object's pose and velocity. Contacts are kept (fingers follow on the next step).
  void SetObjectState(const ObjectState& state) { object_ = state; }
  /// Sets a finger's endpoint position/velocity [m, m/s] (world); its contact is dropped and
  /// re-detected on the next step. @throws std::invalid_argument if the id is unknown.
  void SetFingerState(int id, const Eigen::Vector2d& position, const Eigen::Vector2d& velocity);
  /// Pins (holds fixed) or frees the object.
  void SetObjectPinned(bool pinned) { config_.object_pinned = pinned; }

  /// Simulated time [s] since construction.
  double time() const { return static_cast<double>(step_count_) * config_.time_step; }
  /// Steps taken since construction.
  std::int64_t step_count() const { return step_count_; }
  /// The object's boundary.
  const ObjectShape& object_shape() const { return shape_; }
  /// The configuration (with the current pinned flag).
  const WorldConfig& config() const { return config_; }

  /// What the world kept physical, counted since construction. Every report of a run (palm_run's
  /// and palm_world's summaries, the CSV and MCAP recordings, palm_monitor) carries these fields.
  struct Limits {
    std::uint64_t torque_clips = 0;  ///< torque commands beyond a joint's limit (clipped to it)
    std::uint64_t reach_stops = 0;   ///< steps a free endpoint was stopped at its linkage's reach
    std::uint64_t contact_overruns = 0;  ///< steps a finger in contact ended past its reach
                                         ///< (0 by construction: such a finger is a limit contact)
    std::uint64_t limit_contacts = 0;    ///< steps a finger in contact was held at its limit
    std::uint64_t limit_slips = 0;       ///< steps such a contact slid along the object's surface
    std::uint64_t limit_breaks = 0;  ///< contacts that broke while their finger was at its limit
    std::uint64_t speed_clips = 0;   ///< steps an endpoint was held to its joints' speed limit
  };
  /// With WorldConfig::reach_stops, no endpoint leaves its linkage's reach or joint ranges, and
  /// none moves farther in a step than LinkageParams::joint_speed_max allows:
  ///   - a free finger that a step would carry out stops at the last reachable point on its path
  ///     (its outward velocity removed), as a hard stop would (a reach stop);
  ///   - a finger in contact whose no-slip motion with the object would carry it out of reach or
  ///     faster than its joints turn is a limit contact for that step: it leaves the contact
  ///     constraint, presses on the object with no more than its actuator force b_i can give
  ///     through the contact (the part of b_i into the surface, and along it within μ times
  ///     that), is itself stopped at its limit, and its contact then slides along the surface to
  ///     the point nearest the stopped endpoint, or breaks if the object has left it (or if b_i
  ///     does not press into the surface). The next step it tries to stick again from where it is;
  ///   - an endpoint whose joints would turn faster than joint_speed_max in the step is moved back
  ///     along its path until they do not (a speed clip).
  /// Torques beyond the limits are clipped. Each is counted.
  const Limits& limits() const { return limits_; }

  /// Total linear momentum [kg·m/s] of object and fingers (for tests).
  Eigen::Vector2d LinearMomentum() const;
  /// Total angular momentum [kg·m²/s] about the world origin (for tests).
  double AngularMomentum() const;
  /// Total kinetic energy [J] (for tests).
  double KineticEnergy() const;

 private:
  enum class Command { kForce, kTorque };
  struct Finger {
    int id = -1;
    FingerConfig config;
    Linkage linkage;
    Eigen::Matrix2d base_rotation;
    Command command = Command::kForce;
    Eigen::Vector2d command_value{0, 0};
    Eigen::Vector2d attachment_body{0, 0};  // Sphere centre in the body frame while in contact.
    double slip_sign = 0.0;                 // Direction of the friction force along the tangent.
    bool reached = false;                   // The endpoint has been reachable once.
    Eigen::Vector2d last_reachable{0, 0};   // Its last reachable position, world frame.
  };
  enum class Mode : std::uint8_t { kStick, kSlip };
  enum class Solve { kImpulse, kForce };

  int Find(int id) const;
  int FindOrThrow(int id) const;
  void ComputeActuation();
  void CollideFingers();
  bool DetectContacts();  // True if a contact began.
  bool SolveContacts(Solve kind);
  bool FlagLimitContacts();  // True if a contact became a limit contact or was released.
  void StopAtReach(Finger& f, FingerState& s);
  void ClipToJointSpeed(Finger& f, FingerState& s, const Eigen::Vector2d& q_start);
  void Integrate();
  void UpdateContactGeometry();
  Eigen::Vector2d ToBase(const Finger& f, const Eigen::Vector2d& world) const;
  Eigen::Vector2d BodyToWorld(const Eigen::Vector2d& body) const;
  Eigen::Vector2d WorldToBody(const Eigen::Vector2d& world) const;

  WorldConfig config_;
  ObjectShape shape_;
  ObjectState object_;
  std::vector<Finger> fingers_;      // Sorted by id, capacity kMaxFingers.
  std::vector<FingerState> states_;  // Parallel to fingers_.
  std::int64_t step_count_ = 0;
  Limits limits_;

  // Per-step scratch (fixed size, no allocation).
  using SolverMatrix =
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 2 * kMaxFingers, 2 * kMaxFingers>;
  using SolverVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 2 * kMaxFingers, 1>;
  SolverMatrix system_;
  SolverVector rhs_;
  SolverVector solution_;
  Eigen::PartialPivLU<SolverMatrix> lu_{2 * kMaxFingers};
  std::array<Mode, kMaxFingers> mode_{};
  std::array<Eigen::Vector2d, kMaxFingers> solved_{};  // Contact force/impulse on the object.
  std::array<bool, kMaxFingers> onset_{};     // Contact began in this step's DetectContacts().
  std::array<bool, kMaxFingers> at_limit_{};  // In contact and held at its limit this step.
  Eigen::Vector3d limit_wrench_{0, 0, 0};     // Force and moment of the limit contacts [N, N m].
  std::array<Eigen::Vector2d, kMaxFingers> finger_accel_{};
  Eigen::Vector3d object_accel_{0, 0, 0};
};

/// Scenario helper: a copy of `finger` whose base pose puts the linkage's workspace centre at
/// `target` [m] (world), with the base-to-centre direction along `approach_angle` [rad] (world),
/// and whose initial_position is `target`. Allocates (builds a Linkage).
/// @throws std::invalid_argument if finger.linkage is invalid or `target` is not finite.
FingerConfig PlaceFingerBase(const FingerConfig& finger, const Eigen::Vector2d& target,
                             double approach_angle);

}  // namespace palm::sim
