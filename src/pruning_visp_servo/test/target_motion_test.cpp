// The target-motion estimator and the joint history alone (docs/controller.md, "Motion
// compensation"): a swaying point measured with noise, a still one, jumps and gaps.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "pruning_visp_servo/joint_history.h"
#include "pruning_visp_servo/target_motion.h"

namespace pruning_visp_servo {
namespace {

constexpr double kDt = 1.0 / 30;
constexpr double kPi = 3.14159265358979323846;

// A point swaying 1 cm at 0.5 Hz along x and 0.5 cm along z, around (0.1, 0, 0.5).
Eigen::Vector3d Sway(double t) {
  const double w = 2.0 * kPi * 0.5;
  return Eigen::Vector3d(0.1 + 0.01 * std::sin(w * t), 0.0, 0.5 + 0.005 * std::sin(w * t + 1.0));
}
Eigen::Vector3d SwayVelocity(double t) {
  const double w = 2.0 * kPi * 0.5;
  return Eigen::Vector3d(0.01 * w * std::cos(w * t), 0.0, 0.005 * w * std::cos(w * t + 1.0));
}

// Root mean square of the samples.
double Rms(const std::vector<double>& samples) {
  double sum = 0.0;
  for (double sample : samples) sum += sample * sample;
  return samples.empty() ? NAN : std::sqrt(sum / samples.size());
}

TEST(TargetMotionTest, FollowsASwayingPointMeasuredWithNoise) {
  TargetMotionParams params;
  TargetMotionEstimator estimator(params);
  std::mt19937 rng(4);
  const Eigen::Vector3d sigma(0.0001, 0.0001, 0.0004);  // as measured in the simulator
  std::vector<double> velocity_errors, predicted_errors, unpredicted_errors;
  for (int k = 0; k < 300; ++k) {
    const double t = k * kDt;
    Eigen::Vector3d measured = Sway(t);
    for (int i = 0; i < 3; ++i) measured[i] += std::normal_distribution<double>(0, sigma[i])(rng);
    estimator.Update(t, measured, sigma);
    if (k < 45) continue;  // after 1.5 s
    ASSERT_TRUE(estimator.ready());
    velocity_errors.push_back((estimator.velocity() - SwayVelocity(t)).norm());
    // One camera latency ahead (0.066 s) plus half a control period.
    const double ahead = t + 0.083;
    predicted_errors.push_back((estimator.PositionAt(ahead) - Sway(ahead)).norm());
    unpredicted_errors.push_back((measured - Sway(ahead)).norm());
  }
  // Peak speed 3.5 cm/s. The prediction is within 1.3 mm (rms; the measurement noise alone
  // is 0.42 mm), where the last measurement as it is lies 1.5 times as far off or more.
  std::printf("rms velocity error %.4f m/s, prediction %.5f m, unpredicted %.5f m\n",
              Rms(velocity_errors), Rms(predicted_errors), Rms(unpredicted_errors));
  EXPECT_LT(Rms(velocity_errors), 0.011);
  EXPECT_LT(Rms(predicted_errors), 0.0013);
  EXPECT_GT(Rms(unpredicted_errors), 1.5 * Rms(predicted_errors));
}

TEST(TargetMotionTest, AStillPointHasNoVelocityAndIsNotUsedBeforeMinUpdates) {
  TargetMotionParams params;
  TargetMotionEstimator estimator(params);
  std::mt19937 rng(9);
  const Eigen::Vector3d sigma(0.0001, 0.0001, 0.0004);  // as measured in the simulator
  std::vector<double> speeds, position_errors;
  for (int k = 0; k < 150; ++k) {
    EXPECT_EQ(estimator.ready(), k >= params.min_updates);
    Eigen::Vector3d measured(0.0, 0.2, 0.4);
    for (int i = 0; i < 3; ++i) measured[i] += std::normal_distribution<double>(0, sigma[i])(rng);
    estimator.Update(k * kDt, measured, sigma);
    if (k < 60) continue;
    speeds.push_back(estimator.velocity().norm());
    position_errors.push_back(
        (estimator.PositionAt(k * kDt) - Eigen::Vector3d(0, 0.2, 0.4)).norm());
  }
  EXPECT_LT(Rms(speeds), 0.011);
  // Smoother than one measurement (0.42 mm rms).
  EXPECT_LT(Rms(position_errors), 0.0004);
}

TEST(TargetMotionTest, AJumpOrAGapRestartsTheEstimate) {
  TargetMotionParams params;
  TargetMotionEstimator estimator(params);
  const Eigen::Vector3d sigma = Eigen::Vector3d::Constant(0.0005);
  EXPECT_FALSE(estimator.Update(0.0, Eigen::Vector3d(0, 0, 0.5), sigma)) << "first = restart";
  for (int k = 1; k < 20; ++k) {
    EXPECT_TRUE(estimator.Update(k * kDt, Eigen::Vector3d(0.001 * k, 0, 0.5), sigma));
  }
  EXPECT_TRUE(estimator.ready());
  EXPECT_NEAR(estimator.velocity().x(), 0.03, 0.003);
  // The tracker re-acquires 1 cm away (beyond jump_distance): a restart, no velocity from the jump.
  EXPECT_FALSE(estimator.Update(20 * kDt, Eigen::Vector3d(0.03, 0, 0.5), sigma));
  EXPECT_FALSE(estimator.ready());
  EXPECT_EQ(estimator.velocity().norm(), 0.0);
  for (int k = 21; k < 30; ++k) estimator.Update(k * kDt, Eigen::Vector3d(0.03, 0, 0.5), sigma);
  EXPECT_TRUE(estimator.ready());
  // No measurement for longer than max_gap: the old motion is not extrapolated over it.
  EXPECT_FALSE(
      estimator.Update(29 * kDt + params.max_gap + 0.01, Eigen::Vector3d(0.03, 0, 0.5), sigma));
  EXPECT_EQ(estimator.updates(), 1);
  // Nor is a measurement from the past or a NaN one taken.
  EXPECT_FALSE(estimator.Update(0.5, Eigen::Vector3d(0.03, 0, 0.5), sigma));
  EXPECT_FALSE(estimator.Update(5.0, Eigen::Vector3d(NAN, 0, 0.5), sigma));
}

TEST(JointHistoryTest, InterpolatesBetweenStatesAndRefusesWhatItDoesNotCover) {
  JointHistory history(1.0);
  Vector6d q;
  EXPECT_FALSE(history.At(0.0, &q));
  for (int k = 0; k <= 60; ++k) history.Add(k * kDt, Vector6d::Constant(0.01 * k));
  ASSERT_TRUE(history.At(30.5 * kDt, &q));
  EXPECT_NEAR(q[0], 0.305, 1e-12);
  ASSERT_TRUE(history.At(60 * kDt, &q));
  EXPECT_NEAR(q[3], 0.60, 1e-12);
  EXPECT_FALSE(history.At(61 * kDt, &q)) << "after the newest state";
  EXPECT_FALSE(history.At(0.5 * kDt, &q)) << "older than the span kept";
  EXPECT_LE(history.size(), 31u);
  // A clock jump back (a reset simulator): the history starts again.
  history.Add(0.0, Vector6d::Zero());
  EXPECT_EQ(history.size(), 1u);
  EXPECT_FALSE(history.At(30 * kDt, &q));
}

}  // namespace
}  // namespace pruning_visp_servo
