// The simulator's view of the UR5e (+ camera, shear): the shared kinematic model
// (pruning_description/arm_kinematics.h) with what only the simulator needs on top of it, the
// poses of every link of the URDF tree, the collision parts of the links and a planning IK.
#ifndef PRUNING_SIM_ARM_MODEL_H_
#define PRUNING_SIM_ARM_MODEL_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pruning_description/arm_kinematics.h"

namespace pruning_sim {

// One primitive collision shape of a link (URDF <collision>), in the link frame.
struct CollisionPart {
  enum class Shape { kBox, kCylinder, kSphere };
  std::string link;
  Shape shape = Shape::kBox;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full extents; cylinder: (r, r, length)
                                                   // along z; sphere: (r, r, r)
  Eigen::Isometry3d lMp = Eigen::Isometry3d::Identity();  // pose of the part in its link
};

// Joint limits of one actuated joint.
struct JointLimit {
  double min_position = -2 * M_PI;  // [rad]
  double max_position = 2 * M_PI;
  double max_velocity = M_PI;     // [rad/s]
  double max_acceleration = 4.0;  // [rad/s^2]
};

// Forward kinematics of every link of the URDF tree (root: its first link, e.g. world).
class ArmModel {
 public:
  // Parses the URDF text; throws std::runtime_error on a bad model or when the chain from the
  // root to tool0 is not the six UR joints (pruning_description::ArmJointNames()) with limits.
  explicit ArmModel(const std::string& urdf_xml);
  ~ArmModel();

  const std::string& root_link() const { return kinematics_->root_link(); }
  // Poses of all links in the root frame for joint positions q (ArmJointNames() order).
  std::map<std::string, Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q) const;
  Eigen::Isometry3d LinkPose(const std::string& link, const Eigen::VectorXd& q) const;
  // aMb of two links joined by fixed joints only (ArmKinematics::FixedTransform; throws).
  Eigen::Isometry3d FixedTransform(const std::string& ancestor,
                                   const std::string& descendant) const {
    return kinematics_->FixedTransform(ancestor, descendant);
  }
  // Joint positions that put `link` at the pose rMl (root frame), by damped least squares
  // from q_seed within the URDF position limits; false when they do not come within 0.1 mm
  // and 1 mrad. For the simulator's own planning checks (the servo has its own IK).
  bool SolvePose(const std::string& link, const Eigen::Isometry3d& rMl,
                 const Eigen::VectorXd& q_seed, Eigen::VectorXd* q) const;
  // Collision parts of all links, except those in `exclude`.
  std::vector<CollisionPart> CollisionParts(const std::vector<std::string>& exclude) const;

 private:
  struct TreeFk;
  std::shared_ptr<const pruning_description::ArmKinematics> kinematics_;
  std::unique_ptr<TreeFk> tree_fk_;
  // Position and velocity limits from the URDF; SolvePose keeps to the positions.
  std::vector<JointLimit> urdf_limits_;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_ARM_MODEL_H_
