#include "pruning_visp_servo/joint_motion_limits.h"

#include <algorithm>
#include <cmath>

namespace pruning_visp_servo {

double JointStepScale(const Vector6d& step, const Vector6d& previous_step, double dt,
                      const JointMotionLimits& limits) {
  if (!(dt > 0.0)) return 1.0;
  // Every constraint is |s * step_i - center_i| <= radius_i: an interval of s per joint.
  double low = 0.0, high = 1.0, velocity_high = 1.0;
  bool feasible = true;
  auto constrain = [&](double step_i, double center_i, double radius, double* upper) {
    if (std::abs(step_i) < 1e-12) {
      if (std::abs(center_i) > radius) feasible = false;
      return;
    }
    double a = (center_i - radius) / step_i, b = (center_i + radius) / step_i;
    if (a > b) std::swap(a, b);
    low = std::max(low, a);
    *upper = std::min(*upper, b);
  };
  for (int i = 0; i < kNumArmJoints; ++i) {
    if (limits.max_velocity > 0.0) {
      constrain(step[i], 0.0, limits.max_velocity * dt, &velocity_high);
      high = std::min(high, velocity_high);
    }
    if (limits.max_acceleration > 0.0) {
      constrain(step[i], previous_step[i], limits.max_acceleration * dt * dt, &high);
    }
  }
  if (feasible && low <= high && high > 0.0) return high;
  if (!(limits.max_acceleration > 0.0)) return std::max(0.0, velocity_high);
  // No factor meets every limit (the law turned while the arm moves, or asks a stop faster
  // than the arm decelerates): the factor within the velocity limit whose largest excess over
  // an acceleration limit (relative to it) is smallest. That excess is convex in s.
  const double radius = limits.max_acceleration * dt * dt;
  auto excess = [&](double s) {
    double worst = 0.0;
    for (int i = 0; i < kNumArmJoints; ++i) {
      worst = std::max(worst, std::abs(s * step[i] - previous_step[i]) - radius);
    }
    return worst;
  };
  double a = 0.0, b = std::max(0.0, velocity_high);
  for (int iteration = 0; iteration < 100 && b - a > 1e-12; ++iteration) {
    const double m1 = a + (b - a) / 3.0, m2 = b - (b - a) / 3.0;
    if (excess(m1) <= excess(m2))
      b = m2;
    else
      a = m1;
  }
  return 0.5 * (a + b);
}

}  // namespace pruning_visp_servo
