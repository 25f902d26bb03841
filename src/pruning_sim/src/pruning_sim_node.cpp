// pruning_sim_node: loads the configuration and the URDF, then runs the simulator node.
#include <stdexcept>
#include <string>

#include <ros/ros.h>

#include "pruning_sim/sim_node.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "pruning_sim");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  pruning_sim::NodeConfig node_config;
  pruning_sim::SimConfig sim_config;
  std::string urdf;
  try {
    pruning_sim::LoadConfig(pnh, &node_config, &sim_config);
    std::string urdf_path;
    if (pnh.getParam("urdf_path", urdf_path) && !urdf_path.empty()) {
      urdf = pruning_description::ReadFile(urdf_path);
    } else if (!nh.getParam("robot_description", urdf)) {
      throw std::invalid_argument(
          "~urdf_path (pruning_sim.yaml): empty and no /robot_description parameter");
    }
  } catch (const std::exception& e) {
    ROS_FATAL_STREAM_NAMED("pruning_sim", "pruning_sim: bad configuration: " << e.what());
    return 2;
  }
  try {
    pruning_sim::SimNode node(nh, node_config, sim_config, urdf);
    node.Run();
  } catch (const std::exception& e) {
    ROS_FATAL_STREAM_NAMED("pruning_sim", "pruning_sim: " << e.what());
    return 1;
  }
  return 0;
}
