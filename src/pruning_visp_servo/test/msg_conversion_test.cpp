// ROS message <-> core conversions: edge cases (NaN, wrong encodings, joints by name), no roscore.
#include <cmath>
#include <cstring>

#include <gtest/gtest.h>

#include "msg_conversion.h"

namespace pruning_visp_servo {
namespace {

const std::vector<std::string> kNames = {"shoulder_pan_joint", "shoulder_lift_joint",
                                         "elbow_joint",        "wrist_1_joint",
                                         "wrist_2_joint",      "wrist_3_joint"};

TEST(MsgConversionTest, JointsAreMappedByNameNotOrder) {
  sensor_msgs::JointState state;
  state.name = {
      "wrist_3_joint", "elbow_joint",         "finger",       "shoulder_pan_joint",
      "wrist_1_joint", "shoulder_lift_joint", "wrist_2_joint"};  // alphabetical-ish, with an extra
  state.position = {6.0, 3.0, 99.0, 1.0, 4.0, 2.0, 5.0};
  Vector6d q;
  std::string error;
  ASSERT_TRUE(JointPositionsByName(state, kNames, &q, &error)) << error;
  for (int i = 0; i < 6; ++i) EXPECT_DOUBLE_EQ(q[i], i + 1.0);
  state.name.erase(state.name.begin());
  state.position.erase(state.position.begin());
  EXPECT_FALSE(JointPositionsByName(state, kNames, &q, &error));
  EXPECT_NE(error.find("wrist_3_joint"), std::string::npos);
}

TEST(MsgConversionTest, NanJointOrMismatchedArraysAreRejected) {
  sensor_msgs::JointState state;
  state.name = kNames;
  state.position = {0, 0, NAN, 0, 0, 0};
  Vector6d q;
  std::string error;
  EXPECT_FALSE(JointPositionsByName(state, kNames, &q, &error));
  state.position = {0, 0, 0};
  EXPECT_FALSE(JointPositionsByName(state, kNames, &q, &error));
}

TEST(MsgConversionTest, DepthImagesIn16And32Bits) {
  sensor_msgs::Image image;
  image.width = 3;
  image.height = 2;
  image.encoding = "16UC1";
  image.step = 8;  // padded rows
  image.data.assign(16, 0);
  const uint16_t mm = 523;
  std::memcpy(&image.data[8 + 2], &mm, 2);  // row 1, col 1
  DepthImage depth;
  std::string error;
  ASSERT_TRUE(FromDepthImage(image, 0.001, &depth, &error)) << error;
  EXPECT_NEAR(depth.At(1, 1), 0.523, 1e-6);
  EXPECT_EQ(depth.At(0, 0), 0.0f);

  image.encoding = "32FC1";
  image.step = 12;
  image.data.assign(24, 0);
  const float metres = NAN;
  std::memcpy(&image.data[12], &metres, 4);
  ASSERT_TRUE(FromDepthImage(image, 0.001, &depth, &error)) << error;
  EXPECT_TRUE(std::isnan(depth.At(1, 0)));

  image.encoding = "rgb8";
  EXPECT_FALSE(FromDepthImage(image, 0.001, &depth, &error));
  image.encoding = "16UC1";
  image.data.resize(5);  // truncated
  EXPECT_FALSE(FromDepthImage(image, 0.001, &depth, &error));
}

TEST(MsgConversionTest, CameraInfoNeedsKAndSize) {
  sensor_msgs::CameraInfo info;
  std::string error;
  EXPECT_FALSE(FromCameraInfo(info, &error));  // all zero
  info.width = 640;
  info.height = 480;
  info.K = {615.0, 0.0, 320.0, 0.0, 615.0, 240.0, 0.0, 0.0, 1.0};
  const auto intrinsics = FromCameraInfo(info, &error);
  ASSERT_TRUE(intrinsics);
  EXPECT_DOUBLE_EQ(intrinsics->cx, 320.0);
  info.K[2] = NAN;
  EXPECT_FALSE(FromCameraInfo(info, &error));
}

TEST(MsgConversionTest, TargetByIdAndTrajectories) {
  pruning_msgs::TrackedPoints points;
  pruning_msgs::TrackedPoint point;
  point.id = 4;
  point.u = 10.0;
  point.visible = true;
  point.fresh = false;
  points.points.push_back(point);
  EXPECT_FALSE(FindTarget(points, 3));
  const auto target = FindTarget(points, 4);
  ASSERT_TRUE(target);
  EXPECT_DOUBLE_EQ(target->u, 10.0);
  EXPECT_FALSE(target->fresh);

  // A move: stamped 0 (start on arrival); the point one period ahead with its velocity, then
  // the braking point.
  // Under speed scaling 0.5 the controller's clock runs at half speed: times halve, velocities
  // double, and the arm still gets there in the same real time.
  CycleOutput move;
  move.command = CommandKind::kMove;
  move.q_command << 1, 2, 3, 4, 5, 6;
  move.velocity = Vector6d::Constant(0.3);
  move.q_stop = move.q_command + Vector6d::Constant(0.01);
  move.stop_after = 0.2;
  trajectory_msgs::JointTrajectory msg = ToJointTrajectory(kNames, move, 0.1, 0.5);
  EXPECT_TRUE(msg.header.stamp.isZero());
  ASSERT_EQ(msg.points.size(), 2u);
  EXPECT_EQ(msg.points[0].positions[5], 6.0);
  EXPECT_DOUBLE_EQ(msg.points[0].velocities[0], 0.6);
  EXPECT_DOUBLE_EQ(msg.points[0].time_from_start.toSec(), 0.05);
  EXPECT_DOUBLE_EQ(msg.points[1].positions[0], 1.01);
  EXPECT_DOUBLE_EQ(msg.points[1].velocities[0], 0.0);
  EXPECT_DOUBLE_EQ(msg.points[1].time_from_start.toSec(), 0.1);
  // A hold: only the braking point; a stop: no point (the controller holds where it is).
  CycleOutput hold = move;
  hold.command = CommandKind::kHold;
  msg = ToJointTrajectory(kNames, hold, 0.1, 1.0);
  ASSERT_EQ(msg.points.size(), 1u);
  EXPECT_DOUBLE_EQ(msg.points[0].positions[0], 1.01);
  EXPECT_DOUBLE_EQ(msg.points[0].time_from_start.toSec(), 0.2);
  CycleOutput stop;
  stop.command = CommandKind::kStop;
  EXPECT_TRUE(ToJointTrajectory(kNames, stop, 0.1, 1.0).points.empty());
}

}  // namespace
}  // namespace pruning_visp_servo
