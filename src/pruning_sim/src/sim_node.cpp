#include "pruning_sim/sim_node.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include <pruning_msgs/Contacts.h>
#include <pruning_msgs/PruningPoints.h>
#include <pruning_msgs/SimStatus.h>
#include <ros/callback_queue.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/JointState.h>

#include "pruning_description/topics.h"
#include "pruning_sim/msg_conversion.h"

namespace pruning_sim {

namespace topics = pruning_description::topics;
using pruning_description::topics::Global;

void LoadConfig(const ros::NodeHandle& pnh, NodeConfig* node, SimConfig* sim) {
  XmlRpc::XmlRpcValue tree;  // stays empty (all defaults) when the node has no parameters
  ros::param::get(pnh.getNamespace(), tree);
  pruning_description::ParamReader reader(tree, kSimConfigFile);
  ReadSimParams(&reader, node, sim);
  const std::vector<std::string>& errors = reader.errors();
  if (errors.empty()) return;
  std::string message;
  for (const std::string& error : errors) message += "\n  " + error;
  throw std::invalid_argument(std::to_string(errors.size()) + " bad parameter(s):" + message);
}

SimNode::SimNode(ros::NodeHandle nh, const NodeConfig& node_config, const SimConfig& sim_config,
                 const std::string& urdf_xml)
    : nh_(nh), config_(node_config), sim_(new Simulator(sim_config, urdf_xml)) {
  // The topics a trial's bag records keep a long queue: a recorder that falls behind on a
  // loaded machine (the lockstep waits for the servo, not for it) gets every message late
  // rather than some never (docs/evaluation.md, "Nothing dropped").
  constexpr uint32_t kRecordedQueue = 1000;
  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>(Global(topics::kClock), 10);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>(Global(topics::kJointStates), kRecordedQueue);
  color_pub_ = nh_.advertise<sensor_msgs::Image>(Global(topics::kColorImage), 2);
  color_info_pub_ =
      nh_.advertise<sensor_msgs::CameraInfo>(Global(topics::kColorInfo), kRecordedQueue);
  depth_pub_ = nh_.advertise<sensor_msgs::Image>(Global(topics::kDepthImage), 2);
  depth_info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>(Global(topics::kDepthInfo), 2);
  points_pub_ =
      nh_.advertise<pruning_msgs::PruningPoints>(Global(topics::kSimPruningPoints), 1, true);
  contacts_pub_ =
      nh_.advertise<pruning_msgs::Contacts>(Global(topics::kSimContacts), kRecordedQueue);
  status_pub_ = nh_.advertise<pruning_msgs::SimStatus>(Global(topics::kSimStatus), kRecordedQueue);
  ground_truth_pub_ =
      nh_.advertise<pruning_msgs::GroundTruth>(Global(topics::kSimGroundTruth), kRecordedQueue);
  // As ur_robot_driver: the speed scaling state controller publishes in the root namespace,
  // the hardware interface whether the robot program runs (latched).
  speed_scaling_pub_ = nh_.advertise<std_msgs::Float64>(Global(topics::kSpeedScaling), 10);
  program_running_pub_ =
      nh_.advertise<std_msgs::Bool>(Global(topics::kRobotProgramRunning), 1, true);
  command_sub_ = nh_.subscribe(Global(topics::kJointTrajectoryCommand), 10, &SimNode::OnCommand,
                               this, ros::TransportHints().tcpNoDelay());
  answer_sub_ = nh_.subscribe(config_.answer_topic, 10, &SimNode::OnAnswer, this,
                              ros::TransportHints().tcpNoDelay());
  // The pendant's speed slider and its play / stop buttons, for tests and experiments.
  speed_scaling_sub_ =
      nh_.subscribe(Global(topics::kSimSetSpeedScaling), 1, &SimNode::OnSpeedScaling, this);
  program_running_sub_ = nh_.subscribe(Global(topics::kSimSetRobotProgramRunning), 1,
                                       &SimNode::OnProgramRunning, this);
  reset_srv_ = nh_.advertiseService(Global(topics::kSimReset), &SimNode::OnReset, this);
  list_srv_ = nh_.advertiseService(Global(topics::kSimListPruningPoints), &SimNode::OnList, this);
  resume_srv_ = nh_.advertiseService(Global(topics::kSimResume), &SimNode::OnResume, this);
  occluder_srv_ =
      nh_.advertiseService(Global(topics::kSimPlaceOccluder), &SimNode::OnPlaceOccluder, this);
  cut_srv_ = nh_.advertiseService(Global(topics::kSimCutBranch), &SimNode::OnCutBranch, this);
  ROS_INFO_STREAM_NAMED("pruning_sim", "pruning_sim: " << sim_->renderer().Description() << ", "
                                                       << sim_->renderer().triangle_count()
                                                       << " triangles, mode " << config_.mode
                                                       << ", camera latency "
                                                       << config_.camera_latency << " s");
  std_msgs::Bool running;
  running.data = program_running_;
  program_running_pub_.publish(running);
  PublishPruningPoints();
}

void SimNode::PublishPruningPoints() {
  pruning_msgs::PruningPoints msg;
  msg.header.stamp = Stamp(sim_->time());
  msg.header.frame_id = "world";
  for (const PruningPointGt& p : sim_->orchard().pruning_points)
    msg.points.push_back(ToPruningPoint(p));
  points_pub_.publish(msg);
}

void SimNode::Capture() {
  sim_->Render(&render_, &depth_counts_);
  PendingFrame frame;
  frame.frame = sim_->frame();
  frame.publish_time = sim_->time() + config_.camera_latency;
  const ros::Time stamp = Stamp(sim_->time());  // the capture time, as realsense2_camera stamps
  const CameraIntrinsics& cam = sim_->config().camera;
  frame.info = ToCameraInfo(cam, stamp, config_.camera_frame);
  frame.depth = ToDepthImage(depth_counts_, cam, stamp, config_.camera_frame);
  frame.color = ToColorImage(render_.rgb, cam, stamp, config_.camera_frame);
  frame.capture = sim_->last_capture();
  pending_.push_back(std::move(frame));
}

void SimNode::Publish(PendingFrame&& frame) {
  const ros::Time now = Stamp(sim_->time());
  rosgraph_msgs::Clock clock;
  clock.clock = now;
  clock_pub_.publish(clock);
  last_frame_stamp_ = frame.color.header.stamp;
  const int64_t occluded = sim_->occluded_point_id();
  const bool occluded_visible =
      occluded >= 0 && sim_->PointVisible(frame.capture, static_cast<uint32_t>(occluded));
  ground_truth_pub_.publish(
      ToGroundTruth(frame.capture, sim_->MovingPruningPoints(frame.capture.trial_time), occluded,
                    occluded_visible, frame.frame, frame.color.header.stamp));
  published_capture_ = std::move(frame.capture);  // 1.2 MB of depth: moved, not copied
  // The driver's joint states are fresh (500 Hz): the arm as it is now, not at the capture.
  joint_pub_.publish(ToJointState(pruning_description::ArmJointNames(),
                                  sim_->controller().position(), sim_->controller().velocity(),
                                  now));
  std_msgs::Float64 scaling;
  scaling.data = sim_->controller().speed_scaling();
  speed_scaling_pub_.publish(scaling);
  // Answers to this frame are awaited from here on (they may come before the images are
  // out of the publishers' queues).
  awaited_stamp_ = frame.color.header.stamp;
  answer_seen_ = answer_needs_command_ = false;
  commands_since_publish_ = 0;
  color_info_pub_.publish(frame.info);
  depth_info_pub_.publish(frame.info);
  depth_pub_.publish(frame.depth);
  color_pub_.publish(frame.color);
  contacts_pub_.publish(ToContacts(sim_->contacts(), now));
  if (!sim_->contacts().empty()) {
    ROS_WARN_STREAM_THROTTLE_NAMED(2.0, "pruning_sim",
                                   "contact: " << sim_->contacts().front().robot_link << " touches "
                                               << sim_->contacts().front().world_object);
  }
  const ExecutorCounters& c = sim_->controller().counters();
  pruning_msgs::SimStatus status;
  status.header.stamp = frame.color.header.stamp;
  status.header.frame_id = "world";
  status.frame = frame.frame;
  status.mode = config_.mode;
  status.missed_commands = missed_;
  status.seed = sim_->seed();
  status.camera_latency = config_.camera_latency;
  status.speed_scaling = sim_->controller().speed_scaling();
  status.robot_program_running = program_running_;
  status.trajectories_accepted = static_cast<uint32_t>(c.trajectories_accepted);
  status.trajectories_dropped = static_cast<uint32_t>(c.trajectories_dropped);
  status.trajectories_rejected = static_cast<uint32_t>(c.trajectories_rejected);
  status.points_dropped = static_cast<uint32_t>(c.points_dropped);
  status.points_beyond_limits = static_cast<uint32_t>(c.points_beyond_limits);
  const uint64_t ticks = c.ticks - std::min(c.ticks, ticks_at_last_publish_);
  const uint64_t moving =
      c.ticks_setpoint_moving - std::min(c.ticks_setpoint_moving, moving_ticks_at_last_publish_);
  status.setpoint_moving_fraction = ticks ? static_cast<double>(moving) / ticks : 0.0;
  status.max_setpoint_acceleration = c.max_setpoint_acceleration;
  ticks_at_last_publish_ = c.ticks;
  moving_ticks_at_last_publish_ = c.ticks_setpoint_moving;
  status_pub_.publish(status);
}

void SimNode::OnCommand(const trajectory_msgs::JointTrajectory::ConstPtr& msg) {
  ++commands_since_publish_;
  if (config_.mode == "realtime") {  // arrives now, but never past the next frame event
    sim_->AdvanceTo(std::max(sim_->time(), std::min(RealtimeNow(), NextEventTime())));
  }
  if (!program_running_) {
    ROS_WARN_STREAM_THROTTLE_NAMED(1.0, "pruning_sim",
                                   "ignoring command: the robot program is not running");
    return;
  }
  if (!msg->header.stamp.isZero() && msg->header.stamp <= reset_stamp_) {
    // Sent before the last /sim/reset (a simulator-only event): it answers the old world.
    ROS_WARN_STREAM_THROTTLE_NAMED(
        1.0, "pruning_sim",
        "ignoring command stamped " << msg->header.stamp << ", before the last reset");
    return;
  }
  TrajectoryCommand command;
  std::string error;
  if (!TrajectoryFromMsg(*msg, pruning_description::ArmJointNames(), &command, &error)) {
    ROS_WARN_STREAM_THROTTLE_NAMED(1.0, "pruning_sim", "ignoring command: " << error);
    return;
  }
  const CommandVerdict verdict = sim_->ReceiveTrajectory(command, &error);
  if (verdict == CommandVerdict::kRejected || verdict == CommandVerdict::kDroppedAll ||
      (verdict == CommandVerdict::kAccepted && error != "accepted")) {
    ROS_WARN_STREAM_THROTTLE_NAMED(1.0, "pruning_sim", "command: " << error);
  }
}

void SimNode::OnAnswer(const pruning_msgs::ServoState::ConstPtr& msg) {
  if (msg->header.stamp != awaited_stamp_) return;
  answer_seen_ = true;
  answer_needs_command_ = msg->command_sent;
}

void SimNode::OnSpeedScaling(const std_msgs::Float64::ConstPtr& msg) {
  if (!(msg->data >= 0.0 && msg->data <= 1.0)) {
    ROS_WARN_STREAM_NAMED("pruning_sim",
                          "/sim/set_speed_scaling: " << msg->data << " is not in [0, 1]: ignored");
    return;
  }
  sim_->SetSpeedScaling(msg->data);
}

void SimNode::OnProgramRunning(const std_msgs::Bool::ConstPtr& msg) {
  program_running_ = msg->data;
  if (!program_running_) {  // the driver's controllers stop: the arm holds where it is
    std::string unused;
    sim_->ReceiveTrajectory(TrajectoryCommand(), &unused);
  }
  program_running_pub_.publish(*msg);
}

bool SimNode::OnReset(pruning_msgs::ResetSim::Request& req, pruning_msgs::ResetSim::Response& res) {
  Eigen::VectorXd q = sim_->config().start_q;
  std::string error;
  if ((!req.joint_names.empty() || !req.joint_positions.empty()) &&
      !JointPositionsByName(req.joint_names, req.joint_positions,
                            pruning_description::ArmJointNames(), q, &q, &error)) {
    res.success = false;
    res.message = "reset refused: " + error;
    return true;
  }
  const std::string outside = sim_->controller().CheckPositionLimits(q);
  if (!outside.empty()) {  // a start pose the arm cannot take: nothing moves
    res.success = false;
    res.message = "reset refused: start pose: " + outside;
    return true;
  }
  if (req.start_time != 0.0 && !(req.start_time > sim_->time())) {
    res.success = false;
    res.message = "reset refused: start_time " + std::to_string(req.start_time) +
                  " s is not after the current time " + std::to_string(sim_->time()) + " s";
    return true;
  }
  if (req.keep_world && req.seed != sim_->seed()) {
    res.success = false;
    res.message = "reset refused: keep_world keeps world seed " + std::to_string(sim_->seed()) +
                  ", not seed " + std::to_string(req.seed);
    return true;
  }
  sim_->Reset(req.seed, q, req.start_time, req.keep_world);
  reset_stamp_ = Stamp(sim_->time());
  pause_after_ = req.pause_after_frames;
  published_since_reset_ = 0;
  paused_ = false;
  res.first_frame = sim_->frame() + 1;
  res.joint_names = pruning_description::ArmJointNames();
  res.joint_positions.assign(q.data(), q.data() + q.size());
  pending_.clear();  // frames of the old world are never published
  world_changed_ = true;
  ticks_at_last_publish_ = moving_ticks_at_last_publish_ = 0;
  PublishPruningPoints();
  res.success = true;
  res.message = std::string(req.keep_world ? "kept world seed " : "world seed ") +
                std::to_string(req.seed) + " with " +
                std::to_string(sim_->orchard().pruning_points.size()) + " pruning points; " +
                DescribeLight(sim_->light());
  ROS_INFO_STREAM_NAMED("pruning_sim", "pruning_sim: " << res.message);
  return true;
}

bool SimNode::OnResume(std_srvs::Trigger::Request& /*req*/, std_srvs::Trigger::Response& res) {
  res.success = paused_ || pause_after_ > 0;
  res.message =
      paused_ ? "resumed" : (pause_after_ > 0 ? "resumed before the pause" : "not paused");
  paused_ = false;
  pause_after_ = 0;
  wall_start_ = ros::WallTime::now();  // realtime: the wall clock runs on from here
  sim_start_ = sim_->time();
  return true;
}

bool SimNode::OnPlaceOccluder(pruning_msgs::PlaceOccluder::Request& req,
                              pruning_msgs::PlaceOccluder::Response& res) {
  res.success = sim_->PlaceOccluderCrossing(req.target_id, &res.message);
  if (res.success) {
    res.crossing_time = sim_->occluder_crossing_time();
    res.message = "the occluder crosses in front of point " + std::to_string(req.target_id) +
                  " at trial time " + std::to_string(res.crossing_time) + " s";
  }
  return true;
}

bool SimNode::OnCutBranch(pruning_msgs::CutBranch::Request& req,
                          pruning_msgs::CutBranch::Response& res) {
  CutResult cut;
  res.success = sim_->CutAtPruningPoint(req.pruning_point_id, &cut, &res.message);
  if (!res.success) {
    ROS_ERROR_STREAM_NAMED("pruning_sim", "pruning_sim: cut refused: " << res.message);
    return true;
  }
  res.branch_id = cut.branch_id;
  res.removed_branches = cut.removed_branches;
  res.removed_points = cut.removed_points;
  res.removed_length = cut.removed_length;
  res.message = "cut at pruning point " + std::to_string(req.pruning_point_id) + ": " +
                std::to_string(cut.removed_length) + " m of branch " +
                std::to_string(cut.branch_id) + " and " +
                std::to_string(cut.removed_branches.size()) + " sub-branches removed";
  ROS_INFO_STREAM_NAMED("pruning_sim", "pruning_sim: " << res.message);
  // Frames captured before the cut (still in the camera's latency) show the branch, as a real
  // camera's would; the next capture is the first without it.
  PublishPruningPoints();
  return true;
}

bool SimNode::OnList(pruning_msgs::ListPruningPoints::Request& req,
                     pruning_msgs::ListPruningPoints::Response& res) {
  pruning_sim::ApproachOrientation orientation;
  orientation.turn_blade = req.turn_blade;
  orientation.cut_angle = req.cut_angle;
  for (const PruningPointView& v : sim_->ProjectPruningPoints(published_capture_, orientation)) {
    if (req.only_visible && !v.visible) continue;
    res.points.push_back(ToPruningPoint(v));
  }
  res.stamp = last_frame_stamp_;
  return true;
}

double SimNode::RealtimeNow() const {
  return sim_start_ + (ros::WallTime::now() - wall_start_).toSec();
}

void SimNode::WaitForAnswer(uint64_t frame) {
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(config_.lockstep_timeout);
  auto answered = [this] {
    return answer_seen_ && (!answer_needs_command_ || commands_since_publish_ > 0);
  };
  while (ros::ok() && !answered() && !world_changed_ && ros::WallTime::now() < deadline) {
    queue->callAvailable(ros::WallDuration(0.0005));
  }
  if (!answered() && !world_changed_ && ros::ok()) {
    ++missed_;
    ROS_WARN_STREAM_THROTTLE_NAMED(
        5.0, "pruning_sim",
        "lockstep: no answer on " << config_.answer_topic << " to frame " << frame << " within "
                                  << config_.lockstep_timeout << " s (" << missed_ << " missed)");
  }
}

double SimNode::NextEventTime() const {
  const double next_capture = sim_->capture_time(sim_->frame() + 1);
  return pending_.empty() ? next_capture : std::min(next_capture, pending_.front().publish_time);
}

void SimNode::Run() {
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  const bool lockstep = config_.mode == "lockstep";
  wall_start_ = ros::WallTime::now();
  sim_start_ = sim_->time();
  Capture();
  // Events in time order: the next capture (every period) and the oldest pending publish
  // (capture + latency). Lockstep waits for the answer after each publish; realtime sleeps
  // until each event's time.
  while (ros::ok()) {
    world_changed_ = false;
    if (paused_) {  // after a reset's pause_after_frames frames, until /sim/resume
      queue->callAvailable(ros::WallDuration(0.002));
      continue;
    }
    const double event_time = NextEventTime();
    const bool capture_first =
        pending_.empty() || event_time < pending_.front().publish_time - 1e-9;
    if (!lockstep) {
      while (ros::ok() && RealtimeNow() < event_time) {
        queue->callAvailable(
            ros::WallDuration(std::min(0.002, std::max(0.0, event_time - RealtimeNow()))));
      }
    }
    if (world_changed_) continue;  // a reset during the wait: the events start again
    if (capture_first) {
      sim_->Step();
      Capture();
      continue;
    }
    sim_->AdvanceTo(event_time);
    PendingFrame frame = std::move(pending_.front());
    pending_.pop_front();
    const uint64_t published = frame.frame;
    Publish(std::move(frame));
    ++published_since_reset_;
    if (lockstep)
      WaitForAnswer(published);
    else
      queue->callAvailable(ros::WallDuration(0.0));
    if (pause_after_ > 0 && published_since_reset_ >= pause_after_ && !world_changed_)
      paused_ = true;
  }
}

}  // namespace pruning_sim
