#include "pruning_visp_servo/target_motion.h"

#include <cmath>

namespace pruning_visp_servo {
namespace {

// A restarted axis knows its position to the measurement's sigma and its velocity to this:
// the fastest sway the scenarios make (2 cm at 1 Hz: 0.13 m/s).
constexpr double kInitialVelocitySigma = 0.15;  // [m/s]

}  // namespace

void TargetMotionEstimator::Restart(double t, const Eigen::Vector3d& position,
                                    const Eigen::Vector3d& sigma) {
  for (int i = 0; i < 3; ++i) {
    axes_[i].state << position[i], 0.0;
    axes_[i].covariance << sigma[i] * sigma[i], 0.0, 0.0,
        kInitialVelocitySigma * kInitialVelocitySigma;
  }
  last_time_ = t;
  updates_ = 1;
}

bool TargetMotionEstimator::Update(double t, const Eigen::Vector3d& position,
                                   const Eigen::Vector3d& sigma) {
  const double dt = t - last_time_;
  if (updates_ == 0 || !(dt >= 0.0) || dt > params_.max_gap || !position.allFinite()) {
    if (position.allFinite()) Restart(t, position, sigma);
    return false;
  }
  // Predict every axis to t (white-acceleration model); a jump restarts the whole estimate.
  const double q = params_.acceleration_noise;
  Eigen::Matrix2d transition;
  transition << 1.0, dt, 0.0, 1.0;
  Eigen::Matrix2d process;
  process << q * dt * dt * dt / 3.0, q * dt * dt / 2.0, q * dt * dt / 2.0, q * dt;
  std::array<Axis, 3> predicted = axes_;
  Eigen::Vector3d innovation;
  for (int i = 0; i < 3; ++i) {
    predicted[i].state = transition * axes_[i].state;
    predicted[i].covariance = transition * axes_[i].covariance * transition.transpose() + process;
    innovation[i] = position[i] - predicted[i].state[0];
  }
  if (innovation.norm() > params_.jump_distance) {
    Restart(t, position, sigma);
    return false;
  }
  for (int i = 0; i < 3; ++i) {
    Axis& axis = predicted[i];
    const double innovation_variance = axis.covariance(0, 0) + sigma[i] * sigma[i];
    const Eigen::Vector2d gain = axis.covariance.col(0) / innovation_variance;
    axis.state += gain * innovation[i];
    axis.covariance -= gain * axis.covariance.row(0);
  }
  axes_ = predicted;
  last_time_ = t;
  ++updates_;
  return true;
}

Eigen::Vector3d TargetMotionEstimator::PositionAt(double t) const {
  Eigen::Vector3d position;
  for (int i = 0; i < 3; ++i) {
    position[i] = axes_[i].state[0] + axes_[i].state[1] * (t - last_time_);
  }
  return position;
}

Eigen::Vector3d TargetMotionEstimator::velocity() const {
  return Eigen::Vector3d(axes_[0].state[1], axes_[1].state[1], axes_[2].state[1]);
}

}  // namespace pruning_visp_servo
