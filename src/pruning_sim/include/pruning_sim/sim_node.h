// ROS wiring of the simulator: topics, services, lockstep / realtime loop.
#ifndef PRUNING_SIM_SIM_NODE_H_
#define PRUNING_SIM_SIM_NODE_H_

#include <deque>
#include <memory>
#include <string>

#include <pruning_msgs/CutBranch.h>
#include <pruning_msgs/ListPruningPoints.h>
#include <pruning_msgs/PlaceOccluder.h>
#include <pruning_msgs/ResetSim.h>
#include <pruning_msgs/ServoState.h>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <std_srvs/Trigger.h>
#include <trajectory_msgs/JointTrajectory.h>

#include "pruning_sim/sim_params.h"
#include "pruning_sim/simulator.h"

namespace pruning_sim {

// Loads the node's ~parameters with ReadSimParams (sim_params.h); throws std::invalid_argument
// listing every problem at once, each as "~key (pruning_sim.yaml): what" (unknown keys included).
void LoadConfig(const ros::NodeHandle& pnh, NodeConfig* node, SimConfig* sim);

// Publishes frames, applies commands, serves reset / list; single-threaded (GL thread).
class SimNode {
 public:
  SimNode(ros::NodeHandle nh, const NodeConfig& node_config, const SimConfig& sim_config,
          const std::string& urdf_xml);
  // Runs until ROS shuts down.
  void Run();

 private:
  // A captured frame waiting for its publish time (capture + camera latency).
  struct PendingFrame {
    uint64_t frame = 0;
    double publish_time = 0.0;  // [s]
    sensor_msgs::Image color, depth;
    sensor_msgs::CameraInfo info;
    CaptureState capture;
  };
  static ros::Time Stamp(double t) { return ros::Time(t); }
  void Capture();
  void Publish(PendingFrame&& frame);
  void PublishPruningPoints();
  // Waits (lockstep) until the answer to the frame just published came, the world changed or
  // the bounded wait ran out.
  void WaitForAnswer(uint64_t frame);
  void OnCommand(const trajectory_msgs::JointTrajectory::ConstPtr& msg);
  void OnAnswer(const pruning_msgs::ServoState::ConstPtr& msg);
  void OnSpeedScaling(const std_msgs::Float64::ConstPtr& msg);
  void OnProgramRunning(const std_msgs::Bool::ConstPtr& msg);
  bool OnReset(pruning_msgs::ResetSim::Request& req, pruning_msgs::ResetSim::Response& res);
  bool OnList(pruning_msgs::ListPruningPoints::Request& req,
              pruning_msgs::ListPruningPoints::Response& res);
  bool OnResume(std_srvs::Trigger::Request& req, std_srvs::Trigger::Response& res);
  bool OnPlaceOccluder(pruning_msgs::PlaceOccluder::Request& req,
                       pruning_msgs::PlaceOccluder::Response& res);
  bool OnCutBranch(pruning_msgs::CutBranch::Request& req, pruning_msgs::CutBranch::Response& res);
  // Realtime mode: the simulated time the wall clock has reached.
  double RealtimeNow() const;
  // The time of the next capture or publish, whichever comes first.
  double NextEventTime() const;

  ros::NodeHandle nh_;
  NodeConfig config_;
  std::unique_ptr<Simulator> sim_;
  ros::Publisher clock_pub_, joint_pub_, color_pub_, color_info_pub_, depth_pub_, depth_info_pub_,
      points_pub_, contacts_pub_, status_pub_, ground_truth_pub_, speed_scaling_pub_,
      program_running_pub_;
  ros::Subscriber command_sub_, answer_sub_, speed_scaling_sub_, program_running_sub_;
  ros::ServiceServer reset_srv_, list_srv_, resume_srv_, occluder_srv_, cut_srv_;
  RenderOutput render_;
  std::vector<uint16_t> depth_counts_;
  std::deque<PendingFrame> pending_;  // captured, not yet published; oldest first
  CaptureState published_capture_;    // of the last published frame (for /sim/list_pruning_points)
  ros::Time last_frame_stamp_;        // capture stamp of the last published frame
  ros::Time awaited_stamp_;           // lockstep: the image stamp whose answer is awaited
  ros::Time reset_stamp_;             // clock at the last /sim/reset: older commands are ignored
  bool answer_seen_ = false, answer_needs_command_ = false;
  uint32_t commands_since_publish_ = 0;
  bool world_changed_ = false;
  bool program_running_ = true;
  uint32_t pause_after_ = 0;  // the last reset's pause_after_frames (0: none pending)
  uint32_t published_since_reset_ = 0;
  bool paused_ = false;
  uint32_t missed_ = 0;
  uint64_t ticks_at_last_publish_ = 0, moving_ticks_at_last_publish_ = 0;
  ros::WallTime wall_start_;
  double sim_start_ = 0.0;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SIM_NODE_H_
