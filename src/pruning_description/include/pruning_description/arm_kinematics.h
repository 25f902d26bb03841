// The kinematic model of the arm that every C++ user of the stack shares: the URDF parsed once
// (urdfdom), its KDL tree, the 6-joint serial chain between two links (kdl_parser), the joint
// names, the joint limits (read from urdf::Model: kdl_parser does not transfer them) and forward
// kinematics. ROS-free. The servo's IK runs on it, the simulator adds its collision parts and
// the poses of every link on top of it.
//
// Frame names follow ViSP's aMb convention: aMb is the pose of frame b expressed in frame a.
#ifndef PRUNING_DESCRIPTION_ARM_KINEMATICS_H_
#define PRUNING_DESCRIPTION_ARM_KINEMATICS_H_

#include <memory>
#include <string>
#include <vector>

#include <urdf_model/model.h>
#include <urdf_world/types.h>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <kdl/tree.hpp>

namespace pruning_description {

constexpr int kNumArmJoints = 6;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// The six UR joints in the UR order (docs/interfaces.md), as urdf_builder.ARM_JOINTS writes them.
const std::vector<std::string>& ArmJointNames();

// Kinematic model of the arm between two URDF links: KDL chain, joint names, limits, FK.
// Not copyable (KDL solvers keep references to the chain): share it as shared_ptr<const>.
class ArmKinematics {
 public:
  // Throws std::runtime_error when the URDF does not parse, the links are unknown, the chain
  // does not have exactly 6 movable joints, or a joint has no position limits. The second form
  // starts the chain at the URDF's root link.
  static std::shared_ptr<const ArmKinematics> FromUrdfString(const std::string& urdf_xml,
                                                             const std::string& root_link,
                                                             const std::string& tip_link);
  static std::shared_ptr<const ArmKinematics> FromUrdfString(const std::string& urdf_xml,
                                                             const std::string& tip_link);
  static std::shared_ptr<const ArmKinematics> FromUrdfFile(const std::string& urdf_path,
                                                           const std::string& root_link,
                                                           const std::string& tip_link);

  ArmKinematics(const ArmKinematics&) = delete;
  ArmKinematics& operator=(const ArmKinematics&) = delete;

  const std::string& root_link() const { return root_link_; }
  const std::string& tip_link() const { return tip_link_; }
  // The whole URDF: its tree (every link) and its model (collision and visual elements).
  const KDL::Tree& tree() const { return tree_; }
  const urdf::ModelInterface& urdf_model() const { return *model_; }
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
  // aMb for two links joined by fixed joints only, a an ancestor of b; throws otherwise.
  Eigen::Isometry3d FixedTransform(const std::string& ancestor_link,
                                   const std::string& descendant_link) const;
  bool WithinLimits(const Vector6d& q, double tolerance = 1e-9) const;
  Vector6d ClampToLimits(const Vector6d& q) const;
  Vector6d MidLimits() const { return 0.5 * (lower_ + upper_); }

 private:
  ArmKinematics() = default;
  static std::shared_ptr<const ArmKinematics> FromModel(urdf::ModelInterfaceSharedPtr model,
                                                        const std::string* root_link,
                                                        const std::string& tip_link);
  void ReadJointLimits();

  urdf::ModelInterfaceSharedPtr model_;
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

// Reads a whole file; throws std::runtime_error when it cannot.
std::string ReadFile(const std::string& path);

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_ARM_KINEMATICS_H_
