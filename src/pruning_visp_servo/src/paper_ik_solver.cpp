#include "pruning_visp_servo/paper_ik_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace pruning_visp_servo {

std::string ToString(IkStatus status) {
  switch (status) {
    case IkStatus::kConverged:
      return "converged";
    case IkStatus::kMaxIterations:
      return "max_iterations";
    case IkStatus::kTimeout:
      return "timeout";
    case IkStatus::kNoSolution:
      return "no_solution";
    case IkStatus::kInvalidInput:
      return "invalid_input";
  }
  return "unknown";
}

Eigen::Vector3d LogSo3(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);
  return angle_axis.angle() * angle_axis.axis();
}

Vector6d PoseError(const Eigen::Isometry3d& rootMtarget, const Eigen::Isometry3d& rootMcurrent) {
  Vector6d error;
  error.head<3>() = rootMtarget.translation() - rootMcurrent.translation();
  error.tail<3>() = LogSo3(rootMtarget.linear() * rootMcurrent.linear().transpose());
  return error;
}

PaperIkSolver::PaperIkSolver(std::shared_ptr<const ArmKinematics> arm,
                             const PaperIkOptions& options)
    : arm_(std::move(arm)),
      options_(options),
      fk_solver_(arm_->chain()),
      jac_solver_(arm_->chain()),
      joints_(kNumArmJoints),
      jacobian_(kNumArmJoints) {
  if (!(options_.damping >= 0.0) || !(options_.alpha_min > 0.0) ||
      !(options_.alpha_max >= options_.alpha_min) || !(options_.alpha_gain > 0.0) ||
      !(options_.max_joint_step > 0.0) || !(options_.max_wrist_step > 0.0) ||
      !(options_.position_tolerance > 0.0) || !(options_.rotation_tolerance > 0.0) ||
      options_.max_iterations < 1 || !(options_.finite_difference_step > 0.0) ||
      !(options_.singular_step_scale > 0.0 && options_.singular_step_scale <= 1.0)) {
    throw std::invalid_argument("PaperIkSolver: invalid options");
  }
}

Eigen::Isometry3d PaperIkSolver::Fk(const Vector6d& q) {
  joints_.data = q;
  KDL::Frame frame;
  fk_solver_.JntToCart(joints_, frame);
  return ToEigen(frame);
}

Matrix6d PaperIkSolver::FiniteDifferenceJacobian(const Vector6d& q) {
  return FiniteDifferenceJacobian(q, Fk(q));
}

Matrix6d PaperIkSolver::FiniteDifferenceJacobian(const Vector6d& q,
                                                 const Eigen::Isometry3d& rootMtip) {
  // Column i: the pose change for a small move of joint i, in the same coordinates as the
  // pose error (translation of the tip and rotation vector, both in the root frame).
  const double h = options_.finite_difference_step;
  Matrix6d jacobian;
  for (int i = 0; i < kNumArmJoints; ++i) {
    Vector6d q_plus = q;
    q_plus[i] += h;
    jacobian.col(i) = PoseError(Fk(q_plus), rootMtip) / h;
  }
  return jacobian;
}

Matrix6d PaperIkSolver::AnalyticJacobian(const Vector6d& q) {
  joints_.data = q;
  jac_solver_.JntToJac(joints_, jacobian_);
  return jacobian_.data;
}

IkResult PaperIkSolver::Solve(const Eigen::Isometry3d& rootMtarget, const Vector6d& seed) {
  IkResult result = StartResult(rootMtarget, seed);
  if (result.status == IkStatus::kInvalidInput) return result;
  const auto start = std::chrono::steady_clock::now();
  Vector6d q = arm_->ClampToLimits(seed);
  const Vector6d& lower = arm_->lower_limits();
  const Vector6d& upper = arm_->upper_limits();
  const std::vector<bool>& is_wrist = arm_->is_wrist();
  Eigen::Isometry3d rootMtip = Fk(q);
  Vector6d error = PoseError(rootMtarget, rootMtip);
  int iteration = 0;
  result.status = IkStatus::kMaxIterations;
  // predictor_step: full (alpha = 1) damped Gauss-Newton steps while each one reduces the
  // error (measured in tolerances); the first that does not is undone and the paper's loop
  // takes over from there.
  bool full_steps = options_.predictor_step;
  auto in_tolerances = [this](const Vector6d& e) {
    return std::hypot(e.head<3>().norm() / options_.position_tolerance,
                      e.tail<3>().norm() / options_.rotation_tolerance);
  };
  while (true) {
    const double position_error = error.head<3>().norm();
    const double rotation_error = error.tail<3>().norm();
    if (position_error < options_.position_tolerance &&
        rotation_error < options_.rotation_tolerance) {
      result.status = IkStatus::kConverged;
      break;
    }
    if (iteration >= options_.max_iterations) break;
    // A wall-clock watchdog only (results must not depend on the machine's load): the budget
    // is the iteration count.
    if (options_.timeout_s > 0.0 && (iteration & 7) == 0 && iteration > 0) {
      const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
      if (elapsed.count() > options_.timeout_s) {
        result.status = IkStatus::kTimeout;
        break;
      }
    }
    ++iteration;

    const Matrix6d jacobian = options_.jacobian == JacobianType::kAnalytic
                                  ? AnalyticJacobian(q)
                                  : FiniteDifferenceJacobian(q, rootMtip);
    const Matrix6d jjt = jacobian * jacobian.transpose();
    const Matrix6d damped = jjt + options_.damping * Matrix6d::Identity();
    const Vector6d dq = jacobian.transpose() * damped.ldlt().solve(error);

    double alpha = full_steps ? 1.0
                              : std::clamp(options_.alpha_gain * (1.0 + error.norm()),
                                           options_.alpha_min, options_.alpha_max);
    if (jjt.determinant() < options_.singular_det) alpha *= options_.singular_step_scale;
    Vector6d step = alpha * dq;
    double scale = 1.0;
    for (int i = 0; i < kNumArmJoints; ++i) {
      const double limit = is_wrist[i] ? std::min(options_.max_wrist_step, options_.max_joint_step)
                                       : options_.max_joint_step;
      const double magnitude = std::abs(step[i]);
      if (magnitude > limit) scale = std::min(scale, limit / magnitude);
    }
    step *= scale;
    const Vector6d q_next = (q + step).cwiseMax(lower).cwiseMin(upper);
    const Eigen::Isometry3d rootMtip_next = Fk(q_next);
    const Vector6d error_next = PoseError(rootMtarget, rootMtip_next);
    if (full_steps && in_tolerances(error_next) >= in_tolerances(error)) {
      full_steps = false;  // undone; the paper's loop goes on from q
      continue;
    }
    q = q_next;
    rootMtip = rootMtip_next;
    error = error_next;
  }
  result.q = q;
  result.iterations = iteration;
  result.SetResiduals(error);
  return result;
}

}  // namespace pruning_visp_servo
