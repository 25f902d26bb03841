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
                          const std::vector<std::string>& names, Vector6d* q,
                          std::string* error);

// The estimate of query `id`, nullopt when the message does not carry it.
std::optional<TargetObservation> FindTarget(const pruning_msgs::TrackedPoints& points,
                                            uint32_t id);

// One-point trajectory to q reached after `period`, positions only (a hold when q is the
// current position);
// with q = nullopt, an empty trajectory (the controller's "stop": it holds where it is).
trajectory_msgs::JointTrajectory ToJointTrajectory(const std::vector<std::string>& names,
                                                   const std::optional<Vector6d>& q,
                                                   const ros::Time& stamp, double period);

pruning_msgs::ServoState ToServoState(const CycleOutput& output, const ros::Time& stamp,
                                      uint32_t target_id, ControlLawType law,
                                      const std::vector<std::string>& names);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_MSG_CONVERSION_H_
