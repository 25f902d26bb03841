// ROS wiring of the simulator: topics, services, lockstep / realtime loop.
#ifndef PRUNING_SIM_SIM_NODE_H
#define PRUNING_SIM_SIM_NODE_H

#include <memory>
#include <string>

#include <pruning_msgs/ListPruningPoints.h>
#include <pruning_msgs/ResetSim.h>
#include <ros/ros.h>
#include <trajectory_msgs/JointTrajectory.h>

#include "pruning_sim/simulator.h"

namespace pruning_sim {

// Node-level settings (the rest is SimConfig).
struct NodeConfig {
  std::string mode = "lockstep";   // lockstep | realtime
  double lockstep_timeout = 1.0;   // bounded wall-clock wait for the answer to a frame [s]
  std::string camera_frame = "camera_color_optical_frame";
};

// Loads ~ parameters (pruning_sim.yaml, ~camera from d435_640x480.yaml, ~joint_limits from
// ur5e_joint_limits.yaml) into the typed configs and validates them; throws
// std::invalid_argument naming the key.
void LoadConfig(const ros::NodeHandle& pnh, NodeConfig* node, SimConfig* sim);

// Publishes frames, applies commands, serves reset / list; single-threaded (GL thread).
class SimNode {
 public:
  SimNode(ros::NodeHandle nh, const NodeConfig& node_config, const SimConfig& sim_config,
          const std::string& urdf_xml);
  // Runs until ROS shuts down.
  void Run();

 private:
  ros::Time StampOf(uint64_t frame) const;
  void PublishFrame();
  void PublishPruningPoints();
  void OnCommand(const trajectory_msgs::JointTrajectory::ConstPtr& msg);
  bool OnReset(pruning_msgs::ResetSim::Request& req, pruning_msgs::ResetSim::Response& res);
  bool OnList(pruning_msgs::ListPruningPoints::Request& req,
              pruning_msgs::ListPruningPoints::Response& res);

  ros::NodeHandle nh_;
  NodeConfig config_;
  std::unique_ptr<Simulator> sim_;
  ros::Publisher clock_pub_, joint_pub_, color_pub_, color_info_pub_, depth_pub_, depth_info_pub_,
      points_pub_, contacts_pub_, status_pub_;
  ros::Subscriber command_sub_;
  ros::ServiceServer reset_srv_, list_srv_;
  RenderOutput render_;
  std::vector<uint16_t> depth_counts_;
  ros::Time last_frame_stamp_;
  bool answered_ = false;
  bool world_changed_ = false;
  uint32_t missed_ = 0;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SIM_NODE_H
