#pragma once

/// @file
/// The mapping between a DYNAMIXEL finger's two joints and its two servos, as the finger's plant
/// config gives it (bridge/dynamixel/finger.h), both ways: the plant maps servo -> joint, the world
/// emulator maps the simulated joint -> servo and the servo's drive current -> joint torque.
///
///   theta_servo = direction * (q - zero_offset) * gear_ratio            [rad]
///   omega_servo = direction * dq * gear_ratio                           [rad/s]
///   current     = direction * tau / (gear_ratio * torque_per_amp)       [A]
///   tau         = direction * gear_ratio * torque_per_amp * current     [N m]
///
/// (direction is +1 or -1, so it is its own inverse.) Joint index 0 is q1, index 1 is q4.

#include "palm/bridge/dynamixel/emulator.h"
#include "palm/bridge/dynamixel/finger.h"

namespace palm::nodes {

class ServoJointMap {
 public:
  /// @throws std::invalid_argument from FingerConfig::Validate().
  explicit ServoJointMap(const bridge::dxl::FingerConfig& config);

  /// The servo shaft of joint `j` (0 or 1) at angle `q` [rad], speed `dq` [rad/s], torque `tau`
  /// [N m].
  bridge::dxl::MotorState ToServo(int j, double q, double dq, double tau) const;
  /// The joint torque [N m] of joint `j` when its servo drives `current` [A].
  double ToJointTorque(int j, double current) const;
  /// The torque constant used [N m/A] (the config's, or the model's when the config gives 0).
  double torque_per_amp() const { return kt_; }

 private:
  bridge::dxl::FingerConfig c_;
  double kt_;
};

}  // namespace palm::nodes
