// The servoed target's motion, estimated from its tracked pixel and depth, so that a law can
// follow a swaying branch (docs/controller.md, "Motion compensation"). ROS-free.
//
// One constant-velocity Kalman filter per axis of a frame fixed to the robot base. Each
// measurement is the target's position there at the image's capture time (the camera pose at
// that time, from the joint states, times the back-projected pixel and depth). The filter
// restarts when a measurement jumps (the tracker re-acquired the point elsewhere) or after a
// gap without measurements.
#ifndef PRUNING_VISP_SERVO_TARGET_MOTION_H_
#define PRUNING_VISP_SERVO_TARGET_MOTION_H_

#include <array>

#include <Eigen/Core>

namespace pruning_visp_servo {

// Parameter keys are those of config/visp_servo.yaml, motion_compensation/.
struct TargetMotionParams {
  bool enabled = false;  // enabled: the laws follow the estimated motion; false = plain laws
  // acceleration_noise: spectral density q of the white acceleration the filter allows
  // [m^2/s^3]. A 1 cm sway at 0.5 Hz accelerates the point by up to 0.1 m/s^2.
  double acceleration_noise = 0.004;
  double pixel_noise = 0.15;          // pixel_noise: the tracked pixel's noise [px]
  double depth_noise_at_1m = 0.0012;  // depth_noise_at_1m: depth sigma at 1 m, grows as Z^2 [m]
  double min_depth_noise = 0.0003;    // min_depth_noise: floor of the depth sigma [m]
  // jump_distance: a measurement this far from the prediction restarts the filter (the
  // tracker re-acquired its point elsewhere) [m]
  double jump_distance = 0.005;
  double max_gap = 0.3;  // max_gap: no measurement this long restarts [s]
  int min_updates = 6;   // min_updates: measurements before the motion is used
  // prediction_lead: the law steps toward the target predicted this far past the cycle's
  // clock (the arm realises a command about a period later; 0.05 s gave no gain at 1 Hz on
  // the development seeds) [s]
  double prediction_lead = 0.0;
  // After the stop the arm follows the target; the cut is decided once the target (predicted
  // to now, seen from the camera as it is now) has been within cut_tolerance [m] of the cutting
  // point for cut_settle_cycles cycles in a row, or after max_follow_time [s]; the shear then
  // closes cut_closing_time [s] later, the arm following until then, and E_pos is taken there.
  double cut_tolerance = 0.002;
  int cut_settle_cycles = 1;
  double max_follow_time = 1.0;
  double cut_closing_time = 0.1;
};

class TargetMotionEstimator {
 public:
  explicit TargetMotionEstimator(const TargetMotionParams& params) : params_(params) {}

  void Reset() { updates_ = 0; }
  // The target measured at time t [s]: position [m] and its per-axis sigma [m], in the
  // filter's frame. False when the measurement restarted the filter (first one, a gap, a jump).
  bool Update(double t, const Eigen::Vector3d& position, const Eigen::Vector3d& sigma);
  // True once min_updates measurements are in since the last restart.
  bool ready() const { return updates_ >= params_.min_updates; }
  int updates() const { return updates_; }
  double last_time() const { return last_time_; }
  // Extrapolated to time t (constant velocity) [m]; the last estimate itself at last_time().
  Eigen::Vector3d PositionAt(double t) const;
  Eigen::Vector3d velocity() const;  // [m/s]

 private:
  struct Axis {
    Eigen::Vector2d state = Eigen::Vector2d::Zero();  // position, velocity
    Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  };
  void Restart(double t, const Eigen::Vector3d& position, const Eigen::Vector3d& sigma);

  TargetMotionParams params_;
  std::array<Axis, 3> axes_;
  double last_time_ = 0.0;
  int updates_ = 0;
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_TARGET_MOTION_H_
