#pragma once

// What the DYNAMIXEL plants (one finger on its own port, DynamixelPlant; fingers on one bus,
// DynamixelBus) share: the plant health of a finger's health, and the finger's geometry that
// places its joint states in the hand frame.

#include <Eigen/Core>
#include <array>
#include <memory>

#include "palm/bridge/dynamixel/finger.h"
#include "palm/messages.h"
#include "palm/plant/plant.h"
#include "palm/sim/linkage.h"

namespace palm::plant::detail {

/// kDisconnected for the serial link, kTimeout when every reason is a servo not answering, else
/// kFault.
Health HealthOf(const bridge::dxl::FingerHealth& h);

/// The scenario's linkage of a finger (servos know no geometry) and its base pose in the hand
/// frame, from its descriptor; without a valid linkage the joint states get no endpoint.
class FingerGeometry {
 public:
  FingerGeometry() = default;
  explicit FingerGeometry(const msg::FingerDescriptor& d);
  /// Fills `js`'s endpoint and endpoint velocity from the joint angles and speeds [rad, rad/s].
  void Place(const std::array<double, 2>& q, const std::array<double, 2>& dq,
             msg::JointState* js) const;

 private:
  std::shared_ptr<const sim::Linkage> linkage_;
  Eigen::Vector2d base_{0, 0};  // finger base in the hand frame [m]
  double base_angle_ = 0;       // [rad]
};

}  // namespace palm::plant::detail
