// Time scaling of one cycle's joint step to what the arm can follow. ROS-free.
//
// A law asks for a Cartesian camera step per cycle; the IK turns it into a joint step dq. When
// dq needs more joint velocity, or a larger change of velocity from the last cycle, than the
// arm has, the arm's controller clips each joint on its own and the camera leaves the law's
// path (at the start of an approach near a singularity: a jerk of several pixels per frame,
// enough to make a tracker slide). Scaling the whole dq by one factor keeps the joints in step,
// so the camera moves along the asked direction, only less far this cycle.
#ifndef PRUNING_VISP_SERVO_JOINT_MOTION_LIMITS_H_
#define PRUNING_VISP_SERVO_JOINT_MOTION_LIMITS_H_

#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {

struct JointMotionLimits {
  double max_velocity = 0.0;      // [rad/s] on every joint; <= 0: no limit
  double max_acceleration = 0.0;  // [rad/s^2] on every joint; <= 0: no limit
};

// The largest s in (0, 1] such that s * step keeps every joint within limits.max_velocity and
// changes each joint's velocity from previous_step / dt by at most max_acceleration * dt.
// When no s can (the law turned while the arm moves, a stop asked faster than the arm
// decelerates), the s within the velocity limit that exceeds the acceleration limit least.
// step, previous_step: joint changes over one period dt [rad].
double JointStepScale(const Vector6d& step, const Vector6d& previous_step, double dt,
                      const JointMotionLimits& limits);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_JOINT_MOTION_LIMITS_H_
