// What ur_robot_driver says of the robot, and whether the servo may move it. ROS-free.
#ifndef PRUNING_VISP_SERVO_ROBOT_STATUS_H_
#define PRUNING_VISP_SERVO_ROBOT_STATUS_H_

#include <cstdint>
#include <string>

namespace pruning_visp_servo {

// The values of ur_dashboard_msgs/SafetyMode (`uint8 mode`), as the driver publishes them on
// /ur_hardware_interface/safety_mode (latched, on change). Only NORMAL and REDUCED let the
// arm move; anything else (a protective stop, an emergency stop, a fault, ...) ends a run.
enum class SafetyMode : uint8_t {
  kNormal = 1,
  kReduced = 2,
  kProtectiveStop = 3,
  kRecovery = 4,
  kSafeguardStop = 5,
  kSystemEmergencyStop = 6,
  kRobotEmergencyStop = 7,
  kViolation = 8,
  kFault = 9,
  kValidateJointId = 10,
  kUndefinedSafetyMode = 11,
  kAutomaticModeSafeguardStop = 12,
  kSystemThreePositionEnablingStop = 13,
};

bool SafetyModeAllowsMotion(uint8_t mode);
// "PROTECTIVE_STOP", ... ("unknown safety mode N" for other values).
std::string SafetyModeName(uint8_t mode);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_ROBOT_STATUS_H_
