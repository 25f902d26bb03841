#include "servo_node.h"

#include <algorithm>
#include <cmath>

#include <trajectory_msgs/JointTrajectory.h>

#include "msg_conversion.h"
#include "pruning_description/param_reader.h"
#include "pruning_description/topics.h"
#include "pruning_visp_servo/robot_status.h"

namespace pruning_visp_servo {

namespace topics = pruning_description::topics;
namespace {

constexpr char kLogger[] = "visp_servo";

}  // namespace

bool LoadServoParams(const ros::NodeHandle& private_nh, ServoParams* params,
                     std::vector<std::string>* errors) {
  XmlRpc::XmlRpcValue tree;  // stays empty (all defaults) when the node has no parameters
  ros::param::get(private_nh.getNamespace(), tree);
  pruning_description::ParamReader reader(tree, kServoConfigFile);
  ReadServoParams(&reader, params);
  errors->insert(errors->end(), reader.errors().begin(), reader.errors().end());
  return reader.errors().empty();
}

ServoNode::ServoNode(ros::NodeHandle nh, std::shared_ptr<const ArmKinematics> arm,
                     const ServoParams& params)
    : nh_(nh), arm_(arm), controller_(arm, params) {
  // A publisher's queue is per subscriber: these let a slow recorder (a rosbag, the trial
  // manager) fall behind by seconds without losing a message, and cost the controller's own
  // connection nothing while it keeps up.
  command_pub_ =
      nh_.advertise<trajectory_msgs::JointTrajectory>(topics::kJointTrajectoryCommand, 100);
  state_pub_ = nh_.advertise<pruning_msgs::ServoState>(topics::kServoState, 1000);
  info_sub_ = nh_.subscribe(topics::kColorInfo, 1, &ServoNode::OnCameraInfo, this);
  depth_sub_ = nh_.subscribe(topics::kDepthImage, 5, &ServoNode::OnDepth, this);
  joints_sub_ = nh_.subscribe(topics::kJointStates, 10, &ServoNode::OnJointStates, this);
  // Under simulated time, /clock also on this node's own queue: roscpp updates ros::Time on a
  // thread of its own, which a loaded machine can starve while this queue delivers the joint
  // states and tracked points of later frames (docs/controller.md, "Inputs").
  if (ros::Time::isSimTime())
    clock_sub_ = nh_.subscribe(topics::Global(topics::kClock), 10, &ServoNode::OnClock, this);
  points_sub_ = nh_.subscribe(topics::kTrackedPoints, 10, &ServoNode::OnTrackedPoints, this);
  // ur_robot_driver: the speed scaling state controller (root namespace) and the hardware
  // interface's flag for the External Control program.
  speed_scaling_sub_ = nh_.subscribe(topics::kSpeedScaling, 1, &ServoNode::OnSpeedScaling, this);
  program_sub_ = nh_.subscribe(topics::kRobotProgramRunning, 1, &ServoNode::OnProgramRunning, this);
  safety_sub_ = nh_.subscribe(topics::kSafetyMode, 1, &ServoNode::OnSafetyMode, this);
  start_srv_ = nh_.advertiseService(topics::kServoStart, &ServoNode::OnStart, this);
  abort_srv_ = nh_.advertiseService(topics::kServoAbort, &ServoNode::OnAbort, this);
  watchdog_ = nh_.createTimer(ros::Duration(0.1), &ServoNode::OnWatchdog, this);
  depth_wait_timer_ = nh_.createWallTimer(ros::WallDuration(DepthWaitTimerPeriod()),
                                          &ServoNode::OnDepthWaitTimeout, this,
                                          /*oneshot=*/true, /*autostart=*/false);
  ROS_INFO_NAMED(kLogger, "visp_servo: chain %s -> %s, law %s, IK %s, stop at %.3f m",
                 params.base_frame.c_str(), params.camera_frame.c_str(), params.control_law.c_str(),
                 params.ik_solver == IkSolverType::kFast ? "fast" : "paper", params.stop_depth);
}

const DepthImage* ServoNode::DepthFor(const ros::Time& stamp) const {
  const double t = stamp.toSec();
  const DepthImage* best = nullptr;
  double best_gap = controller_.params().depth_stamp_tolerance;
  for (const DepthImage& image : depth_buffer_) {
    const double gap = std::abs(image.stamp - t);
    if (gap <= best_gap) {
      best_gap = gap;
      best = &image;
    }
  }
  return best;
}

double ServoNode::DepthWaitTimerPeriod() const {
  // Under simulated time the timer only warns (OnDepthWaitTimeout).
  return ros::Time::isSimTime() ? kSimDepthWaitWarnAfter
                                : std::max(controller_.params().depth_wait, 1e-3);
}

void ServoNode::OnTrackedPoints(const pruning_msgs::TrackedPoints::ConstPtr& msg) {
  const bool was_waiting = !pending_.empty();
  pending_.push_back(msg);
  ProcessPending(false);
  if (!pending_.empty() && !was_waiting) {  // the oldest waiting message starts the clock
    depth_wait_timer_.stop();
    depth_wait_timer_.setPeriod(ros::WallDuration(DepthWaitTimerPeriod()));
    depth_wait_timer_.start();
  }
}

void ServoNode::ProcessPending(bool force) {
  const double wait = controller_.params().depth_wait;
  while (!pending_.empty()) {
    const pruning_msgs::TrackedPoints::ConstPtr msg = pending_.front();
    // Newer depth frames than the points mean theirs will not come; under simulated time so do
    // newer tracked points (in lockstep the simulator publishes the next frame only after this
    // one was answered or its wait ran out; docs/controller.md, "Inputs").
    const double stamp = msg->header.stamp.toSec();
    const bool depth_passed =
        !depth_buffer_.empty() &&
        depth_buffer_.back().stamp > stamp + controller_.params().depth_stamp_tolerance;
    const bool points_passed = ros::Time::isSimTime() && pending_.size() > 1;
    if (!force && wait > 0.0 && !DepthFor(msg->header.stamp) && !depth_passed && !points_passed)
      break;
    pending_.pop_front();
    RunCycle(*msg);
  }
  if (pending_.empty()) depth_wait_timer_.stop();
}

void ServoNode::OnDepthWaitTimeout(const ros::WallTimerEvent& /*event*/) {
  if (pending_.empty()) return;
  if (ros::Time::isSimTime()) {
    // Never on the wall clock under simulated time: how long a frame's depth takes to arrive
    // depends on the machine's load, and a cycle run without it would change the run.
    ROS_WARN_THROTTLE_NAMED(5.0, kLogger,
                            "visp_servo: still waiting for the depth frame stamped %.3f s "
                            "(simulated time: a cycle waits for its own depth frame, or a newer "
                            "depth or tracked-points message); is "
                            "camera/aligned_depth_to_color/image_raw published?",
                            pending_.front()->header.stamp.toSec());
    return;
  }
  ROS_WARN_THROTTLE_NAMED(2.0, kLogger,
                          "visp_servo: no depth frame with the tracked points' stamp within "
                          "input/depth_wait: running the cycle without depth");
  ProcessPending(true);
}

void ServoNode::RunCycle(const pruning_msgs::TrackedPoints& msg) {
  CycleInput input;
  input.stamp = msg.header.stamp.toSec();
  // The cycle's clock: the newest of ros::Time::now() and the /clock this queue delivered (the
  // simulator publishes a frame's /clock before its images, so it is current here), or the
  // newest joint state's stamp when that is a little ahead: /clock reaches a node on another
  // connection than the joint states and may lag them, which must not change what the cycle does.
  ros::Time now = std::max(ros::Time::now(), latest_clock_);
  if (have_joints_ && joints_stamp_ > now &&
      (joints_stamp_ - now).toSec() <= controller_.params().stale_timeout) {
    now = joints_stamp_;
  }
  input.now = now.toSec();
  input.speed_scaling = speed_scaling_;
  if (controller_.following(input.now)) input.target = FindTarget(msg, controller_.target_id());
  input.have_joints = have_joints_;
  input.q = q_;
  input.joints_stamp = joints_stamp_.toSec();
  input.have_joints_at_image = joint_history_.At(input.stamp, &input.q_at_image);
  input.depth = DepthFor(msg.header.stamp);
  const Phase before = controller_.phase();
  const CycleOutput output = controller_.Step(input);
  if (output.command != CommandKind::kNone) {
    command_pub_.publish(ToJointTrajectory(arm_->joint_names(), output,
                                           controller_.params().control_period, speed_scaling_));
  }
  PublishState(output, msg.header.stamp);
  if (output.phase != before) {
    ROS_INFO_NAMED(kLogger, "visp_servo: %s -> %s (%s)", ToString(before).c_str(),
                   ToString(output.phase).c_str(), output.reason.c_str());
  } else if (controller_.running() && !output.moved) {
    ROS_WARN_THROTTLE_NAMED(1.0, kLogger, "visp_servo: holding: %s", output.reason.c_str());
  }
}

void ServoNode::PublishState(const CycleOutput& output, const ros::Time& stamp) {
  state_pub_.publish(
      ToServoState(output, stamp, controller_.target_id(), controller_.law(), arm_->joint_names()));
}

void ServoNode::OnDepth(const sensor_msgs::Image::ConstPtr& msg) {
  DepthImage depth;
  std::string error;
  if (!FromDepthImage(*msg, controller_.params().depth_unit, &depth, &error)) {
    ROS_WARN_THROTTLE_NAMED(2.0, kLogger, "visp_servo: depth image ignored: %s", error.c_str());
    return;
  }
  depth_buffer_.push_back(std::move(depth));
  while (static_cast<int>(depth_buffer_.size()) > controller_.params().depth_buffer_size) {
    depth_buffer_.pop_front();
  }
  ProcessPending(false);
}

void ServoNode::OnCameraInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
  std::string error;
  std::optional<CameraIntrinsics> intrinsics = FromCameraInfo(*msg, &error);
  if (!intrinsics) {
    ROS_WARN_THROTTLE_NAMED(2.0, kLogger, "visp_servo: camera_info ignored: %s", error.c_str());
    return;
  }
  intrinsics_ = intrinsics;
}

void ServoNode::OnClock(const rosgraph_msgs::Clock::ConstPtr& msg) {
  latest_clock_ = std::max(latest_clock_, msg->clock);
}

void ServoNode::OnJointStates(const sensor_msgs::JointState::ConstPtr& msg) {
  Vector6d q;
  std::string error;
  if (!JointPositionsByName(*msg, arm_->joint_names(), &q, &error)) {
    ROS_WARN_THROTTLE_NAMED(2.0, kLogger, "visp_servo: joint_states ignored: %s", error.c_str());
    return;
  }
  q_ = q;
  joints_stamp_ = msg->header.stamp;
  have_joints_ = true;
  joint_history_.Add(joints_stamp_.toSec(), q);
}

void ServoNode::OnSpeedScaling(const std_msgs::Float64::ConstPtr& msg) {
  if (!(msg->data >= 0.0 && msg->data <= 1.0)) {
    ROS_WARN_THROTTLE_NAMED(
        2.0, kLogger, "visp_servo: speed_scaling_factor %g not in [0, 1]: ignored", msg->data);
    return;
  }
  speed_scaling_ = msg->data;
}

void ServoNode::OnProgramRunning(const std_msgs::Bool::ConstPtr& msg) {
  program_running_ = msg->data;
  if (!program_running_ &&
      controller_.Fault(
          "the robot program stopped (ur_hardware_interface/robot_program_running)")) {
    ROS_ERROR_NAMED(kLogger, "visp_servo: FAULT: %s", controller_.reason().c_str());
  }
}

void ServoNode::OnSafetyMode(const topic_tools::ShapeShifter::ConstPtr& msg) {
  if (msg->getDataType() != "ur_dashboard_msgs/SafetyMode" || msg->size() != 1) {
    ROS_WARN_THROTTLE_NAMED(5.0, kLogger,
                            "visp_servo: ur_hardware_interface/safety_mode is a %s of %u bytes, "
                            "not a ur_dashboard_msgs/SafetyMode: ignored",
                            msg->getDataType().c_str(), msg->size());
    return;
  }
  uint8_t mode = 0;
  ros::serialization::OStream stream(&mode, 1);
  msg->write(stream);
  safety_problem_ = SafetyModeAllowsMotion(mode) ? "" : "safety mode " + SafetyModeName(mode);
  if (!safety_problem_.empty() &&
      controller_.Fault(safety_problem_ + " (ur_hardware_interface/safety_mode)")) {
    ROS_ERROR_NAMED(kLogger, "visp_servo: FAULT: %s", controller_.reason().c_str());
  }
}

bool ServoNode::OnStart(pruning_msgs::StartServo::Request& request,
                        pruning_msgs::StartServo::Response& response) {
  std::optional<std::string> law;
  if (!request.control_law.empty()) {
    if (!IsControlLaw(request.control_law)) {
      response.success = false;
      response.message =
          "unknown control_law '" + request.control_law + "' (" + ControlLawNameList() + ")";
      return true;
    }
    law = request.control_law;
  }
  if (!have_joints_) {
    response.success = false;
    response.message = "no joint_states received yet: cannot start";
    return true;
  }
  if (!program_running_) {
    response.success = false;
    response.message =
        "the robot program is not running (ur_hardware_interface/robot_program_running): cannot "
        "start";
    return true;
  }
  if (!safety_problem_.empty()) {
    response.success = false;
    response.message = safety_problem_ + " (ur_hardware_interface/safety_mode): cannot start";
    return true;
  }
  response.success = controller_.Start(request.target_id, law, intrinsics_,
                                       ros::Time::now().toSec(), &response.message);
  ROS_INFO_NAMED(kLogger, "visp_servo: start target %u: %s", request.target_id,
                 response.message.c_str());
  return true;
}

bool ServoNode::OnAbort(pruning_msgs::AbortServo::Request& request,
                        pruning_msgs::AbortServo::Response& response) {
  controller_.Abort(request.reason);
  response.success = true;
  response.message = controller_.reason();
  ROS_INFO_NAMED(kLogger, "visp_servo: %s", response.message.c_str());
  return true;
}

void ServoNode::OnWatchdog(const ros::TimerEvent& /*event*/) {
  const ros::Time now = ros::Time::now();
  if (controller_.Watchdog(now.toSec())) {
    ROS_ERROR_NAMED(kLogger, "visp_servo: FAULT: %s", controller_.reason().c_str());
    CycleOutput output;
    output.phase = controller_.phase();
    output.reason = controller_.reason();
    PublishState(output, now);
  }
}

}  // namespace pruning_visp_servo
