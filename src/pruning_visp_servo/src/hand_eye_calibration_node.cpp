// ROS glue of the hand-eye calibration (pruning_visp_servo/hand_eye_calibration.h): jog the
// arm to a view of the chessboard, call ~capture; after enough views call ~solve, which writes
// the pose of camera_color_optical_frame in tool0 for pruning_description's URDF generator
// (generate_urdf --camera-calibration FILE). docs/hand_eye_calibration.md has the procedure.
#include <cmath>
#include <ctime>
#include <fstream>
#include <iomanip>
#include <mutex>
#include <optional>
#include <vector>

#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/transform_listener.h>

#include "msg_conversion.h"
#include "pruning_description/topics.h"
#include "pruning_visp_servo/hand_eye_calibration.h"

namespace pruning_visp_servo {

namespace topics = pruning_description::topics;
namespace {

// Every problem of the node's ~parameters, none when they are good.
std::vector<std::string> LoadConfig(const ros::NodeHandle& pnh, HandEyeCalibrationParams* config) {
  XmlRpc::XmlRpcValue tree;  // stays empty (all defaults) when the node has no parameters
  ros::param::get(pnh.getNamespace(), tree);
  pruning_description::ParamReader reader(tree, kHandEyeConfigFile);
  ReadHandEyeCalibrationParams(&reader, config);
  return reader.errors();
}

Eigen::Isometry3d ToEigen(const geometry_msgs::Transform& t) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() << t.translation.x, t.translation.y, t.translation.z;
  pose.linear() =
      Eigen::Quaterniond(t.rotation.w, t.rotation.x, t.rotation.y, t.rotation.z).toRotationMatrix();
  return pose;
}

class HandEyeCalibrationNode {
 public:
  HandEyeCalibrationNode(ros::NodeHandle nh, ros::NodeHandle pnh,
                         const HandEyeCalibrationParams& config)
      : config_(config), listener_(buffer_) {
    image_sub_ = nh.subscribe(topics::kColorImage, 1, &HandEyeCalibrationNode::OnImage, this);
    info_sub_ = nh.subscribe(topics::kColorInfo, 1, &HandEyeCalibrationNode::OnInfo, this);
    capture_srv_ = pnh.advertiseService("capture", &HandEyeCalibrationNode::OnCapture, this);
    solve_srv_ = pnh.advertiseService("solve", &HandEyeCalibrationNode::OnSolve, this);
    clear_srv_ = pnh.advertiseService("clear", &HandEyeCalibrationNode::OnClear, this);
  }

 private:
  void OnImage(const sensor_msgs::Image::ConstPtr& msg) {
    std::lock_guard<std::mutex> lock(mutex_);
    image_ = msg;
  }
  void OnInfo(const sensor_msgs::CameraInfo::ConstPtr& msg) {
    std::string error;
    const std::optional<CameraIntrinsics> intrinsics = FromCameraInfo(*msg, &error);
    if (!intrinsics) {
      ROS_WARN_THROTTLE(5.0, "hand_eye_calibration: camera_info ignored: %s", error.c_str());
      return;
    }
    std::lock_guard<std::mutex> lock(mutex_);
    intrinsics_ = intrinsics;
  }

  bool OnCapture(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    sensor_msgs::Image::ConstPtr image;
    std::optional<CameraIntrinsics> intrinsics;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      image = image_;
      intrinsics = intrinsics_;
    }
    res.success = false;
    if (!image || !intrinsics) {
      res.message = "no image or camera_info yet";
      return true;
    }
    if ((image->encoding != "rgb8" && image->encoding != "bgr8") ||
        static_cast<int>(image->width) != intrinsics->width ||
        static_cast<int>(image->height) != intrinsics->height || image->step < image->width * 3 ||
        image->data.size() < static_cast<size_t>(image->step) * image->height) {
      res.message =
          "the image must be rgb8 or bgr8 of the camera_info's size, got " + image->encoding;
      return true;
    }
    std::vector<uint8_t> rgb(static_cast<size_t>(image->width) * image->height * 3);
    for (uint32_t v = 0; v < image->height; ++v) {
      for (uint32_t u = 0; u < image->width; ++u) {
        const uint8_t* p = &image->data[v * image->step + 3 * u];
        uint8_t* q = &rgb[(v * image->width + u) * 3];
        const bool bgr = image->encoding == "bgr8";
        q[0] = p[bgr ? 2 : 0];
        q[1] = p[1];
        q[2] = p[bgr ? 0 : 2];
      }
    }
    const std::optional<Eigen::Isometry3d> cMo = DetectChessboard(rgb, *intrinsics, config_.board);
    if (!cMo) {
      res.message = "the chessboard is not (wholly) in the image";
      return true;
    }
    geometry_msgs::TransformStamped rMe;
    try {
      rMe = buffer_.lookupTransform(config_.base_frame, config_.tool_frame, image->header.stamp,
                                    ros::Duration(1.0));
    } catch (const tf2::TransformException& e) {
      res.message = std::string("no ") + config_.base_frame + " -> " + config_.tool_frame +
                    " at the image's time: " + e.what();
      return true;
    }
    rMe_.push_back(ToEigen(rMe.transform));
    cMo_.push_back(*cMo);
    res.success = true;
    std::ostringstream os;
    os << "view " << rMe_.size() << ": board " << std::fixed << std::setprecision(3)
       << cMo->translation().norm() << " m away; "
       << std::max(0, config_.min_views - static_cast<int>(rMe_.size())) << " more needed";
    res.message = os.str();
    ROS_INFO_STREAM("hand_eye_calibration: " << res.message);
    return true;
  }

  bool OnSolve(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    res.success = false;
    if (static_cast<int>(rMe_.size()) < config_.min_views) {
      res.message = std::to_string(rMe_.size()) + " views, ~min_views is " +
                    std::to_string(config_.min_views);
      return true;
    }
    const HandEyeResult result = CalibrateHandEye(rMe_, cMo_);
    if (!result.ok) {
      res.message = result.message;
      return true;
    }
    const Eigen::Vector3d xyz = result.eMc.translation();
    const Eigen::Vector3d ypr = result.eMc.linear().eulerAngles(2, 1, 0);  // R = Rz Ry Rx
    std::ofstream out(config_.output);
    const std::time_t now = std::time(nullptr);
    out << std::setprecision(9) << "# Written by pruning_visp_servo's hand_eye_calibration on "
        << std::put_time(std::gmtime(&now), "%F %T UTC") << " from " << rMe_.size() << " views.\n"
        << "# The board's pose in " << config_.base_frame << " agreed over the views to "
        << 1e3 * result.board_spread_translation << " mm and "
        << result.board_spread_rotation * 180.0 / M_PI
        << " deg. Use: generate_urdf --camera-calibration THIS_FILE\n"
        << "camera_color_optical_frame_in_tool0:\n"
        << "  xyz: [" << xyz.x() << ", " << xyz.y() << ", " << xyz.z() << "]  # [m]\n"
        << "  rpy: [" << ypr[2] << ", " << ypr[1] << ", " << ypr[0]
        << "]  # [rad], R = Rz(y) Ry(p) Rx(r)\n";
    if (!out) {
      res.message = "cannot write " + config_.output;
      return true;
    }
    res.success = true;
    std::ostringstream os;
    os << result.message << ", board spread " << std::setprecision(3)
       << 1e3 * result.board_spread_translation << " mm: written to " << config_.output;
    res.message = os.str();
    ROS_INFO_STREAM("hand_eye_calibration: " << res.message);
    return true;
  }

  bool OnClear(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    rMe_.clear();
    cMo_.clear();
    res.success = true;
    res.message = "views cleared";
    return true;
  }

  HandEyeCalibrationParams config_;
  tf2_ros::Buffer buffer_;
  tf2_ros::TransformListener listener_;
  ros::Subscriber image_sub_, info_sub_;
  ros::ServiceServer capture_srv_, solve_srv_, clear_srv_;
  std::mutex mutex_;
  sensor_msgs::Image::ConstPtr image_;
  std::optional<CameraIntrinsics> intrinsics_;
  std::vector<Eigen::Isometry3d> rMe_, cMo_;
};

}  // namespace
}  // namespace pruning_visp_servo

int main(int argc, char** argv) {
  ros::init(argc, argv, "hand_eye_calibration");
  ros::NodeHandle nh, pnh("~");
  pruning_visp_servo::HandEyeCalibrationParams config;
  const std::vector<std::string> errors = pruning_visp_servo::LoadConfig(pnh, &config);
  for (const std::string& error : errors) ROS_FATAL_STREAM("hand_eye_calibration: " << error);
  if (!errors.empty()) return 1;
  pruning_visp_servo::HandEyeCalibrationNode node(nh, pnh, config);
  ros::AsyncSpinner spinner(2);  // services wait for tf while images keep coming
  spinner.start();
  ros::waitForShutdown();
  return 0;
}
