// The only place where ROS messages become pruning_sim core types and back.
#ifndef PRUNING_SIM_MSG_CONVERSION_H_
#define PRUNING_SIM_MSG_CONVERSION_H_

#include <string>
#include <utility>
#include <vector>

#include <pruning_msgs/Contacts.h>
#include <pruning_msgs/GroundTruth.h>
#include <pruning_msgs/PruningPoint.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <trajectory_msgs/JointTrajectory.h>
#include <Eigen/Core>

#include "pruning_sim/camera_model.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/orchard.h"
#include "pruning_sim/simulator.h"
#include "pruning_sim/trajectory_executor.h"

namespace pruning_sim {

sensor_msgs::Image ToColorImage(const std::vector<uint8_t>& rgb, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id);
sensor_msgs::Image ToDepthImage(const std::vector<uint16_t>& depth, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id);
sensor_msgs::CameraInfo ToCameraInfo(const CameraIntrinsics& camera, const ros::Time& stamp,
                                     const std::string& frame_id);
sensor_msgs::JointState ToJointState(const std::vector<std::string>& names,
                                     const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                     const ros::Time& stamp);
pruning_msgs::PruningPoint ToPruningPoint(const PruningPointGt& point);
pruning_msgs::PruningPoint ToPruningPoint(const PruningPointView& view);
pruning_msgs::Contacts ToContacts(const std::vector<ContactInfo>& contacts, const ros::Time& stamp);
// The ground truth of the frame `frame` captured at `stamp`, with the pruning points that
// moved (Simulator::MovingPruningPoints at the capture's time; empty in still air).
pruning_msgs::GroundTruth ToGroundTruth(
    const CaptureState& capture,
    const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& moving_points,
    int64_t occluded_point_id, bool occluded_point_visible, uint64_t frame, const ros::Time& stamp);

// A JointTrajectory in the executor's joint order. Like ros_control's JointTrajectoryController
// (allow_partial_joints_goal false) it needs every joint of `names`, by name in any order; false
// with `error` when a joint is missing or unknown or a point's sizes do not match.
bool TrajectoryFromMsg(const trajectory_msgs::JointTrajectory& msg,
                       const std::vector<std::string>& names, TrajectoryCommand* command,
                       std::string* error);

// Positions given by joint name, onto `names` starting from `current` (joints not named keep
// their value); false with `error` for an unknown joint, a size mismatch or a NaN.
bool JointPositionsByName(const std::vector<std::string>& joint_names,
                          const std::vector<double>& positions,
                          const std::vector<std::string>& names, const Eigen::VectorXd& current,
                          Eigen::VectorXd* q, std::string* error);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_MSG_CONVERSION_H_
