#include "pruning_visp_servo/robot_status.h"

namespace pruning_visp_servo {

bool SafetyModeAllowsMotion(uint8_t mode) {
  return mode == static_cast<uint8_t>(SafetyMode::kNormal) ||
         mode == static_cast<uint8_t>(SafetyMode::kReduced);
}

std::string SafetyModeName(uint8_t mode) {
  static const char* const kNames[] = {"NORMAL",
                                       "REDUCED",
                                       "PROTECTIVE_STOP",
                                       "RECOVERY",
                                       "SAFEGUARD_STOP",
                                       "SYSTEM_EMERGENCY_STOP",
                                       "ROBOT_EMERGENCY_STOP",
                                       "VIOLATION",
                                       "FAULT",
                                       "VALIDATE_JOINT_ID",
                                       "UNDEFINED_SAFETY_MODE",
                                       "AUTOMATIC_MODE_SAFEGUARD_STOP",
                                       "SYSTEM_THREE_POSITION_ENABLING_STOP"};
  if (mode >= 1 && mode <= 13) return kNames[mode - 1];
  return "unknown safety mode " + std::to_string(mode);
}

}  // namespace pruning_visp_servo
