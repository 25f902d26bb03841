#include "pruning_sim/sim_node.h"

#include <cmath>
#include <set>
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

#include "pruning_sim/msg_conversion.h"

namespace pruning_sim {
namespace {

const char* kConfigFile = "pruning_sim.yaml";

// Reads the node's private parameters (pruning_sim.yaml, and the camera and joint-limit files
// of pruning_description loaded under ~camera and ~joint_limits) the way every node of the
// stack does: each key read is recorded, every problem is collected ("~key (file): what"),
// and keys nobody reads are refused.
class ParamReader {
 public:
  explicit ParamReader(const ros::NodeHandle& pnh) : pnh_(pnh) {}

  // An optional parameter; a present key of the wrong type is an error.
  template <typename T>
  void Get(const std::string& key, T* value) {
    known_.insert(key);
    if (pnh_.hasParam(key) && !pnh_.getParam(key, *value)) Bad(key, "has the wrong type");
  }

  void GetDouble(const std::string& key, double* value) {
    known_.insert(key);
    if (!pnh_.hasParam(key)) return;
    XmlRpc::XmlRpcValue v;
    pnh_.getParam(key, v);
    if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble)
      *value = static_cast<double>(v);
    else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt)
      *value = static_cast<int>(v);
    else
      Bad(key, "must be a number");
  }

  void GetVector3(const std::string& key, Eigen::Vector3d* value) {
    known_.insert(key);
    if (!pnh_.hasParam(key)) return;
    std::vector<double> v;
    if (!pnh_.getParam(key, v) || v.size() != 3) {
      Bad(key, "must be a list of 3 numbers");
      return;
    }
    *value = Eigen::Vector3d(v[0], v[1], v[2]);
  }

  void GetFloat3(const std::string& key, Eigen::Vector3f* value) {
    Eigen::Vector3d v = value->cast<double>();
    GetVector3(key, &v);
    *value = v.cast<float>();
  }

  // A parameter that must be there; false (and an error) when it is not.
  bool Require(const std::string& key, const std::string& what) {
    known_.insert(key);
    if (pnh_.hasParam(key)) return true;
    Bad(key, what);
    return false;
  }

  // A key of a shared file that this node does not use (e.g. the camera's distortion).
  void Accept(const std::string& key) { known_.insert(key); }

  void Bad(const std::string& key, const std::string& what) {
    errors_.push_back("~" + key + " (" + kConfigFile + "): " + what);
  }

  // Every private parameter that no Get, Require or Accept named.
  void CheckUnknownKeys() {
    std::vector<std::string> names;
    if (!ros::param::getParamNames(names)) return;
    const std::string prefix = pnh_.getNamespace() + "/";
    for (const std::string& name : names) {
      if (name.compare(0, prefix.size(), prefix) != 0) continue;
      const std::string key = name.substr(prefix.size());
      if (known_.count(key) == 0) Bad(key, "unknown parameter (misspelt?)");
    }
  }

  const std::vector<std::string>& errors() const { return errors_; }

 private:
  const ros::NodeHandle& pnh_;
  std::set<std::string> known_;
  std::vector<std::string> errors_;
};

}  // namespace

void LoadConfig(const ros::NodeHandle& pnh, NodeConfig* node, SimConfig* sim) {
  ParamReader r(pnh);
  r.Get("mode", &node->mode);
  if (node->mode != "lockstep" && node->mode != "realtime")
    r.Bad("mode", "must be lockstep | realtime, got " + node->mode);
  r.GetDouble("lockstep_timeout", &node->lockstep_timeout);
  if (!(node->lockstep_timeout > 0))
    r.Bad("lockstep_timeout", "must be > 0 s, got " + std::to_string(node->lockstep_timeout));
  r.Get("lockstep_answer_topic", &node->answer_topic);
  if (node->answer_topic.empty()) r.Bad("lockstep_answer_topic", "must name a topic");
  r.GetDouble("camera_latency", &node->camera_latency);
  if (!(node->camera_latency >= 0.0 && node->camera_latency <= 0.5)) {
    r.Bad("camera_latency", "must be in [0, 0.5] s, got " + std::to_string(node->camera_latency));
  }
  int seed = static_cast<int>(sim->seed);
  r.Get("seed", &seed);
  if (seed < 0) r.Bad("seed", "must be >= 0, got " + std::to_string(seed));
  sim->seed = static_cast<uint32_t>(seed);

  const std::vector<std::string>& names = pruning_description::ArmJointNames();
  if (r.Require("start_joint_positions", "is required (a map joint name -> rad)")) {
    for (size_t i = 0; i < names.size(); ++i) {
      const std::string key = "start_joint_positions/" + names[i];
      if (r.Require(key, "is missing")) r.GetDouble(key, &sim->start_q[static_cast<int>(i)]);
    }
  }

  // Camera: ~camera is pruning_description/config/d435_640x480.yaml.
  r.Require("camera/fx", "missing: load d435_640x480.yaml into ~camera");
  r.Accept("camera/distortion_model");  // the simulated camera is distortion-free
  r.Accept("camera/distortion");
  r.Get("camera/image_width", &sim->camera.width);
  r.Get("camera/image_height", &sim->camera.height);
  r.GetDouble("camera/fx", &sim->camera.fx);
  r.GetDouble("camera/fy", &sim->camera.fy);
  r.GetDouble("camera/cx", &sim->camera.cx);
  r.GetDouble("camera/cy", &sim->camera.cy);
  double frame_rate = 1.0 / sim->dt;
  r.GetDouble("camera/frame_rate", &frame_rate);
  if (!(frame_rate > 0)) r.Bad("camera/frame_rate", "must be > 0");
  sim->dt = 1.0 / frame_rate;
  r.GetDouble("camera/depth/min_z", &sim->depth.min_z);
  r.GetDouble("camera/depth/max_z", &sim->depth.max_z);
  r.GetDouble("camera/depth/baseline", &sim->depth.baseline);
  r.GetDouble("camera/depth/subpixel", &sim->depth.subpixel);
  r.GetDouble("camera/depth/noise_factor", &sim->depth.noise_factor);
  r.GetDouble("camera/depth/depth_unit", &sim->depth.depth_unit);

  // Joint limits: ~joint_limits is pruning_description/config/ur5e_joint_limits.yaml.
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string base = "joint_limits/joints/" + names[i] + "/";
    r.Require(base + "max_velocity", "missing: load ur5e_joint_limits.yaml into ~joint_limits");
    r.Accept(base + "max_effort");  // the simulated arm is position-controlled
    JointLimit& l = sim->joint_limits[i];
    r.GetDouble(base + "min_position", &l.min_position);
    r.GetDouble(base + "max_position", &l.max_position);
    r.GetDouble(base + "max_velocity", &l.max_velocity);
    r.GetDouble(base + "max_acceleration", &l.max_acceleration);
  }
  r.GetDouble("controller/velocity_scale", &sim->velocity_scale);
  r.GetDouble("controller/acceleration_scale", &sim->acceleration_scale);
  r.GetDouble("controller/servoj_lookahead_time", &sim->joint_servo.lookahead_time);
  r.GetDouble("controller/servoj_gain", &sim->joint_servo.gain);
  r.GetDouble("controller/speed_scaling", &sim->speed_scaling);

  OrchardParams& o = sim->orchard;
  r.Get("orchard/num_trees", &o.num_trees);
  r.GetDouble("orchard/row_y", &o.row_y);
  r.GetDouble("orchard/center_x", &o.center_x);
  r.GetDouble("orchard/spacing_min", &o.spacing_min);
  r.GetDouble("orchard/spacing_max", &o.spacing_max);
  r.GetDouble("orchard/leader_height_min", &o.leader_height_min);
  r.GetDouble("orchard/leader_height_max", &o.leader_height_max);
  r.GetDouble("orchard/leader_base_diameter", &o.leader_base_diameter);
  r.GetDouble("orchard/leader_top_diameter", &o.leader_top_diameter);
  r.GetDouble("orchard/first_lateral_min", &o.first_lateral_min);
  r.GetDouble("orchard/first_lateral_max", &o.first_lateral_max);
  r.GetDouble("orchard/lateral_gap_min", &o.lateral_gap_min);
  r.GetDouble("orchard/lateral_gap_max", &o.lateral_gap_max);
  r.GetDouble("orchard/lateral_diameter_min", &o.lateral_diameter_min);
  r.GetDouble("orchard/lateral_diameter_max", &o.lateral_diameter_max);
  r.GetDouble("orchard/lateral_length_min", &o.lateral_length_min);
  r.GetDouble("orchard/lateral_length_max", &o.lateral_length_max);
  r.GetDouble("orchard/along_row_fraction", &o.along_row_fraction);
  r.Get("orchard/max_sub_branches", &o.max_sub_branches);
  r.GetDouble("orchard/stub_length", &o.stub_length);
  r.Get("orchard/num_wires", &o.num_wires);
  r.GetDouble("orchard/wire_low", &o.wire_low);
  r.GetDouble("orchard/wire_high", &o.wire_high);
  r.GetDouble("orchard/wire_diameter", &o.wire_diameter);
  r.GetDouble("orchard/wire_offset_y", &o.wire_offset_y);
  r.Get("orchard/trees_per_post", &o.trees_per_post);
  r.GetDouble("orchard/post_diameter", &o.post_diameter);
  r.GetDouble("orchard/post_height", &o.post_height);
  r.Get("orchard/tube_sides", &o.tube_sides);

  r.GetDouble("wind/amplitude", &sim->wind.amplitude);
  r.GetDouble("wind/frequency", &sim->wind.frequency);
  OccluderParams& oc = sim->occluder;
  r.Get("occluder/enabled", &oc.enabled);
  r.GetDouble("occluder/y", &oc.y);
  r.GetDouble("occluder/x_center", &oc.x_center);
  r.GetDouble("occluder/z_center", &oc.z_center);
  r.GetDouble("occluder/length", &oc.length);
  r.GetDouble("occluder/diameter", &oc.diameter);
  r.GetDouble("occluder/tilt", &oc.tilt);
  r.GetDouble("occluder/sweep", &oc.sweep);
  r.GetDouble("occluder/period", &oc.period);
  CalibrationBoardParams& board = sim->calibration_board;
  r.Get("calibration_board/enabled", &board.enabled);
  r.Get("calibration_board/inner_columns", &board.inner_columns);
  r.Get("calibration_board/inner_rows", &board.inner_rows);
  r.GetDouble("calibration_board/square", &board.square);
  r.GetVector3("calibration_board/xyz", &board.xyz);
  r.GetVector3("calibration_board/rpy", &board.rpy);
  r.GetDouble("approach/corridor_radius", &sim->approach.corridor_radius);
  r.GetDouble("approach/end_margin", &sim->approach.end_margin);
  r.Get("approach/centring_samples", &sim->approach.centring_samples);
  r.GetDouble("approach/stop_depth", &sim->approach.stop_depth);
  r.Get("approach/advance_samples", &sim->approach.advance_samples);
  r.Get("approach/shear_links", &sim->approach.shear_links);

  r.Get("renderer/egl_device", &sim->renderer.egl_device);
  r.GetDouble("renderer/near_clip", &sim->renderer.near_clip);
  r.GetDouble("renderer/far_clip", &sim->renderer.far_clip);
  r.GetFloat3("renderer/sky_color", &sim->renderer.sky_color);
  r.Get("contacts/excluded_links", &sim->contact_excluded_links);

  r.Accept("urdf_path");  // read by pruning_sim_node's main
  r.CheckUnknownKeys();
  // Every problem at once: what could not be read, then what the simulator refuses.
  std::vector<std::string> errors = r.errors();
  for (const std::string& error : SimConfigErrors(*sim)) {
    const size_t colon = error.find(": ");
    errors.push_back("~" + error.substr(0, colon) + " (" + kConfigFile + ")" + error.substr(colon));
  }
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
  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>("/joint_states", kRecordedQueue);
  color_pub_ = nh_.advertise<sensor_msgs::Image>("/camera/color/image_raw", 2);
  color_info_pub_ =
      nh_.advertise<sensor_msgs::CameraInfo>("/camera/color/camera_info", kRecordedQueue);
  depth_pub_ = nh_.advertise<sensor_msgs::Image>("/camera/aligned_depth_to_color/image_raw", 2);
  depth_info_pub_ =
      nh_.advertise<sensor_msgs::CameraInfo>("/camera/aligned_depth_to_color/camera_info", 2);
  points_pub_ = nh_.advertise<pruning_msgs::PruningPoints>("/sim/pruning_points", 1, true);
  contacts_pub_ = nh_.advertise<pruning_msgs::Contacts>("/sim/contacts", kRecordedQueue);
  status_pub_ = nh_.advertise<pruning_msgs::SimStatus>("/sim/status", kRecordedQueue);
  ground_truth_pub_ = nh_.advertise<pruning_msgs::GroundTruth>("/sim/ground_truth", kRecordedQueue);
  // As ur_robot_driver: the speed scaling state controller publishes in the root namespace,
  // the hardware interface whether the robot program runs (latched).
  speed_scaling_pub_ = nh_.advertise<std_msgs::Float64>("/speed_scaling_factor", 10);
  program_running_pub_ =
      nh_.advertise<std_msgs::Bool>("/ur_hardware_interface/robot_program_running", 1, true);
  command_sub_ = nh_.subscribe("/scaled_pos_joint_traj_controller/command", 10, &SimNode::OnCommand,
                               this, ros::TransportHints().tcpNoDelay());
  answer_sub_ = nh_.subscribe(config_.answer_topic, 10, &SimNode::OnAnswer, this,
                              ros::TransportHints().tcpNoDelay());
  // The pendant's speed slider and its play / stop buttons, for tests and experiments.
  speed_scaling_sub_ = nh_.subscribe("/sim/set_speed_scaling", 1, &SimNode::OnSpeedScaling, this);
  program_running_sub_ =
      nh_.subscribe("/sim/set_robot_program_running", 1, &SimNode::OnProgramRunning, this);
  reset_srv_ = nh_.advertiseService("/sim/reset", &SimNode::OnReset, this);
  list_srv_ = nh_.advertiseService("/sim/list_pruning_points", &SimNode::OnList, this);
  resume_srv_ = nh_.advertiseService("/sim/resume", &SimNode::OnResume, this);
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
  ground_truth_pub_.publish(ToGroundTruth(frame.capture, frame.frame, frame.color.header.stamp));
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
  sim_->Reset(req.seed, q, req.start_time);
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
  res.message = "world seed " + std::to_string(req.seed) + " with " +
                std::to_string(sim_->orchard().pruning_points.size()) + " pruning points";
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

bool SimNode::OnList(pruning_msgs::ListPruningPoints::Request& req,
                     pruning_msgs::ListPruningPoints::Response& res) {
  for (const PruningPointView& v : sim_->ProjectPruningPoints(published_capture_)) {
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
