// Result and status types shared by the IK solvers. ROS-free.
#ifndef PRUNING_VISP_SERVO_IK_TYPES_H_
#define PRUNING_VISP_SERVO_IK_TYPES_H_

#include <string>

#include "pruning_visp_servo/arm_model.h"

namespace pruning_visp_servo {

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
