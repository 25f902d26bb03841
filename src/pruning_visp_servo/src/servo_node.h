// ROS glue of the visual servo: topics and services <-> ServoController.
#ifndef PRUNING_VISP_SERVO_SERVO_NODE_H_
#define PRUNING_VISP_SERVO_SERVO_NODE_H_

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <pruning_msgs/AbortServo.h>
#include <pruning_msgs/StartServo.h>
#include <pruning_msgs/TrackedPoints.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Bool.h>
#include <std_msgs/Float64.h>
#include <topic_tools/shape_shifter.h>

#include "pruning_visp_servo/joint_history.h"
#include "pruning_visp_servo/servo_controller.h"

namespace pruning_visp_servo {

// Reads the node's ~parameters into ServoParams with ReadServoParams (defaults for absent keys)
// and appends every problem to errors. Returns true when there is none.
bool LoadServoParams(const ros::NodeHandle& private_nh, ServoParams* params,
                     std::vector<std::string>* errors);

// Wires the topics (docs/controller.md, "Topics") to the controller; answers every TrackedPoints
// message with one ServoState stamped like it and, during a run, one JointTrajectory stamped now.
class ServoNode {
 public:
  ServoNode(ros::NodeHandle nh, std::shared_ptr<const ArmKinematics> arm,
            const ServoParams& params);

 private:
  void OnTrackedPoints(const pruning_msgs::TrackedPoints::ConstPtr& msg);
  // Runs the cycles of the pending tracked points, oldest first; with force, also those
  // whose depth frame has not arrived.
  void ProcessPending(bool force);
  // Wall time: input/depth_wait, after which a cycle runs without its depth. Simulated time:
  // kSimDepthWaitWarnAfter, after which the node warns and goes on waiting.
  double DepthWaitTimerPeriod() const;
  static constexpr double kSimDepthWaitWarnAfter = 2.0;  // [s], wall clock
  void RunCycle(const pruning_msgs::TrackedPoints& msg);
  void OnDepthWaitTimeout(const ros::WallTimerEvent& event);
  void OnDepth(const sensor_msgs::Image::ConstPtr& msg);
  void OnCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg);
  void OnJointStates(const sensor_msgs::JointState::ConstPtr& msg);
  void OnClock(const rosgraph_msgs::Clock::ConstPtr& msg);
  void OnSpeedScaling(const std_msgs::Float64::ConstPtr& msg);
  void OnProgramRunning(const std_msgs::Bool::ConstPtr& msg);
  // ur_dashboard_msgs/SafetyMode, read without that package (not in Debian 12): any type is
  // accepted on the topic and this one is decoded by name (one uint8).
  void OnSafetyMode(const topic_tools::ShapeShifter::ConstPtr& msg);
  bool OnStart(pruning_msgs::StartServo::Request& request,
               pruning_msgs::StartServo::Response& response);
  bool OnAbort(pruning_msgs::AbortServo::Request& request,
               pruning_msgs::AbortServo::Response& response);
  void OnWatchdog(const ros::TimerEvent& event);
  const DepthImage* DepthFor(const ros::Time& stamp) const;
  void PublishState(const CycleOutput& output, const ros::Time& stamp);

  ros::NodeHandle nh_;
  std::shared_ptr<const ArmKinematics> arm_;
  ServoController controller_;
  std::optional<CameraIntrinsics> intrinsics_;
  bool have_joints_ = false;
  Vector6d q_ = Vector6d::Zero();
  ros::Time joints_stamp_;
  JointHistory joint_history_;  // where the arm was when each image was captured
  ros::Time latest_clock_;  // the newest /clock this node's own queue delivered (simulated time)
  std::deque<DepthImage> depth_buffer_;                        // newest at the back
  std::deque<pruning_msgs::TrackedPoints::ConstPtr> pending_;  // waiting for their depth
  ros::WallTimer depth_wait_timer_;
  double speed_scaling_ = 1.0;   // 1 until the driver says otherwise
  bool program_running_ = true;  // true until the driver says otherwise (a robot without it)
  std::string safety_problem_;   // empty while the safety mode lets the arm move
  ros::Subscriber points_sub_, depth_sub_, info_sub_, joints_sub_, speed_scaling_sub_, program_sub_,
      safety_sub_, clock_sub_;
  ros::Publisher command_pub_, state_pub_;
  ros::ServiceServer start_srv_, abort_srv_;
  ros::Timer watchdog_;
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_SERVO_NODE_H_
