// A 6-joint serial chain (root -> tip) built from a URDF with kdl_parser, with joint limits
// read from urdf::Model (kdl_parser does not transfer them). ROS-free.
//
// Frame names follow ViSP's aMb convention: aMb is the pose of frame b expressed in frame a.
#ifndef PRUNING_VISP_SERVO_ARM_MODEL_H_
#define PRUNING_VISP_SERVO_ARM_MODEL_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/tree.hpp>

namespace pruning_visp_servo {

constexpr int kNumJoints = 6;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Kinematic model of the arm between two URDF links: KDL chain, joint names, limits, FK.
// Not copyable (KDL solvers keep references to the chain): share it as shared_ptr<const>.
class ArmModel {
 public:
  // Throws std::runtime_error when the URDF does not parse, the links are unknown, the chain
  // does not have exactly 6 movable joints, or a joint has no position limits.
  static std::shared_ptr<const ArmModel> FromUrdfString(const std::string& urdf_xml,
                                                        const std::string& root_link,
                                                        const std::string& tip_link);
  static std::shared_ptr<const ArmModel> FromUrdfFile(const std::string& urdf_path,
                                                      const std::string& root_link,
                                                      const std::string& tip_link);

  ArmModel(const ArmModel&) = delete;
  ArmModel& operator=(const ArmModel&) = delete;

  const std::string& root_link() const { return root_link_; }
  const std::string& tip_link() const { return tip_link_; }
  const KDL::Chain& chain() const { return chain_; }
  // Movable joints in chain order (root to tip).
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const Vector6d& lower_limits() const { return lower_; }
  const Vector6d& upper_limits() const { return upper_; }
  const Vector6d& velocity_limits() const { return velocity_; }
  // true for the joints whose name contains "wrist" (kept to small moves by the IK).
  const std::vector<bool>& is_wrist() const { return is_wrist_; }

  // rootMtip at joint positions q (thread-safe: uses a solver per call).
  Eigen::Isometry3d Fk(const Vector6d& q) const;
  // Geometric Jacobian of the tip in the root frame, reference point at the tip (KDL).
  Matrix6d AnalyticJacobian(const Vector6d& q) const;
  // aMb for two links joined by fixed joints only, a an ancestor of b; throws otherwise.
  Eigen::Isometry3d FixedTransform(const std::string& ancestor_link,
                                   const std::string& descendant_link) const;
  bool WithinLimits(const Vector6d& q, double tolerance = 1e-9) const;
  Vector6d ClampToLimits(const Vector6d& q) const;
  Vector6d MidLimits() const { return 0.5 * (lower_ + upper_); }

 private:
  ArmModel() = default;

  std::string root_link_;
  std::string tip_link_;
  KDL::Tree tree_;
  KDL::Chain chain_;
  std::vector<std::string> joint_names_;
  std::vector<bool> is_wrist_;
  Vector6d lower_;
  Vector6d upper_;
  Vector6d velocity_;
};

Eigen::Isometry3d ToEigen(const KDL::Frame& frame);
KDL::Frame ToKdl(const Eigen::Isometry3d& pose);

// Pose error of the paper's IK (docs/controller.md): [p_t - p_c ; Log_SO3(R_t R_c^T)], both poses
// in the same (root) frame; the rotation part is the rotation vector taking R_c to R_t, in the root
// frame.
Vector6d PoseError(const Eigen::Isometry3d& rootMtarget, const Eigen::Isometry3d& rootMcurrent);

// Log_SO3 as a rotation vector (axis * angle, angle in [0, pi]).
Eigen::Vector3d LogSo3(const Eigen::Matrix3d& rotation);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_ARM_MODEL_H_
