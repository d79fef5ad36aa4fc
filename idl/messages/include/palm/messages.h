#pragma once

// palm's own message types: plain C++ structs, one per topic type of idl/palm.idl, with the same
// field names, types and order. They know nothing of either DDS vendor; the transport seam converts
// them to and from each vendor's generated types (nodes/transport/src/*_types.cc), using the field
// lists below, so that a field is named once here and once in the IDL. The in-process runner passes
// the same structs between the level stages, so a distributed run carries exactly its data.
//
// Units and frames are documented in idl/palm.idl.

#include <array>
#include <cstdint>
#include <string>
#include <type_traits>

namespace palm::msg {

using Vec2 = std::array<double, 2>;
using Array5 = std::array<double, 5>;
using Polygon32 = std::array<double, 32>;
using Array16 = std::array<double, 16>;
using Ids16 = std::array<std::uint32_t, 16>;
inline constexpr std::size_t kMaxContacts = 16;
/// NodeDiagnostics' input streams: at most kMaxStreams entries.
inline constexpr std::size_t kMaxStreams = 32;
using Array32 = std::array<double, kMaxStreams>;
using Counts32 = std::array<std::uint32_t, kMaxStreams>;
using Ints32 = std::array<std::int32_t, kMaxStreams>;

/// Bounded string of the IDL's string<63>; longer values are cut to 63 bytes on conversion.
using Name = std::string;
inline constexpr std::size_t kNameLength = 63;
inline constexpr std::size_t kMaxWorkspacePoints = 32;

enum class PlannerKind : std::uint32_t { kPd = 0, kIlqg = 1 };
enum class FingerKind : std::uint32_t { kSimulated = 0, kModBot = 1, kDynamixel = 2 };
enum class FingerMode : std::uint32_t {
  kIdle = 0,
  kContact = 1,
  kApproach = 2,
  kBreak = 3,
  kReturn = 4,
  kSafe = 5,
  kLeaving = 6,
  kHold = 7,
  kRelease = 8,
};

// Field lists: F(type, name). Key fields come first and are listed again in the PALM_KEYS_* lists.
// clang-format off
#define PALM_FIELDS_ObjectState(F)   \
  F(std::uint64_t, step)             \
  F(std::int64_t, stamp_ns)          \
  F(double, x)                       \
  F(double, y)                       \
  F(double, theta)                   \
  F(double, vx)                      \
  F(double, vy)                      \
  F(double, omega)                   \
  F(std::uint32_t, torque_clips)     \
  F(std::uint32_t, reach_stops)      \
  F(std::uint32_t, contact_overruns) \
  F(std::uint32_t, limit_contacts)   \
  F(std::uint32_t, limit_slips)      \
  F(std::uint32_t, limit_breaks)     \
  F(std::uint32_t, speed_clips)      \
  F(std::uint32_t, contact_breaks)   \
  F(std::uint32_t, regrasps)
// clang-format on

// clang-format off
#define PALM_FIELDS_ObjectReference(F) \
  F(std::uint64_t, step)               \
  F(std::int64_t, stamp_ns)            \
  F(double, x)                         \
  F(double, y)                         \
  F(double, theta)                     \
  F(double, vx)                        \
  F(double, vy)                        \
  F(double, omega)                     \
  F(double, ax)                        \
  F(double, ay)                        \
  F(double, alpha)
// clang-format on

// clang-format off
#define PALM_FIELDS_WrenchCommand(F)   \
  F(std::uint64_t, step)               \
  F(std::int64_t, stamp_ns)            \
  F(double, fx)                        \
  F(double, fy)                        \
  F(double, mz)                        \
  F(::palm::msg::PlannerKind, planner) \
  F(std::uint32_t, iterations)         \
  F(double, cost)                      \
  F(double, solve_time_s)              \
  F(std::uint32_t, replica)
// clang-format on

// clang-format off
#define PALM_FIELDS_FingerDescriptor(F)                                                                               \
  F(std::uint32_t, finger_id)                                                                                         \
  F(std::uint64_t, step)                                                                                              \
  F(std::int64_t, stamp_ns)                                                                                           \
  F(::palm::msg::FingerKind, kind)                                                                                    \
  F(::palm::msg::Name, host)                                                                                          \
  F(::palm::msg::Name, process)                                                                                       \
  F(double, base_x)                                                                                                   \
  F(double, base_y)                                                                                                   \
  F(double, base_angle)                                                                                               \
  F(::palm::msg::Array5, link_lengths)                                                                                \
  F(::palm::msg::Vec2, effector_offset)                                                                               \
  F(::palm::msg::Vec2, joint_min)                                                                                     \
  F(::palm::msg::Vec2, joint_max)                                                                                     \
  F(::palm::msg::Vec2, torque_max)                                                                                    \
  F(double, endpoint_mass)                                                                                            \
  F(double, effector_radius)                                                                                          \
  F(double, max_force)                                                                                                \
  F(::palm::msg::Vec2, workspace_centre)                                                                              \
  F(std::uint16_t, workspace_points)                                                                                  \
  F(::palm::msg::Polygon32, workspace_x)                                                                              \
  F(::palm::msg::Polygon32, workspace_y)                                                                              \
  F(std::int32_t, assembly_branch)                                                                                    \
  F(double, friction)                                                                                                 \
  F(double, singularity_tolerance)                                                                                    \
  F(std::uint16_t, workspace_grid)                                                                                    \
  F(std::uint16_t, workspace_rays)                                                                                    \
  F(::palm::msg::Vec2,                                                                              initial_endpoint) \
  F(std::uint64_t,                                                                          incarnation)
// clang-format on

// clang-format off
#define PALM_FIELDS_FingerCommand(F) \
  F(std::uint32_t, finger_id)        \
  F(std::uint64_t, step)             \
  F(std::int64_t, stamp_ns)          \
  F(::palm::msg::FingerMode, mode)   \
  F(::palm::msg::Vec2, force)        \
  F(::palm::msg::Vec2, target)       \
  F(std::uint32_t, replica)
// clang-format on

// clang-format off
#define PALM_FIELDS_FingerState(F)         \
  F(std::uint32_t, finger_id)              \
  F(std::uint64_t, step)                   \
  F(std::int64_t, stamp_ns)                \
  F(::palm::msg::FingerMode, mode)         \
  F(::palm::msg::Vec2, position)           \
  F(::palm::msg::Vec2, velocity)           \
  F(::palm::msg::Vec2, force)              \
  F(bool, in_contact)                      \
  F(double, contact_angle)                 \
  F(std::uint32_t, deadline_misses_in_row) \
  F(std::uint64_t, incarnation)
// clang-format on

// clang-format off
#define PALM_FIELDS_FingerActuation(F) \
  F(std::uint32_t, finger_id)          \
  F(std::uint64_t, step)               \
  F(std::int64_t, stamp_ns)            \
  F(::palm::msg::Vec2, torque)         \
  F(std::uint64_t, incarnation)
// clang-format on

// clang-format off
#define PALM_FIELDS_JointState(F)         \
  F(std::uint32_t, finger_id)             \
  F(bool, in_contact)                     \
  F(std::uint64_t, step)                  \
  F(std::int64_t, stamp_ns)               \
  F(::palm::msg::Vec2, position)          \
  F(::palm::msg::Vec2, velocity)          \
  F(::palm::msg::Vec2, torque)            \
  F(::palm::msg::Vec2, endpoint)          \
  F(::palm::msg::Vec2, endpoint_velocity) \
  F(double, contact_angle)                \
  F(::palm::msg::Vec2, contact_force)
// clang-format on

// clang-format off
#define PALM_FIELDS_NodeDiagnostics(F)             \
  F(::palm::msg::Name, node)                       \
  F(std::uint64_t, step)                           \
  F(std::int64_t, stamp_ns)                        \
  F(std::uint64_t, cycles)                         \
  F(std::uint64_t, deadline_missed)                \
  F(std::uint64_t, offered_deadline_missed)        \
  F(std::uint64_t, rejected_samples)               \
  F(std::uint64_t, listener_errors)                \
  F(std::uint32_t, live_fingers)                   \
  F(double, loop_time_p50_s)                       \
  F(double, loop_time_p99_s)                       \
  F(double, loop_time_max_s)                       \
  F(std::uint64_t, incompatible_qos)               \
  F(std::uint64_t, write_failures)                 \
  F(std::uint32_t, streams)                        \
  F(::palm::msg::Counts32, stream_topic)           \
  F(::palm::msg::Ints32, stream_finger)            \
  F(::palm::msg::Counts32, stream_samples)         \
  F(::palm::msg::Array32, stream_rate_hz)          \
  F(::palm::msg::Array32, stream_latency_p50_s)    \
  F(::palm::msg::Array32, stream_latency_p99_s)    \
  F(::palm::msg::Array32, stream_latency_max_s)    \
  F(::palm::msg::Counts32, stream_deadline_missed)
// clang-format on

// clang-format off
#define PALM_FIELDS_GraspFeasibility(F)   \
  F(std::uint64_t, step)                  \
  F(std::int64_t, stamp_ns)               \
  F(std::uint32_t, contacts)              \
  F(::palm::msg::Ids16, finger_ids)       \
  F(::palm::msg::Array16, limit_distance) \
  F(::palm::msg::Array16, time_to_limit)  \
  F(std::uint32_t, may_break)             \
  F(bool, regrasp_possible)               \
  F(bool, pause)                          \
  F(double, speed_scale)                  \
  F(double, regrasp_time_s)               \
  F(std::uint32_t, replica)
// clang-format on

/// Every message type, for code that handles each one alike: M(Type).
// clang-format off
#define PALM_ALL_MESSAGES(M) \
  M(ObjectState)             \
  M(ObjectReference)         \
  M(WrenchCommand)           \
  M(FingerDescriptor)        \
  M(FingerCommand)           \
  M(FingerState)             \
  M(FingerActuation)         \
  M(JointState)              \
  M(NodeDiagnostics)         \
  M(GraspFeasibility)
// clang-format on

#define PALM_DECLARE_FIELD(type, name) type name{};
#define PALM_DECLARE_MESSAGE(T)                                                    \
  struct T {                                                                       \
    PALM_FIELDS_##T(PALM_DECLARE_FIELD) bool operator==(const T&) const = default; \
  };
PALM_ALL_MESSAGES(PALM_DECLARE_MESSAGE)
#undef PALM_DECLARE_MESSAGE
#undef PALM_DECLARE_FIELD

/// The DDS type name of a message ("palm::ObjectState"), identical for both vendors.
template <class M>
const char* TypeName();
#define PALM_DECLARE_TYPE_NAME(T)    \
  template <>                        \
  inline const char* TypeName<T>() { \
    return "palm::" #T;              \
  }
PALM_ALL_MESSAGES(PALM_DECLARE_TYPE_NAME)
#undef PALM_DECLARE_TYPE_NAME

/// Calls f(name, field) for every field of a message, in IDL order (for generic code such as
/// validation, printing and tests).
#define PALM_VISIT_FIELD(type, name) f(#name, m.name);
#define PALM_DECLARE_VISIT(T)            \
  template <class F>                     \
  void ForEachField(T& m, F&& f) {       \
    PALM_FIELDS_##T(PALM_VISIT_FIELD)    \
  }                                      \
  template <class F>                     \
  void ForEachField(const T& m, F&& f) { \
    PALM_FIELDS_##T(PALM_VISIT_FIELD)    \
  }
PALM_ALL_MESSAGES(PALM_DECLARE_VISIT)
#undef PALM_DECLARE_VISIT
#undef PALM_VISIT_FIELD

/// Keyed types: Key(m) is the key field (finger_id, or node for NodeDiagnostics).
template <class M>
struct KeyTraits {
  static constexpr bool kKeyed = false;
};
#define PALM_DECLARE_KEY(T, field)                         \
  template <>                                              \
  struct KeyTraits<T> {                                    \
    static constexpr bool kKeyed = true;                   \
    static const auto& Key(const T& m) { return m.field; } \
    static auto& Key(T& m) { return m.field; }             \
  };
PALM_DECLARE_KEY(FingerDescriptor, finger_id)
PALM_DECLARE_KEY(FingerCommand, finger_id)
PALM_DECLARE_KEY(FingerState, finger_id)
PALM_DECLARE_KEY(FingerActuation, finger_id)
PALM_DECLARE_KEY(JointState, finger_id)
PALM_DECLARE_KEY(NodeDiagnostics, node)
#undef PALM_DECLARE_KEY

/// A message's instance as text: its key field ("2", "palm_world"), "" for a type without a key.
template <class M>
std::string KeyText(const M& m) {
  if constexpr (KeyTraits<M>::kKeyed) {
    const auto& k = KeyTraits<M>::Key(m);
    if constexpr (std::is_same_v<std::decay_t<decltype(k)>, std::string>) {
      return k;
    } else {
      return std::to_string(k);
    }
  } else {
    return {};
  }
}

}  // namespace palm::msg
