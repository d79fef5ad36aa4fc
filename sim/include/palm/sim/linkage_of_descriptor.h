#pragma once

// The linkage a finger's descriptor describes: the one mapping from palm::msg::FingerDescriptor's
// geometry fields to sim::LinkageParams, used by the hand (to rebuild a finger's plant in the
// simulated world) and by the hardware plants (to place an endpoint from joint angles).

#include "palm/messages.h"
#include "palm/sim/linkage.h"

namespace palm::sim {

/// Every linkage field of `d`, as it is (not validated: sim::Linkage's constructor does that).
inline LinkageParams LinkageParamsOf(const msg::FingerDescriptor& d) {
  LinkageParams p;
  p.l1 = d.link_lengths[0];
  p.l2 = d.link_lengths[1];
  p.l3 = d.link_lengths[2];
  p.l4 = d.link_lengths[3];
  p.ground_length = d.link_lengths[4];
  p.extension = d.effector_offset[0];
  p.assembly_branch = d.assembly_branch;
  p.q1_min = d.joint_min[0];
  p.q1_max = d.joint_max[0];
  p.q4_min = d.joint_min[1];
  p.q4_max = d.joint_max[1];
  p.tau1_max = d.torque_max[0];
  p.tau4_max = d.torque_max[1];
  p.singularity_tolerance = d.singularity_tolerance;
  p.workspace_grid = d.workspace_grid;
  p.workspace_rays = d.workspace_rays;
  return p;
}

}  // namespace palm::sim
