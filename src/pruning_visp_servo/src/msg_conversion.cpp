#include "msg_conversion.h"

#include <cmath>
#include <cstring>

#include <sensor_msgs/image_encodings.h>

namespace pruning_visp_servo {

std::optional<CameraIntrinsics> FromCameraInfo(const sensor_msgs::CameraInfo& info,
                                               std::string* error) {
  CameraIntrinsics intrinsics;
  intrinsics.fx = info.K[0];
  intrinsics.fy = info.K[4];
  intrinsics.cx = info.K[2];
  intrinsics.cy = info.K[5];
  intrinsics.width = static_cast<int>(info.width);
  intrinsics.height = static_cast<int>(info.height);
  if (!std::isfinite(intrinsics.fx) || !std::isfinite(intrinsics.fy) ||
      !std::isfinite(intrinsics.cx) || !std::isfinite(intrinsics.cy) || !intrinsics.Valid()) {
    *error = "camera_info has no usable K / size (fx " + std::to_string(intrinsics.fx) +
             ", width " + std::to_string(intrinsics.width) + ")";
    return std::nullopt;
  }
  return intrinsics;
}

bool FromDepthImage(const sensor_msgs::Image& image, double depth_unit, DepthImage* depth,
                    std::string* error) {
  namespace enc = sensor_msgs::image_encodings;
  const bool is_u16 = image.encoding == enc::TYPE_16UC1 || image.encoding == enc::MONO16;
  const bool is_f32 = image.encoding == enc::TYPE_32FC1;
  if (!is_u16 && !is_f32) {
    *error = "unsupported depth encoding '" + image.encoding + "' (16UC1 or 32FC1)";
    return false;
  }
  const size_t pixel_bytes = is_u16 ? 2 : 4;
  if (image.width == 0 || image.height == 0 || image.step < image.width * pixel_bytes ||
      image.data.size() < static_cast<size_t>(image.step) * image.height) {
    *error = "depth image size does not match its data";
    return false;
  }
  if (image.is_bigendian) {
    *error = "big-endian depth images are not supported";
    return false;
  }
  depth->stamp = image.header.stamp.toSec();
  depth->width = static_cast<int>(image.width);
  depth->height = static_cast<int>(image.height);
  depth->depth_m.resize(static_cast<size_t>(image.width) * image.height);
  for (uint32_t row = 0; row < image.height; ++row) {
    const uint8_t* line = &image.data[static_cast<size_t>(row) * image.step];
    float* out = &depth->depth_m[static_cast<size_t>(row) * image.width];
    for (uint32_t col = 0; col < image.width; ++col) {
      if (is_u16) {
        uint16_t count;
        std::memcpy(&count, line + 2 * col, 2);
        out[col] = static_cast<float>(count * depth_unit);
      } else {
        float metres;
        std::memcpy(&metres, line + 4 * col, 4);
        out[col] = metres;
      }
    }
  }
  return true;
}

bool JointPositionsByName(const sensor_msgs::JointState& state,
                          const std::vector<std::string>& names, Vector6d* q, std::string* error) {
  if (state.name.size() != state.position.size()) {
    *error = "joint_states has " + std::to_string(state.name.size()) + " names and " +
             std::to_string(state.position.size()) + " positions";
    return false;
  }
  for (size_t j = 0; j < names.size() && j < kNumArmJoints; ++j) {
    bool found = false;
    for (size_t k = 0; k < state.name.size(); ++k) {
      if (state.name[k] == names[j]) {
        (*q)[j] = state.position[k];
        found = true;
        break;
      }
    }
    if (!found) {
      *error = "joint_states lacks " + names[j];
      return false;
    }
    if (!std::isfinite((*q)[j])) {
      *error = "joint_states position of " + names[j] + " is not finite";
      return false;
    }
  }
  return true;
}

std::optional<TargetObservation> FindTarget(const pruning_msgs::TrackedPoints& points,
                                            uint32_t id) {
  for (const pruning_msgs::TrackedPoint& point : points.points) {
    if (point.id != id) continue;
    TargetObservation target;
    target.u = point.u;
    target.v = point.v;
    target.visible = point.visible;
    target.confidence = point.confidence;
    target.fresh = point.fresh;
    return target;
  }
  return std::nullopt;
}

trajectory_msgs::JointTrajectory ToJointTrajectory(const std::vector<std::string>& names,
                                                   const CycleOutput& output, double period,
                                                   double speed_scaling) {
  trajectory_msgs::JointTrajectory trajectory;
  trajectory.header.stamp = ros::Time(0);  // start on arrival
  trajectory.joint_names = names;
  // Below 0.1 the braking point is timed as at 0.1 (a slower, safe stop) so that it is never
  // so near in time that transport delay makes the controller drop it.
  const double clock = std::max(speed_scaling, 0.1);
  auto point = [&](const Vector6d& q, const Vector6d& velocity, double time_from_start) {
    trajectory_msgs::JointTrajectoryPoint p;
    p.positions.assign(q.data(), q.data() + kNumArmJoints);
    p.velocities.assign(velocity.data(), velocity.data() + kNumArmJoints);
    p.time_from_start = ros::Duration(time_from_start);
    trajectory.points.push_back(p);
  };
  switch (output.command) {
    case CommandKind::kMove:
      point(output.q_command, output.velocity / std::max(speed_scaling, 1e-3),
            std::max(speed_scaling, 1e-3) * period);
      point(output.q_stop, Vector6d::Zero(), clock * output.stop_after);
      break;
    case CommandKind::kHold:
      point(output.q_stop, Vector6d::Zero(), clock * output.stop_after);
      break;
    case CommandKind::kStop:
    case CommandKind::kNone:
      break;
  }
  return trajectory;
}

pruning_msgs::ServoState ToServoState(const CycleOutput& output, const ros::Time& stamp,
                                      uint32_t target_id, const std::string& law,
                                      const std::vector<std::string>& names) {
  pruning_msgs::ServoState state;
  state.header.stamp = stamp;
  state.phase = static_cast<uint8_t>(output.phase);
  state.phase_name = ToString(output.phase);
  state.target_id = target_id;
  state.control_law = law;
  state.error_u = output.error_u;
  state.error_v = output.error_v;
  state.pixel_error = output.pixel_error;
  state.depth = output.depth;
  state.camera_twist.linear.x = output.twist[0];
  state.camera_twist.linear.y = output.twist[1];
  state.camera_twist.linear.z = output.twist[2];
  state.camera_twist.angular.x = output.twist[3];
  state.camera_twist.angular.y = output.twist[4];
  state.camera_twist.angular.z = output.twist[5];
  if (output.command == CommandKind::kMove) {
    state.joint_command.assign(output.q_command.data(), output.q_command.data() + kNumArmJoints);
  } else if (output.command == CommandKind::kHold) {
    state.joint_command.assign(output.q_stop.data(), output.q_stop.data() + kNumArmJoints);
  }
  state.command_sent = output.command != CommandKind::kNone;
  state.joint_names = names;
  state.cycles = output.cycles;
  state.ik_iterations = static_cast<uint32_t>(output.ik_iterations);
  state.reason = output.reason;
  state.target_velocity.x = output.target_velocity.x();
  state.target_velocity.y = output.target_velocity.y();
  state.target_velocity.z = output.target_velocity.z();
  if (std::isfinite(output.cut_stamp)) state.cut_stamp.fromSec(output.cut_stamp);
  state.cut_plane_error = output.cut_plane_error;
  return state;
}

}  // namespace pruning_visp_servo
