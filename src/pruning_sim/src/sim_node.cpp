#include "pruning_sim/sim_node.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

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

[[noreturn]] void Bad(const std::string& key, const std::string& what) {
  throw std::invalid_argument("~" + key + " (" + kConfigFile + "): " + what);
}

// Reads an optional parameter; a present key of the wrong type is an error.
template <typename T>
void Get(const ros::NodeHandle& pnh, const std::string& key, T* value) {
  if (!pnh.hasParam(key)) return;
  if (!pnh.getParam(key, *value)) Bad(key, "has the wrong type");
}

void GetDouble(const ros::NodeHandle& pnh, const std::string& key, double* value) {
  if (!pnh.hasParam(key)) return;
  XmlRpc::XmlRpcValue v;
  pnh.getParam(key, v);
  if (v.getType() == XmlRpc::XmlRpcValue::TypeDouble) *value = static_cast<double>(v);
  else if (v.getType() == XmlRpc::XmlRpcValue::TypeInt) *value = static_cast<int>(v);
  else Bad(key, "must be a number");
}

void GetFloat3(const ros::NodeHandle& pnh, const std::string& key, Eigen::Vector3f* value) {
  if (!pnh.hasParam(key)) return;
  std::vector<double> v;
  if (!pnh.getParam(key, v) || v.size() != 3) Bad(key, "must be a list of 3 numbers");
  *value = Eigen::Vector3f(static_cast<float>(v[0]), static_cast<float>(v[1]), static_cast<float>(v[2]));
}

}  // namespace

void LoadConfig(const ros::NodeHandle& pnh, NodeConfig* node, SimConfig* sim) {
  Get(pnh, "mode", &node->mode);
  if (node->mode != "lockstep" && node->mode != "realtime") Bad("mode", "must be lockstep | realtime, got " + node->mode);
  GetDouble(pnh, "lockstep_timeout", &node->lockstep_timeout);
  if (!(node->lockstep_timeout > 0)) Bad("lockstep_timeout", "must be > 0 s, got " + std::to_string(node->lockstep_timeout));
  int seed = static_cast<int>(sim->seed);
  Get(pnh, "seed", &seed);
  if (seed < 0) Bad("seed", "must be >= 0, got " + std::to_string(seed));
  sim->seed = static_cast<uint32_t>(seed);

  const std::vector<std::string>& names = ArmModel::JointNames();
  if (!pnh.hasParam("start_joint_positions")) Bad("start_joint_positions", "is required (a map joint name -> rad)");
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string key = "start_joint_positions/" + names[i];
    if (!pnh.hasParam(key)) Bad(key, "is missing");
    GetDouble(pnh, key, &sim->start_q[static_cast<int>(i)]);
  }

  // Camera: ~camera is pruning_description/config/d435_640x480.yaml.
  if (!pnh.hasParam("camera/fx")) Bad("camera/fx", "missing: load d435_640x480.yaml into ~camera");
  Get(pnh, "camera/image_width", &sim->camera.width);
  Get(pnh, "camera/image_height", &sim->camera.height);
  GetDouble(pnh, "camera/fx", &sim->camera.fx);
  GetDouble(pnh, "camera/fy", &sim->camera.fy);
  GetDouble(pnh, "camera/cx", &sim->camera.cx);
  GetDouble(pnh, "camera/cy", &sim->camera.cy);
  double frame_rate = 1.0 / sim->dt;
  GetDouble(pnh, "camera/frame_rate", &frame_rate);
  if (!(frame_rate > 0)) Bad("camera/frame_rate", "must be > 0");
  sim->dt = 1.0 / frame_rate;
  GetDouble(pnh, "camera/depth/min_z", &sim->depth.min_z);
  GetDouble(pnh, "camera/depth/max_z", &sim->depth.max_z);
  GetDouble(pnh, "camera/depth/baseline", &sim->depth.baseline);
  GetDouble(pnh, "camera/depth/subpixel", &sim->depth.subpixel);
  GetDouble(pnh, "camera/depth/noise_factor", &sim->depth.noise_factor);
  GetDouble(pnh, "camera/depth/depth_unit", &sim->depth.depth_unit);

  // Joint limits: ~joint_limits is pruning_description/config/ur5e_joint_limits.yaml.
  for (size_t i = 0; i < names.size(); ++i) {
    const std::string base = "joint_limits/joints/" + names[i] + "/";
    if (!pnh.hasParam(base + "max_velocity")) Bad(base + "max_velocity", "missing: load ur5e_joint_limits.yaml into ~joint_limits");
    JointLimit& l = sim->joint_limits[i];
    GetDouble(pnh, base + "min_position", &l.min_position);
    GetDouble(pnh, base + "max_position", &l.max_position);
    GetDouble(pnh, base + "max_velocity", &l.max_velocity);
    GetDouble(pnh, base + "max_acceleration", &l.max_acceleration);
  }
  GetDouble(pnh, "controller/velocity_scale", &sim->velocity_scale);
  GetDouble(pnh, "controller/acceleration_scale", &sim->acceleration_scale);

  OrchardParams& o = sim->orchard;
  Get(pnh, "orchard/num_trees", &o.num_trees);
  GetDouble(pnh, "orchard/row_y", &o.row_y);
  GetDouble(pnh, "orchard/center_x", &o.center_x);
  GetDouble(pnh, "orchard/spacing_min", &o.spacing_min);
  GetDouble(pnh, "orchard/spacing_max", &o.spacing_max);
  GetDouble(pnh, "orchard/leader_height_min", &o.leader_height_min);
  GetDouble(pnh, "orchard/leader_height_max", &o.leader_height_max);
  GetDouble(pnh, "orchard/leader_base_diameter", &o.leader_base_diameter);
  GetDouble(pnh, "orchard/leader_top_diameter", &o.leader_top_diameter);
  GetDouble(pnh, "orchard/first_lateral_min", &o.first_lateral_min);
  GetDouble(pnh, "orchard/first_lateral_max", &o.first_lateral_max);
  GetDouble(pnh, "orchard/lateral_gap_min", &o.lateral_gap_min);
  GetDouble(pnh, "orchard/lateral_gap_max", &o.lateral_gap_max);
  GetDouble(pnh, "orchard/lateral_diameter_min", &o.lateral_diameter_min);
  GetDouble(pnh, "orchard/lateral_diameter_max", &o.lateral_diameter_max);
  GetDouble(pnh, "orchard/lateral_length_min", &o.lateral_length_min);
  GetDouble(pnh, "orchard/lateral_length_max", &o.lateral_length_max);
  GetDouble(pnh, "orchard/along_row_fraction", &o.along_row_fraction);
  Get(pnh, "orchard/max_sub_branches", &o.max_sub_branches);
  GetDouble(pnh, "orchard/stub_length", &o.stub_length);
  Get(pnh, "orchard/num_wires", &o.num_wires);
  GetDouble(pnh, "orchard/wire_low", &o.wire_low);
  GetDouble(pnh, "orchard/wire_high", &o.wire_high);
  GetDouble(pnh, "orchard/wire_diameter", &o.wire_diameter);
  GetDouble(pnh, "orchard/wire_offset_y", &o.wire_offset_y);
  Get(pnh, "orchard/trees_per_post", &o.trees_per_post);
  GetDouble(pnh, "orchard/post_diameter", &o.post_diameter);
  GetDouble(pnh, "orchard/post_height", &o.post_height);
  Get(pnh, "orchard/tube_sides", &o.tube_sides);

  GetDouble(pnh, "wind/amplitude", &sim->wind.amplitude);
  GetDouble(pnh, "wind/frequency", &sim->wind.frequency);
  OccluderParams& oc = sim->occluder;
  Get(pnh, "occluder/enabled", &oc.enabled);
  GetDouble(pnh, "occluder/y", &oc.y);
  GetDouble(pnh, "occluder/x_center", &oc.x_center);
  GetDouble(pnh, "occluder/z_center", &oc.z_center);
  GetDouble(pnh, "occluder/length", &oc.length);
  GetDouble(pnh, "occluder/diameter", &oc.diameter);
  GetDouble(pnh, "occluder/tilt", &oc.tilt);
  GetDouble(pnh, "occluder/sweep", &oc.sweep);
  GetDouble(pnh, "occluder/period", &oc.period);
  GetDouble(pnh, "approach/corridor_radius", &sim->approach.corridor_radius);
  GetDouble(pnh, "approach/end_margin", &sim->approach.end_margin);
  Get(pnh, "approach/centring_samples", &sim->approach.centring_samples);

  Get(pnh, "renderer/egl_device", &sim->renderer.egl_device);
  GetDouble(pnh, "renderer/near_clip", &sim->renderer.near_clip);
  GetDouble(pnh, "renderer/far_clip", &sim->renderer.far_clip);
  GetFloat3(pnh, "renderer/sky_color", &sim->renderer.sky_color);
  Get(pnh, "contacts/excluded_links", &sim->contact_excluded_links);

  try {
    ValidateSimConfig(*sim);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("~") + e.what());
  }
}

SimNode::SimNode(ros::NodeHandle nh, const NodeConfig& node_config, const SimConfig& sim_config,
                 const std::string& urdf_xml)
    : nh_(nh), config_(node_config), sim_(new Simulator(sim_config, urdf_xml)) {
  clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
  joint_pub_ = nh_.advertise<sensor_msgs::JointState>("/joint_states", 10);
  color_pub_ = nh_.advertise<sensor_msgs::Image>("/camera/color/image_raw", 2);
  color_info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("/camera/color/camera_info", 2);
  depth_pub_ = nh_.advertise<sensor_msgs::Image>("/camera/aligned_depth_to_color/image_raw", 2);
  depth_info_pub_ = nh_.advertise<sensor_msgs::CameraInfo>("/camera/aligned_depth_to_color/camera_info", 2);
  points_pub_ = nh_.advertise<pruning_msgs::PruningPoints>("/sim/pruning_points", 1, true);
  contacts_pub_ = nh_.advertise<pruning_msgs::Contacts>("/sim/contacts", 10);
  status_pub_ = nh_.advertise<pruning_msgs::SimStatus>("/sim/status", 10);
  command_sub_ = nh_.subscribe("/scaled_pos_joint_traj_controller/command", 10, &SimNode::OnCommand, this,
                               ros::TransportHints().tcpNoDelay());
  reset_srv_ = nh_.advertiseService("/sim/reset", &SimNode::OnReset, this);
  list_srv_ = nh_.advertiseService("/sim/list_pruning_points", &SimNode::OnList, this);
  ROS_INFO_STREAM_NAMED("pruning_sim", "pruning_sim: " << sim_->renderer().Description() << ", "
                        << sim_->renderer().triangle_count() << " triangles, mode " << config_.mode);
  PublishPruningPoints();
}

ros::Time SimNode::StampOf(uint64_t frame) const {
  return ros::Time(static_cast<double>(frame) * sim_->config().dt);
}

void SimNode::PublishPruningPoints() {
  pruning_msgs::PruningPoints msg;
  msg.header.stamp = StampOf(sim_->frame());
  msg.header.frame_id = "world";
  for (const PruningPointGt& p : sim_->orchard().pruning_points) msg.points.push_back(ToPruningPoint(p));
  points_pub_.publish(msg);
}

void SimNode::PublishFrame() {
  const ros::Time stamp = StampOf(sim_->frame());
  rosgraph_msgs::Clock clock;
  clock.clock = stamp;
  clock_pub_.publish(clock);
  sim_->Render(&render_, &depth_counts_);
  last_frame_stamp_ = stamp;
  const CameraIntrinsics& cam = sim_->config().camera;
  joint_pub_.publish(ToJointState(ArmModel::JointNames(), sim_->controller().position(),
                                  sim_->controller().velocity(), stamp));
  color_info_pub_.publish(ToCameraInfo(cam, stamp, config_.camera_frame));
  depth_info_pub_.publish(ToCameraInfo(cam, stamp, config_.camera_frame));
  depth_pub_.publish(ToDepthImage(depth_counts_, cam, stamp, config_.camera_frame));
  color_pub_.publish(ToColorImage(render_.rgb, cam, stamp, config_.camera_frame));
  contacts_pub_.publish(ToContacts(sim_->contacts(), stamp));
  if (!sim_->contacts().empty()) {
    ROS_WARN_STREAM_THROTTLE_NAMED(2.0, "pruning_sim", "contact: " << sim_->contacts().front().robot_link
                                   << " touches " << sim_->contacts().front().world_object);
  }
  pruning_msgs::SimStatus status;
  status.header.stamp = stamp;
  status.header.frame_id = "world";
  status.frame = sim_->frame();
  status.mode = config_.mode;
  status.missed_commands = missed_;
  status.seed = sim_->seed();
  status_pub_.publish(status);
}

void SimNode::OnCommand(const trajectory_msgs::JointTrajectory::ConstPtr& msg) {
  Eigen::VectorXd target;
  std::string error;
  if (!TargetFromTrajectory(*msg, ArmModel::JointNames(), sim_->controller().target(), &target, &error)) {
    ROS_WARN_STREAM_THROTTLE_NAMED(1.0, "pruning_sim", "ignoring command: " << error);
    return;
  }
  sim_->SetJointTarget(target);
  if (std::abs((msg->header.stamp - last_frame_stamp_).toSec()) < 1e-4) answered_ = true;
}

bool SimNode::OnReset(pruning_msgs::ResetSim::Request& req, pruning_msgs::ResetSim::Response& res) {
  Eigen::VectorXd q = sim_->config().start_q;
  if (!req.joint_names.empty() || !req.joint_positions.empty()) {
    trajectory_msgs::JointTrajectory t;
    t.joint_names = req.joint_names;
    t.points.resize(1);
    t.points[0].positions = req.joint_positions;
    std::string error;
    if (!TargetFromTrajectory(t, ArmModel::JointNames(), q, &q, &error)) {
      res.success = false;
      res.message = "reset refused: " + error;
      return true;
    }
  }
  sim_->Reset(req.seed, q);
  world_changed_ = true;
  PublishPruningPoints();
  res.success = true;
  res.message = "world seed " + std::to_string(req.seed) + " with " +
                std::to_string(sim_->orchard().pruning_points.size()) + " pruning points";
  return true;
}

bool SimNode::OnList(pruning_msgs::ListPruningPoints::Request& req,
                     pruning_msgs::ListPruningPoints::Response& res) {
  for (const PruningPointView& v : sim_->ProjectPruningPoints()) {
    if (req.only_visible && !v.visible) continue;
    res.points.push_back(ToPruningPoint(v));
  }
  res.stamp = last_frame_stamp_;
  return true;
}

void SimNode::Run() {
  ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
  const bool lockstep = config_.mode == "lockstep";
  ros::WallRate rate(1.0 / sim_->config().dt);
  while (ros::ok()) {
    answered_ = false;
    world_changed_ = false;
    PublishFrame();
    if (lockstep) {
      const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(config_.lockstep_timeout);
      while (ros::ok() && !answered_ && !world_changed_ && ros::WallTime::now() < deadline) {
        queue->callAvailable(ros::WallDuration(0.0005));
      }
      if (!answered_ && !world_changed_ && ros::ok()) {
        ++missed_;
        ROS_WARN_STREAM_THROTTLE_NAMED(5.0, "pruning_sim", "lockstep: no command answered frame "
                                       << sim_->frame() << " within " << config_.lockstep_timeout
                                       << " s (" << missed_ << " missed)");
      }
    } else {
      queue->callAvailable(ros::WallDuration(0.0));
      rate.sleep();
    }
    sim_->Step();
  }
}

}  // namespace pruning_sim
