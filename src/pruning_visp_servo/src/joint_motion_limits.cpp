#include "pruning_visp_servo/joint_motion_limits.h"

#include <algorithm>
#include <cmath>

namespace pruning_visp_servo {

double JointStepScale(const Vector6d& step, const Vector6d& previous_step, double dt,
                      const JointMotionLimits& limits) {
  if (!(dt > 0.0)) return 1.0;
  // Every constraint is |s * step_i - center_i| <= radius_i: an interval of s per joint.
  double low = 0.0, high = 1.0;
  auto constrain = [&](double step_i, double center_i, double radius) {
    if (std::abs(step_i) < 1e-12) {
      if (std::abs(center_i) > radius) low = 2.0;  // unsatisfiable by scaling: give up
      return;
    }
    double a = (center_i - radius) / step_i, b = (center_i + radius) / step_i;
    if (a > b) std::swap(a, b);
    low = std::max(low, a);
    high = std::min(high, b);
  };
  for (int i = 0; i < kNumJoints; ++i) {
    if (limits.max_velocity > 0.0) constrain(step[i], 0.0, limits.max_velocity * dt);
    if (limits.max_acceleration > 0.0) {
      constrain(step[i], previous_step[i], limits.max_acceleration * dt * dt);
    }
  }
  if (low > high || high <= 0.0) return 1.0;
  return high;
}

}  // namespace pruning_visp_servo
