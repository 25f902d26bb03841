// visp_servo_node: loads the parameters and the robot description, builds the node, spins.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <ros/ros.h>

#include "pruning_visp_servo/ik_types.h"
#include "servo_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "visp_servo");
  ros::NodeHandle nh;
  ros::NodeHandle private_nh("~");
  pruning_visp_servo::ServoParams params;
  std::vector<std::string> errors;
  if (!pruning_visp_servo::LoadServoParams(private_nh, &params, &errors)) {
    for (const std::string& error : errors) ROS_FATAL("%s", error.c_str());
    return 1;
  }
  std::string urdf;
  if (!nh.getParam("robot_description", urdf)) {
    ROS_FATAL("%s: missing (load pruning_description's URDF)",
              nh.resolveName("robot_description").c_str());
    return 1;
  }
  try {
    const auto arm = pruning_description::ArmKinematics::FromUrdfString(urdf, params.base_frame,
                                                                        params.camera_frame);
    pruning_visp_servo::ServoNode node(nh, arm, params);
    ros::spin();
  } catch (const std::exception& error) {
    ROS_FATAL("visp_servo: %s", error.what());
    return 1;
  }
  return 0;
}
