#include "pruning_visp_servo/fast_ik_solver.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <stdexcept>

#include <Eigen/Cholesky>

namespace pruning_visp_servo {

FastIkSolver::FastIkSolver(std::shared_ptr<const ArmKinematics> arm, const FastIkOptions& options)
    : arm_(std::move(arm)),
      options_(options),
      fk_solver_(arm_->chain()),
      jac_solver_(arm_->chain()),
      joints_(kNumArmJoints),
      jacobian_(kNumArmJoints) {
  if (!(options_.position_tolerance > 0.0) || !(options_.rotation_tolerance > 0.0) ||
      options_.newton_iterations < 0 || !(options_.max_joint_step > 0.0)) {
    throw std::invalid_argument("FastIkSolver: invalid options");
  }
  rootMdhbase_ = arm_->FixedTransform(arm_->root_link(), options_.dh_base_link);
  dhtoolMtip_ = arm_->FixedTransform(options_.dh_tool_link, arm_->tip_link());
  tipMdhtool_ = dhtoolMtip_.inverse();
  // The closed form is only valid if the URDF chain is the DH chain: check it.
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    Vector6d q;
    for (int i = 0; i < kNumArmJoints; ++i) {
      q[i] = std::uniform_real_distribution<double>(-M_PI, M_PI)(rng);
    }
    const Eigen::Isometry3d from_dh = rootMdhbase_ * UrDhFk(options_.dh, q) * dhtoolMtip_;
    const Vector6d error = PoseError(from_dh, arm_->Fk(q));
    if (error.norm() > 1e-6) {
      throw std::runtime_error("FastIkSolver: the URDF chain " + arm_->root_link() + " -> " +
                               arm_->tip_link() + " does not match the UR DH parameters");
    }
  }
}

Eigen::Isometry3d FastIkSolver::Fk(const Vector6d& q) {
  joints_.data = q;
  KDL::Frame frame;
  fk_solver_.JntToCart(joints_, frame);
  return ToEigen(frame);
}

bool FastIkSolver::MapIntoLimits(const Vector6d& seed, Vector6d* q) const {
  const Vector6d& lower = arm_->lower_limits();
  const Vector6d& upper = arm_->upper_limits();
  for (int i = 0; i < kNumArmJoints; ++i) {
    // Candidate nearest the seed, then the neighbours one turn away, first admissible wins.
    const double nearest = (*q)[i] + 2.0 * M_PI * std::round((seed[i] - (*q)[i]) / (2.0 * M_PI));
    double best = 0.0;
    double best_distance = INFINITY;
    for (int k = -1; k <= 1; ++k) {
      const double candidate = nearest + 2.0 * M_PI * k;
      if (candidate < lower[i] - 1e-9 || candidate > upper[i] + 1e-9) continue;
      const double distance = std::abs(candidate - seed[i]);
      if (distance < best_distance) {
        best_distance = distance;
        best = candidate;
      }
    }
    if (!std::isfinite(best_distance)) return false;
    (*q)[i] = std::clamp(best, lower[i], upper[i]);
  }
  return true;
}

IkResult FastIkSolver::Refine(const Eigen::Isometry3d& rootMtarget, const Vector6d& start) {
  IkResult result;
  Vector6d q = arm_->ClampToLimits(start);
  Vector6d error = PoseError(rootMtarget, Fk(q));
  int iteration = 0;
  result.status = IkStatus::kMaxIterations;
  while (true) {
    if (error.head<3>().norm() < options_.position_tolerance &&
        error.tail<3>().norm() < options_.rotation_tolerance) {
      result.status = IkStatus::kConverged;
      break;
    }
    if (iteration >= options_.newton_iterations) break;
    ++iteration;
    joints_.data = q;
    jac_solver_.JntToJac(joints_, jacobian_);
    const Matrix6d& jacobian = jacobian_.data;
    const Matrix6d damped =
        jacobian * jacobian.transpose() + options_.damping * Matrix6d::Identity();
    Vector6d step = jacobian.transpose() * damped.ldlt().solve(error);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > options_.max_joint_step) step *= options_.max_joint_step / largest;
    q = arm_->ClampToLimits(q + step);
    error = PoseError(rootMtarget, Fk(q));
  }
  result.q = q;
  result.iterations = iteration;
  result.SetResiduals(error);
  return result;
}

IkResult FastIkSolver::Solve(const Eigen::Isometry3d& rootMtarget, const Vector6d& seed) {
  IkResult failure = StartResult(rootMtarget, seed);
  if (failure.status == IkStatus::kInvalidInput) return failure;
  const auto start = std::chrono::steady_clock::now();
  { failure.SetResiduals(PoseError(rootMtarget, Fk(arm_->ClampToLimits(seed)))); }
  const Eigen::Isometry3d dhbaseMdhtool = rootMdhbase_.inverse() * rootMtarget * tipMdhtool_;
  std::array<Vector6d, 8> solutions;
  const int count = UrAnalyticIk(options_.dh, dhbaseMdhtool, seed[5], &solutions);
  // Admissible candidates, nearest (weighted) to the seed first.
  std::array<std::pair<double, int>, 8> order;
  int admissible = 0;
  for (int s = 0; s < count; ++s) {
    if (!MapIntoLimits(seed, &solutions[s])) continue;
    double distance = 0.0;
    for (int i = 0; i < kNumArmJoints; ++i) {
      const double weight = arm_->is_wrist()[i] ? options_.wrist_weight : 1.0;
      distance += weight * std::pow(solutions[s][i] - seed[i], 2);
    }
    order[admissible++] = {distance, s};
  }
  std::sort(order.begin(), order.begin() + admissible);
  failure.status = count == 0 ? IkStatus::kNoSolution : IkStatus::kMaxIterations;
  int total_iterations = 0;
  for (int k = 0; k < admissible; ++k) {
    IkResult result = Refine(rootMtarget, solutions[order[k].second]);
    total_iterations += result.iterations;
    result.iterations = total_iterations;
    if (result.ok()) return result;
    if (k == 0 || result.position_residual < failure.position_residual) failure = result;
    if (options_.timeout_s > 0.0) {
      const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
      if (elapsed.count() > options_.timeout_s) {
        failure.status = IkStatus::kTimeout;
        return failure;
      }
    }
  }
  // Near singular wrists the closed form can be inaccurate: Newton from the seed as a fallback.
  if (count > 0) {
    IkResult result = Refine(rootMtarget, seed);
    result.iterations += total_iterations;
    if (result.ok()) return result;
  }
  return failure;
}

}  // namespace pruning_visp_servo
