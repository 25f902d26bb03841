// The paper's iterative inverse kinematics (docs/controller.md, "The IK budget"), on a KDL chain.
// ROS-free.
//
// Per iteration, with e = [p_t - p_c ; Log_SO3(R_t R_c^T)] (root frame):
//   dq    = J^T (J J^T + lambda I)^-1 e,          lambda = 1e-4
//   alpha = clip(0.01 (1 + |e|), 0.001, 0.05),    alpha *= singular_step_scale if det(JJ^T) < 1e-6
//   step  = alpha dq, scaled down (direction kept) so that every |step_i| <= 0.1 rad and every
//           wrist |step_i| <= max_wrist_step ("wrist moves kept small")
//   q     = clamp(q + step, q_min, q_max)
// until |e_pos| < 1e-4 m and |e_rot| < 1e-3 rad, or 1000 iterations.
// J is the finite-difference Jacobian (the paper) or KDL's analytic one (option).
// Option predictor_step: full steps (alpha = 1, the same clamps), i.e. damped Gauss-Newton,
// while each reduces the error; the first that does not is undone and the paper's loop goes on
// from there. Why: with alpha ~ 0.01 each iteration removes ~1 % of the error, so a 3 mm
// servo step needs ~385 iterations (~1 ms); one full step leaves a second-order residual, but
// one that is often just above the tolerance, and the paper's loop then crawls for hundreds
// of iterations (the per-cycle p99 was ~900 us); a second full step ends it. Off = the
// paper's loop exactly. timeout_s is a wall-clock watchdog, not the budget.
#ifndef PRUNING_VISP_SERVO_PAPER_IK_SOLVER_H_
#define PRUNING_VISP_SERVO_PAPER_IK_SOLVER_H_

#include <memory>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarray.hpp>

#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {

enum class JacobianType { kFiniteDifference, kAnalytic };

// Settings of the paper's solver; the defaults are the paper's values.
struct PaperIkOptions {
  double damping = 1e-4;     // lambda of the damped pseudo-inverse
  double alpha_gain = 0.01;  // alpha = clip(alpha_gain (1 + |e|), alpha_min, alpha_max)
  double alpha_min = 0.001;
  double alpha_max = 0.05;
  double singular_det = 1e-6;        // det(J J^T) below this reduces the step ...
  double singular_step_scale = 0.5;  // ... by this factor (the paper does not say how much)
  double max_joint_step = 0.1;       // per iteration, any joint [rad]
  double max_wrist_step = 0.05;      // per iteration, wrist joints [rad]
  double position_tolerance = 1e-4;  // [m]
  double rotation_tolerance = 1e-3;  // [rad]
  int max_iterations = 1000;
  double timeout_s = 0.0;  // wall-clock budget; <= 0: none
  JacobianType jacobian = JacobianType::kFiniteDifference;
  double finite_difference_step = 1e-7;  // [rad]
  bool predictor_step = false;           // first iteration with alpha = 1 (see above)
};

// Damped-least-squares IK with the paper's step policy. Not thread-safe (scratch buffers).
class PaperIkSolver {
 public:
  // Throws std::invalid_argument on non-positive tolerances, steps or iteration budget.
  PaperIkSolver(std::shared_ptr<const ArmKinematics> arm, const PaperIkOptions& options);

  // rootMtarget: desired pose of the chain tip in the chain root; seed: starting joints.
  IkResult Solve(const Eigen::Isometry3d& rootMtarget, const Vector6d& seed);

  // Jacobians at q as the solver computes them (exposed for tests).
  Matrix6d FiniteDifferenceJacobian(const Vector6d& q);
  // The same about the tip pose rootMtip = Fk(q) the caller has already (one FK fewer).
  Matrix6d FiniteDifferenceJacobian(const Vector6d& q, const Eigen::Isometry3d& rootMtip);
  Matrix6d AnalyticJacobian(const Vector6d& q);

  const PaperIkOptions& options() const { return options_; }
  const ArmKinematics& arm() const { return *arm_; }

 private:
  Eigen::Isometry3d Fk(const Vector6d& q);

  std::shared_ptr<const ArmKinematics> arm_;
  PaperIkOptions options_;
  KDL::ChainFkSolverPos_recursive fk_solver_;
  KDL::ChainJntToJacSolver jac_solver_;
  KDL::JntArray joints_;
  KDL::Jacobian jacobian_;
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_PAPER_IK_SOLVER_H_
