#include "pruning_sim/joint_controller.h"

#include <cmath>
#include <stdexcept>

namespace pruning_sim {

namespace {
constexpr double kSubstep = 0.002;  // [s]
}  // namespace

JointController::JointController(const std::vector<JointLimit>& limits) : limits_(limits) {
  if (limits.empty()) throw std::invalid_argument("JointController: no joints");
  for (const JointLimit& l : limits) {
    if (!(l.max_position > l.min_position) || !(l.max_velocity > 0) || !(l.max_acceleration > 0)) {
      throw std::invalid_argument("JointController: need min < max position and positive velocity and acceleration limits");
    }
  }
  const int n = static_cast<int>(limits.size());
  q_ = Eigen::VectorXd::Zero(n);
  v_ = Eigen::VectorXd::Zero(n);
  target_ = Eigen::VectorXd::Zero(n);
  Reset(Clamp(q_));
}

Eigen::VectorXd JointController::Clamp(const Eigen::VectorXd& q) const {
  if (q.size() != static_cast<int>(limits_.size())) {
    throw std::invalid_argument("JointController: wrong number of joint positions");
  }
  Eigen::VectorXd out = q;
  for (int i = 0; i < q.size(); ++i) {
    if (!std::isfinite(q[i])) throw std::invalid_argument("JointController: non-finite joint position");
    out[i] = std::min(limits_[i].max_position, std::max(limits_[i].min_position, q[i]));
  }
  return out;
}

void JointController::Reset(const Eigen::VectorXd& q) {
  q_ = Clamp(q);
  target_ = q_;
  v_.setZero();
}

void JointController::SetTarget(const Eigen::VectorXd& target) { target_ = Clamp(target); }

void JointController::Step(double dt) {
  if (!(dt > 0)) throw std::invalid_argument("JointController::Step: dt must be > 0");
  // Integrate at the UR controller's 500 Hz so the discrete braking profile lands on the target.
  const int substeps = static_cast<int>(std::ceil(dt / kSubstep - 1e-9));
  const double h = dt / substeps;
  for (int k = 0; k < substeps; ++k) {
    for (int i = 0; i < q_.size(); ++i) {
      const JointLimit& l = limits_[i];
      const double e = target_[i] - q_[i];
      const double a_h = l.max_acceleration * h;
      if (std::abs(e) <= a_h * h && std::abs(v_[i]) <= a_h) {  // one last small step: arrive, stop
        q_[i] = target_[i];
        v_[i] = 0.0;
        continue;
      }
      // Fastest speed that can still brake to the target in steps of a h (exact for the
      // discrete profile), never passing the target within this substep.
      double v_stop = std::sqrt(2.0 * l.max_acceleration * std::abs(e) + 0.25 * a_h * a_h) - 0.5 * a_h;
      v_stop = std::min(v_stop, std::abs(e) / h);
      const double v_des = std::copysign(std::min(l.max_velocity, v_stop), e);
      v_[i] += std::min(a_h, std::max(-a_h, v_des - v_[i]));
      q_[i] = std::min(l.max_position, std::max(l.min_position, q_[i] + v_[i] * h));
    }
  }
}

}  // namespace pruning_sim
