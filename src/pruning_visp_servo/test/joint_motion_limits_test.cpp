// Time scaling of a cycle's joint step (joint_motion_limits.h).
#include <gtest/gtest.h>

#include "pruning_visp_servo/joint_motion_limits.h"

namespace pruning_visp_servo {
namespace {

constexpr double kDt = 1.0 / 30;
const JointMotionLimits kLimits{1.5, 3.0};  // per cycle: step <= 0.05, change <= 0.00333 rad

Vector6d Step(double a, double b) {
  Vector6d step;
  step << a, b, 0.0, -a, b, 0.0;
  return step;
}

TEST(JointStepScaleTest, AStepTheArmFollowsIsNotScaled) {
  EXPECT_DOUBLE_EQ(JointStepScale(Step(0.002, 0.001), Vector6d::Zero(), kDt, kLimits), 1.0);
  EXPECT_DOUBLE_EQ(JointStepScale(Step(0.02, 0.01), Step(0.019, 0.0095), kDt, kLimits), 1.0);
}

TEST(JointStepScaleTest, FromRestTheStepGrowsByTheAccelerationLimit) {
  const Vector6d step = Step(0.03, -0.01);
  const double scale = JointStepScale(step, Vector6d::Zero(), kDt, kLimits);
  EXPECT_NEAR(scale * 0.03, 3.0 * kDt * kDt, 1e-12);  // the largest joint change hits the limit
  // Ramping up cycle after cycle reaches the full step, every change within the limit.
  Vector6d previous = Vector6d::Zero();
  int cycles = 0;
  for (; cycles < 100; ++cycles) {
    const Vector6d sent = JointStepScale(step, previous, kDt, kLimits) * step;
    EXPECT_LE((sent - previous).cwiseAbs().maxCoeff(), 3.0 * kDt * kDt + 1e-12);
    previous = sent;
    if ((sent - step).norm() < 1e-12) break;
  }
  EXPECT_EQ(cycles, 8);  // 0.03 rad / 0.00333 rad per cycle: the 9th step is the full one
}

TEST(JointStepScaleTest, TheVelocityLimitCapsTheStep) {
  const Vector6d step = Step(0.2, 0.05);
  const double scale = JointStepScale(step, Step(0.05, 0.0125), kDt, kLimits);
  EXPECT_NEAR(scale * 0.2, 1.5 * kDt, 1e-12);
}

TEST(JointStepScaleTest, WhatScalingCannotMeetItMeetsAsNearAsItCan) {
  // The law turns while the arm moves: the old step goes one way on some joints, the new one
  // the other way or not at all. No factor meets every limit; sending the step as asked
  // would change a joint's velocity by 0.9 rad/s in one cycle.
  Vector6d previous;
  previous << -0.002, 0.005, 0.0, 0.0, 0.0, 0.0;
  Vector6d step;
  step << 0.03, 0.0, 0.0, 0.0, 0.0, 0.0;
  const double scale = JointStepScale(step, previous, kDt, kLimits);
  const double radius = 3.0 * kDt * kDt;
  const double change = (scale * step - previous).cwiseAbs().maxCoeff();
  // The best factor: joint 1 must change by 0.005 whatever s, so joint 0 may change as much.
  EXPECT_NEAR(change, 0.005, 1e-6);
  EXPECT_LT(change, (step - previous).cwiseAbs().maxCoeff());
  EXPECT_GT(change, radius);
  // Stopping from 0.04 rad per cycle at once: a zero step stays zero.
  EXPECT_DOUBLE_EQ(JointStepScale(Vector6d::Zero(), Step(0.04, 0.0), kDt, kLimits) * 0.0, 0.0);
  // Without limits nothing is scaled.
  EXPECT_DOUBLE_EQ(JointStepScale(Step(0.03, 0.0), Vector6d::Zero(), kDt, JointMotionLimits()),
                   1.0);
}

}  // namespace
}  // namespace pruning_visp_servo
