// The only place ROS messages become core types and back (node side, private header).
#ifndef PRUNING_VISP_SERVO_MSG_CONVERSION_H_
#define PRUNING_VISP_SERVO_MSG_CONVERSION_H_

#include <optional>
#include <string>
#include <vector>

#include <pruning_msgs/ServoState.h>
#include <pruning_msgs/TrackedPoints.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <trajectory_msgs/JointTrajectory.h>

#include "pruning_visp_servo/servo_controller.h"

namespace pruning_visp_servo {

// Pinhole intrinsics from K; nullopt (with error) when K or the size is unusable.
std::optional<CameraIntrinsics> FromCameraInfo(const sensor_msgs::CameraInfo& info,
                                               std::string* error);

// 16UC1 (depth_unit metres per count, 0 = no data) or 32FC1 (metres) -> DepthImage.
bool FromDepthImage(const sensor_msgs::Image& image, double depth_unit, DepthImage* depth,
                    std::string* error);

// Positions of `names` looked up by name (never by order); false (missing name) otherwise.
bool JointPositionsByName(const sensor_msgs::JointState& state,
                          const std::vector<std::string>& names, Vector6d* q, std::string* error);

// The estimate of query `id`, nullopt when the message does not carry it.
std::optional<TargetObservation> FindTarget(const pruning_msgs::TrackedPoints& points, uint32_t id);

// The cycle's command as ur_robot_driver's scaled JointTrajectoryController executes it as
// meant (docs/controller.md): stamped 0, "start on arrival" (never the image's stamp, which is in
// the past on a real robot: the controller would drop the points; nor the node's clock, which may
// lag the controller's), times in the controller's clock, which runs at speed_scaling (so
// time_from_start = speed_scaling x real time, velocities / it). kMove: the point one period
// ahead with its velocity, then the braking point at rest; kHold: the braking point; kStop: no
// point (the controller holds where it is). Not for kNone.
trajectory_msgs::JointTrajectory ToJointTrajectory(const std::vector<std::string>& names,
                                                   const CycleOutput& output, double period,
                                                   double speed_scaling);

pruning_msgs::ServoState ToServoState(const CycleOutput& output, const ros::Time& stamp,
                                      uint32_t target_id, const std::string& law,
                                      const std::vector<std::string>& names);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_MSG_CONVERSION_H_
