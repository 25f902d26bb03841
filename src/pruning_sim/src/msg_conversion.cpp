#include "pruning_sim/msg_conversion.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace pruning_sim {

namespace {

// An image message without its pixels: header, size, encoding, row step.
sensor_msgs::Image EmptyImage(const CameraIntrinsics& camera, const ros::Time& stamp,
                              const std::string& frame_id, const char* encoding,
                              int bytes_per_pixel) {
  sensor_msgs::Image msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  msg.width = camera.width;
  msg.height = camera.height;
  msg.encoding = encoding;
  msg.is_bigendian = 0;  // little-endian host (x86_64 / aarch64)
  msg.step = camera.width * bytes_per_pixel;
  return msg;
}

geometry_msgs::Point ToPoint(const Eigen::Vector3d& p) {
  geometry_msgs::Point msg;
  msg.x = p.x();
  msg.y = p.y();
  msg.z = p.z();
  return msg;
}

}  // namespace

sensor_msgs::Image ToColorImage(const std::vector<uint8_t>& rgb, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id) {
  sensor_msgs::Image msg = EmptyImage(camera, stamp, frame_id, "rgb8", 3);
  msg.data = rgb;
  return msg;
}

sensor_msgs::Image ToDepthImage(const std::vector<uint16_t>& depth, const CameraIntrinsics& camera,
                                const ros::Time& stamp, const std::string& frame_id) {
  sensor_msgs::Image msg = EmptyImage(camera, stamp, frame_id, "16UC1", 2);
  msg.data.resize(depth.size() * 2);
  std::memcpy(msg.data.data(), depth.data(), msg.data.size());
  return msg;
}

sensor_msgs::CameraInfo ToCameraInfo(const CameraIntrinsics& c, const ros::Time& stamp,
                                     const std::string& frame_id) {
  sensor_msgs::CameraInfo msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = frame_id;
  msg.width = c.width;
  msg.height = c.height;
  msg.distortion_model = "plumb_bob";
  msg.D = {0.0, 0.0, 0.0, 0.0, 0.0};
  msg.K = {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0};
  msg.R = {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0};
  msg.P = {c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0};
  return msg;
}

sensor_msgs::JointState ToJointState(const std::vector<std::string>& names,
                                     const Eigen::VectorXd& q, const Eigen::VectorXd& v,
                                     const ros::Time& stamp) {
  sensor_msgs::JointState msg;
  msg.header.stamp = stamp;
  msg.name = names;
  msg.position.assign(q.data(), q.data() + q.size());
  msg.velocity.assign(v.data(), v.data() + v.size());
  return msg;
}

pruning_msgs::PruningPoint ToPruningPoint(const PruningPointGt& p) {
  pruning_msgs::PruningPoint msg;
  msg.id = p.id;
  msg.tree_id = p.tree_id;
  msg.branch_name = p.branch_name;
  msg.branch_id = p.branch_id;
  msg.position = ToPoint(p.position);
  msg.axis.x = p.axis.x();
  msg.axis.y = p.axis.y();
  msg.axis.z = p.axis.z();
  msg.diameter = p.diameter;
  msg.u = msg.v = msg.depth = std::nan("");
  msg.in_view = msg.visible = msg.approach_clear = msg.arm_clear = false;
  return msg;
}

pruning_msgs::PruningPoint ToPruningPoint(const PruningPointView& view) {
  pruning_msgs::PruningPoint msg = ToPruningPoint(view.point);
  msg.position = ToPoint(view.position);
  msg.u = view.u;
  msg.v = view.v;
  msg.depth = view.depth;
  msg.in_view = view.in_view;
  msg.visible = view.visible;
  msg.approach_clear = view.approach_clear;
  msg.arm_clear = view.arm_clear;
  return msg;
}

geometry_msgs::Pose ToPose(const Eigen::Isometry3d& pose) {
  geometry_msgs::Pose msg;
  msg.position = ToPoint(pose.translation());
  const Eigen::Quaterniond q(pose.linear());
  msg.orientation.x = q.x();
  msg.orientation.y = q.y();
  msg.orientation.z = q.z();
  msg.orientation.w = q.w();
  return msg;
}

pruning_msgs::GroundTruth ToGroundTruth(
    const CaptureState& capture,
    const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& moving_points,
    int64_t occluded_point_id, bool occluded_point_visible, uint64_t frame,
    const ros::Time& stamp) {
  pruning_msgs::GroundTruth msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = "world";
  msg.frame = frame;
  msg.camera_pose = ToPose(capture.wMc);
  msg.tcp_pose = ToPose(capture.wMt);
  msg.max_joint_speed = capture.max_joint_speed;
  for (const auto& point : moving_points) {
    msg.pruning_point_ids.push_back(point.first);
    msg.pruning_point_positions.push_back(ToPoint(point.second));
  }
  msg.occluded_point_id = occluded_point_id;
  msg.occluded_point_visible = occluded_point_visible;
  return msg;
}

pruning_msgs::Contacts ToContacts(const std::vector<ContactInfo>& contacts,
                                  const ros::Time& stamp) {
  pruning_msgs::Contacts msg;
  msg.header.stamp = stamp;
  msg.header.frame_id = "world";
  for (const ContactInfo& c : contacts) {
    pruning_msgs::Contact m;
    m.robot_link = c.robot_link;
    m.world_object = c.world_object;
    m.position = ToPoint(c.position);
    m.penetration = c.penetration;
    msg.contacts.push_back(m);
  }
  return msg;
}

bool JointPositionsByName(const std::vector<std::string>& joint_names,
                          const std::vector<double>& positions,
                          const std::vector<std::string>& names, const Eigen::VectorXd& current,
                          Eigen::VectorXd* q, std::string* error) {
  if (positions.size() != joint_names.size()) {
    *error = std::to_string(joint_names.size()) + " joint names but " +
             std::to_string(positions.size()) + " positions";
    return false;
  }
  *q = current;
  for (size_t i = 0; i < joint_names.size(); ++i) {
    const auto it = std::find(names.begin(), names.end(), joint_names[i]);
    if (it == names.end()) {
      *error = "unknown joint " + joint_names[i];
      return false;
    }
    if (!std::isfinite(positions[i])) {
      *error = "non-finite position for " + joint_names[i];
      return false;
    }
    (*q)[static_cast<int>(it - names.begin())] = positions[i];
  }
  return true;
}

namespace {

// values (in message order) -> executor order through `order`; empty stays empty.
bool Reorder(const std::vector<double>& values, const std::vector<int>& order, const char* what,
             size_t point, Eigen::VectorXd* out, std::string* error) {
  if (values.empty()) {
    *out = Eigen::VectorXd();
    return true;
  }
  if (values.size() != order.size()) {
    *error = "point " + std::to_string(point) + " has " + std::to_string(values.size()) + " " +
             what + " for " + std::to_string(order.size()) + " joints";
    return false;
  }
  *out = Eigen::VectorXd(static_cast<int>(order.size()));
  for (size_t i = 0; i < order.size(); ++i) (*out)[order[i]] = values[i];
  return true;
}

}  // namespace

bool TrajectoryFromMsg(const trajectory_msgs::JointTrajectory& msg,
                       const std::vector<std::string>& names, TrajectoryCommand* command,
                       std::string* error) {
  std::vector<int> order;  // message joint i -> executor index
  for (const std::string& name : msg.joint_names) {
    const auto it = std::find(names.begin(), names.end(), name);
    if (it == names.end()) {
      *error = "unknown joint " + name;
      return false;
    }
    order.push_back(static_cast<int>(it - names.begin()));
  }
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  if (sorted.size() != names.size() ||
      std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) {
    *error = "the trajectory must name each of the " + std::to_string(names.size()) +
             " joints once (no partial goals)";
    return false;
  }
  command->start_time = msg.header.stamp.toSec();
  command->points.resize(msg.points.size());
  for (size_t k = 0; k < msg.points.size(); ++k) {
    const trajectory_msgs::JointTrajectoryPoint& p = msg.points[k];
    TrajectoryPointCommand& out = command->points[k];
    out.time_from_start = p.time_from_start.toSec();
    if (p.positions.empty()) {
      *error = "point " + std::to_string(k) + " has no positions";
      return false;
    }
    if (!Reorder(p.positions, order, "positions", k, &out.positions, error) ||
        !Reorder(p.velocities, order, "velocities", k, &out.velocities, error) ||
        !Reorder(p.accelerations, order, "accelerations", k, &out.accelerations, error)) {
      return false;
    }
  }
  return true;
}

}  // namespace pruning_sim
