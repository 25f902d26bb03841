// Closed-form inverse kinematics of UR arms (standard DH, up to 8 solutions). ROS-free.
//
// Written from the DH structure (joints 2-4 parallel, spherical-like wrist offsets):
//   theta1 from the wrist centre p05 = p06 - d6 z6 and p05 . z1 = d4, z1 = (s1, -c1, 0);
//   theta5 from z6 . z1 = cos(theta5);  theta6 from z1 seen in frame 6 (free when sin5 = 0);
//   theta2, theta3, theta4 from the planar 3R chain in frame 1 (T14 = T01^-1 T06 T56^-1 T45^-1).
#ifndef PRUNING_VISP_SERVO_UR_ANALYTIC_IK_H_
#define PRUNING_VISP_SERVO_UR_ANALYTIC_IK_H_

#include <array>

#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {

// UR standard DH parameters; alpha = (pi/2, 0, 0, pi/2, -pi/2, 0) for every UR arm.
struct UrDhParameters {
  double d1 = 0.1625;
  double a2 = -0.425;
  double a3 = -0.3922;
  double d4 = 0.1333;
  double d5 = 0.0997;
  double d6 = 0.0996;
};

// baseMtool0 (DH frame 0 -> DH frame 6) at q.
Eigen::Isometry3d UrDhFk(const UrDhParameters& dh, const Vector6d& q);

// All closed-form solutions of baseMtool0, angles in (-pi, pi]. When |sin(theta5)| is below
// singular_threshold, theta6 is set to q6_hint (the wrist is singular, theta6 is free).
// Returns the number of solutions written (0..8).
int UrAnalyticIk(const UrDhParameters& dh, const Eigen::Isometry3d& baseMtool0, double q6_hint,
                 std::array<Vector6d, 8>* solutions, double singular_threshold = 1e-8);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_UR_ANALYTIC_IK_H_
