// Position-controlled UR5e joints: tracks targets under velocity and acceleration limits.
#ifndef PRUNING_SIM_JOINT_CONTROLLER_H
#define PRUNING_SIM_JOINT_CONTROLLER_H

#include <vector>

#include <Eigen/Core>

#include "pruning_sim/arm_model.h"

namespace pruning_sim {

// Per joint, independently: the velocity follows the fastest profile that still stops at the
// target (v <= sqrt(2 a |e|), |v| <= v_max, |dv| <= a dt); positions stay in their limits.
class JointController {
 public:
  explicit JointController(const std::vector<JointLimit>& limits);  // throws on bad limits

  // Jumps to q (velocity 0, target q); q is clamped into the limits.
  void Reset(const Eigen::VectorXd& q);
  // New target (clamped into the position limits).
  void SetTarget(const Eigen::VectorXd& target);
  // Integrates one period dt [s] in 2 ms substeps (the UR control loop rate).
  void Step(double dt);

  const Eigen::VectorXd& position() const { return q_; }
  const Eigen::VectorXd& velocity() const { return v_; }
  const Eigen::VectorXd& target() const { return target_; }
  const std::vector<JointLimit>& limits() const { return limits_; }

 private:
  Eigen::VectorXd Clamp(const Eigen::VectorXd& q) const;
  std::vector<JointLimit> limits_;
  Eigen::VectorXd q_, v_, target_;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_JOINT_CONTROLLER_H
