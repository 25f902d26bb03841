// The only place where ROS messages become pruning_sim core types and back.
#ifndef PRUNING_SIM_MSG_CONVERSION_H
#define PRUNING_SIM_MSG_CONVERSION_H

#include <string>
#include <vector>

#include <Eigen/Core>
#include <pruning_msgs/Contacts.h>
#include <pruning_msgs/PruningPoint.h>
#include <ros/time.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <trajectory_msgs/JointTrajectory.h>

#include "pruning_sim/camera_model.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/orchard.h"
#include "pruning_sim/simulator.h"

namespace pruning_sim {

sensor_msgs::Image ToColorImage(const std::vector<uint8_t>& rgb, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id);
sensor_msgs::Image ToDepthImage(const std::vector<uint16_t>& depth, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id);
sensor_msgs::CameraInfo ToCameraInfo(const CameraIntrinsics& camera, const ros::Time& stamp,
                                     const std::string& frame_id);
sensor_msgs::JointState ToJointState(const std::vector<std::string>& names, const Eigen::VectorXd& q,
                                     const Eigen::VectorXd& v, const ros::Time& stamp);
pruning_msgs::PruningPoint ToPruningPoint(const PruningPointGt& point);
pruning_msgs::PruningPoint ToPruningPoint(const PruningPointView& view);
pruning_msgs::Contacts ToContacts(const std::vector<ContactInfo>& contacts, const ros::Time& stamp);

// The joint target of a trajectory: the last point's positions, mapped by name onto `names`
// starting from `current` (joints the message does not name keep their value). Returns false
// and sets `error` when the message is malformed (no point, size mismatch, unknown joint, NaN).
bool TargetFromTrajectory(const trajectory_msgs::JointTrajectory& msg,
                          const std::vector<std::string>& names, const Eigen::VectorXd& current,
                          Eigen::VectorXd* target, std::string* error);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_MSG_CONVERSION_H
