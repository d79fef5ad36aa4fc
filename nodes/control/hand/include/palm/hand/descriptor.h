#pragma once

// Conversions between a scenario's finger, the FingerDescriptor it announces, and the simulated
// plant and workspace rebuilt from that descriptor alone (by palm_world and palm_coordinator).

#include <string>

#include "palm/coordinator/workspace.h"
#include "palm/hand/scenario.h"
#include "palm/messages.h"
#include "palm/sim/world.h"

namespace palm::hand {

/// The descriptor of a simulated finger: base pose, linkage, limits, mass, and its usable
/// workspace sampled at msg::kMaxWorkspacePoints boundary points (world frame, counter-clockwise).
/// Allocates (builds the linkage). @throws std::invalid_argument for an invalid linkage.
msg::FingerDescriptor MakeDescriptor(const FingerSpec& finger);

/// Sets the descriptor's usable workspace (workspace_centre, workspace_points, workspace_x/y) from
/// its own base pose and linkage, as MakeDescriptor does: a hardware finger whose linkage came from
/// the hardware (a board's identify answer) gets the workspace of that linkage, not the scenario's.
/// Allocates. @throws std::invalid_argument as ToFingerConfig.
void FillWorkspace(msg::FingerDescriptor* descriptor);

/// The sim finger a descriptor describes. @throws std::invalid_argument naming the bad field
/// (non-finite or out-of-range values, effector_offset across != 0, branch not +-1, ...).
sim::FingerConfig ToFingerConfig(const msg::FingerDescriptor& descriptor);

/// The largest finger id palm takes (ids are range-checked where they are parsed).
inline constexpr std::uint32_t kMaxFingerId = 65535;

/// The one validation of a finger descriptor, used by every node that keeps a finger set (the
/// world and the coordinator apply the same rules): every field within its physical range, the
/// linkage and workspace sampling bounded (sim::LinkageParams::Validate), the workspace a polygon
/// about its centre. @throws std::invalid_argument naming the first bad field and its range.
void ValidateDescriptor(const msg::FingerDescriptor& descriptor);

/// The descriptor's usable workspace as a polygon (world frame) about workspace_centre.
/// @throws std::invalid_argument for fewer than 3 points or a centre outside the polygon.
coordinator::PolygonWorkspace ToWorkspace(const msg::FingerDescriptor& descriptor);

}  // namespace palm::hand
