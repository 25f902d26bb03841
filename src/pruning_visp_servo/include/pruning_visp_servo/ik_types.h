// The servo's kinematic vocabulary (the arm model of pruning_description, arm_kinematics.h),
// the pose error of the paper's IK, and the result and status types shared by the IK solvers.
// ROS-free.
#ifndef PRUNING_VISP_SERVO_IK_TYPES_H_
#define PRUNING_VISP_SERVO_IK_TYPES_H_

#include <string>

#include <Eigen/Geometry>

#include "pruning_description/arm_kinematics.h"
#include "pruning_description/eigen_kdl.h"

namespace pruning_visp_servo {

using pruning_description::ArmKinematics;
using pruning_description::kNumArmJoints;
using pruning_description::Matrix6d;
using pruning_description::ToEigen;
using pruning_description::ToKdl;
using pruning_description::Vector6d;

// Pose error of the paper's IK (docs/controller.md): [p_t - p_c ; Log_SO3(R_t R_c^T)], both poses
// in the same (root) frame; the rotation part is the rotation vector taking R_c to R_t, in the root
// frame.
Vector6d PoseError(const Eigen::Isometry3d& rootMtarget, const Eigen::Isometry3d& rootMcurrent);

// Log_SO3 as a rotation vector (axis * angle, angle in [0, pi]).
Eigen::Vector3d LogSo3(const Eigen::Matrix3d& rotation);

enum class IkStatus {
  kConverged,      // both residuals below tolerance, q within limits
  kMaxIterations,  // iteration budget spent before convergence
  kTimeout,        // wall-clock budget spent before convergence
  kNoSolution,     // the analytic solver found no candidate (target out of reach)
  kInvalidInput,   // NaN / inf in the target or the seed
};

std::string ToString(IkStatus status);

// Outcome of one IK solve: joints, effort spent and residuals of the returned q.
struct IkResult {
  Vector6d q = Vector6d::Zero();
  int iterations = 0;
  double position_residual = 0.0;  // |p_t - p(q)| [m]
  double rotation_residual = 0.0;  // |Log(R_t R(q)^T)| [rad]
  IkStatus status = IkStatus::kInvalidInput;
  bool ok() const { return status == IkStatus::kConverged; }
  // Residuals from a pose error [position; rotation] (PoseError of target and FK(q)).
  void SetResiduals(const Vector6d& pose_error) {
    position_residual = pose_error.head<3>().norm();
    rotation_residual = pose_error.tail<3>().norm();
  }
};

// The result every solver returns before solving: q = seed, status kInvalidInput when the
// target or the seed holds NaN / inf (the caller returns it at once), else kMaxIterations.
inline IkResult StartResult(const Eigen::Isometry3d& rootMtarget, const Vector6d& seed) {
  IkResult result;
  result.q = seed;
  const bool finite = seed.allFinite() && rootMtarget.matrix().allFinite();
  result.status = finite ? IkStatus::kMaxIterations : IkStatus::kInvalidInput;
  return result;
}

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_IK_TYPES_H_
