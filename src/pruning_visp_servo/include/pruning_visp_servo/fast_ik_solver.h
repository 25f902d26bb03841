// Fast global IK for arbitrary poses: closed-form UR seeds (8 solutions), each mapped into the
// joint limits nearest to the seed, then refined by a full-step damped Newton loop on the KDL
// chain (analytic Jacobian). ROS-free.
#ifndef PRUNING_VISP_SERVO_FAST_IK_SOLVER_H_
#define PRUNING_VISP_SERVO_FAST_IK_SOLVER_H_

#include <memory>
#include <string>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jntarray.hpp>

#include "pruning_visp_servo/ik_types.h"
#include "pruning_visp_servo/ur_analytic_ik.h"

namespace pruning_visp_servo {

// Settings of the fast solver.
struct FastIkOptions {
  std::string dh_base_link = "base_link_inertia";  // URDF link equal to DH frame 0
  std::string dh_tool_link = "tool0";              // URDF link equal to DH frame 6
  UrDhParameters dh;                               // UR5e by default
  double position_tolerance = 1e-5;                // [m]
  double rotation_tolerance = 1e-5;                // [rad]
  int newton_iterations = 20;                      // per candidate
  double damping = 1e-8;                           // Newton DLS damping
  double max_joint_step = 0.5;                     // Newton step clamp [rad]
  double timeout_s = 0.005;                        // wall-clock budget; <= 0: none
  double wrist_weight = 1.0;                       // weight of wrist joints in "nearest"
};

// Closed-form + Newton IK; picks the admissible solution nearest to the seed.
// Not thread-safe (scratch buffers).
class FastIkSolver {
 public:
  // Throws std::runtime_error when the URDF chain does not match the DH parameters
  // (checked on random configurations) or the DH links are not in the chain.
  FastIkSolver(std::shared_ptr<const ArmKinematics> arm, const FastIkOptions& options);

  IkResult Solve(const Eigen::Isometry3d& rootMtarget, const Vector6d& seed);

  // Newton refinement alone from `start` (exposed for tests and the per-cycle use).
  IkResult Refine(const Eigen::Isometry3d& rootMtarget, const Vector6d& start);

  const FastIkOptions& options() const { return options_; }

 private:
  Eigen::Isometry3d Fk(const Vector6d& q);
  // Moves each angle by multiples of 2 pi to the value nearest the seed within limits;
  // false when a joint cannot be brought inside its limits.
  bool MapIntoLimits(const Vector6d& seed, Vector6d* q) const;

  std::shared_ptr<const ArmKinematics> arm_;
  FastIkOptions options_;
  Eigen::Isometry3d rootMdhbase_;
  Eigen::Isometry3d dhtoolMtip_;
  Eigen::Isometry3d tipMdhtool_;
  KDL::ChainFkSolverPos_recursive fk_solver_;
  KDL::ChainJntToJacSolver jac_solver_;
  KDL::JntArray joints_;
  KDL::Jacobian jacobian_;
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_FAST_IK_SOLVER_H_
