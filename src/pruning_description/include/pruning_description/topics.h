// The topics and services the C++ nodes of the stack use (docs/interfaces.md), one list for the
// simulator and the servo. Relative names, as the servo resolves them in its namespace (the root
// one in the stack's launch files); Global() gives the absolute name the simulator uses, as the
// drivers it stands in for (ur_robot_driver, realsense2_camera) publish in the root namespace.
#ifndef PRUNING_DESCRIPTION_TOPICS_H_
#define PRUNING_DESCRIPTION_TOPICS_H_

#include <string>

namespace pruning_description {
namespace topics {

// The arm (ur_robot_driver) and its controller.
constexpr char kJointStates[] = "joint_states";
constexpr char kJointTrajectoryCommand[] = "scaled_pos_joint_traj_controller/command";
constexpr char kSpeedScaling[] = "speed_scaling_factor";
constexpr char kRobotProgramRunning[] = "ur_hardware_interface/robot_program_running";
constexpr char kSafetyMode[] = "ur_hardware_interface/safety_mode";

// The camera (realsense2_camera) and the simulated clock.
constexpr char kColorImage[] = "camera/color/image_raw";
constexpr char kColorInfo[] = "camera/color/camera_info";
constexpr char kDepthImage[] = "camera/aligned_depth_to_color/image_raw";
constexpr char kDepthInfo[] = "camera/aligned_depth_to_color/camera_info";
constexpr char kClock[] = "clock";

// The tracker and the servo.
constexpr char kTrackedPoints[] = "tracker/points";
constexpr char kServoState[] = "servo/state";
constexpr char kServoStart[] = "servo/start";  // service
constexpr char kServoAbort[] = "servo/abort";  // service

// The simulator's own: what only a simulator knows, the pendant's controls, its services.
constexpr char kSimPruningPoints[] = "sim/pruning_points";
constexpr char kSimContacts[] = "sim/contacts";
constexpr char kSimStatus[] = "sim/status";
constexpr char kSimGroundTruth[] = "sim/ground_truth";
constexpr char kSimSetSpeedScaling[] = "sim/set_speed_scaling";
constexpr char kSimSetRobotProgramRunning[] = "sim/set_robot_program_running";
constexpr char kSimReset[] = "sim/reset";                            // service
constexpr char kSimListPruningPoints[] = "sim/list_pruning_points";  // service
constexpr char kSimResume[] = "sim/resume";                          // service
constexpr char kSimPlaceOccluder[] = "sim/place_occluder";           // service
constexpr char kSimCutBranch[] = "sim/cut_branch";                   // service

// The absolute name, in the root namespace.
inline std::string Global(const char* name) { return std::string("/") + name; }

}  // namespace topics
}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_TOPICS_H_
