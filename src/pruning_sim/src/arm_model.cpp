#include "pruning_sim/arm_model.h"

#include <algorithm>
#include <stdexcept>

#include <Eigen/Dense>

#include <urdf_model/model.h>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl/treefksolverpos_recursive.hpp>

#include "pruning_description/eigen_kdl.h"

namespace pruning_sim {

using pruning_description::ArmJointNames;

// Forward kinematics of the whole tree (the shared model's chain reaches one tip only).
struct ArmModel::TreeFk {
  explicit TreeFk(const KDL::Tree& tree) : fk(tree) {}
  KDL::TreeFkSolverPos_recursive fk;
  unsigned int tree_joints = 0;
  std::vector<unsigned int> q_index;  // tree q_nr of each of the six joints
  std::vector<std::string> links;     // every segment name
};

namespace {

// The chain whose joints are the arm's: the URDF's root to the flange's tool frame.
constexpr char kChainTip[] = "tool0";

Eigen::Isometry3d ToEigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

}  // namespace

ArmModel::ArmModel(const std::string& urdf_xml)
    : kinematics_(pruning_description::ArmKinematics::FromUrdfString(urdf_xml, kChainTip)) {
  if (kinematics_->joint_names() != ArmJointNames()) {
    throw std::runtime_error("ArmModel: the URDF's chain " + kinematics_->root_link() + " -> " +
                             kChainTip + " is not the six UR joints in the UR order");
  }
  const KDL::Tree& tree = kinematics_->tree();
  tree_fk_.reset(new TreeFk(tree));
  tree_fk_->tree_joints = tree.getNrOfJoints();
  for (const auto& s : tree.getSegments()) tree_fk_->links.push_back(s.first);
  for (const std::string& name : ArmJointNames()) {
    for (const auto& s : tree.getSegments()) {
      const KDL::TreeElement& e = s.second;
      if (e.segment.getJoint().getName() == name &&
          e.segment.getJoint().getType() != KDL::Joint::None) {
        tree_fk_->q_index.push_back(e.q_nr);
      }
    }
  }
  for (int i = 0; i < pruning_description::kNumArmJoints; ++i) {
    JointLimit limit;
    limit.min_position = kinematics_->lower_limits()[i];
    limit.max_position = kinematics_->upper_limits()[i];
    limit.max_velocity = kinematics_->velocity_limits()[i];
    urdf_limits_.push_back(limit);
  }
}

ArmModel::~ArmModel() = default;

std::map<std::string, Eigen::Isometry3d> ArmModel::LinkPoses(const Eigen::VectorXd& q) const {
  std::map<std::string, Eigen::Isometry3d> poses;
  for (const std::string& link : tree_fk_->links) poses[link] = LinkPose(link, q);
  return poses;
}

Eigen::Isometry3d ArmModel::LinkPose(const std::string& link, const Eigen::VectorXd& q) const {
  if (q.size() != pruning_description::kNumArmJoints) {
    throw std::invalid_argument("ArmModel: need 6 joint positions");
  }
  KDL::JntArray q_tree(tree_fk_->tree_joints);
  for (size_t i = 0; i < tree_fk_->q_index.size(); ++i)
    q_tree(tree_fk_->q_index[i]) = q[static_cast<int>(i)];
  KDL::Frame frame;
  if (link == root_link()) return Eigen::Isometry3d::Identity();
  if (tree_fk_->fk.JntToCart(q_tree, frame, link) < 0) {
    throw std::invalid_argument("ArmModel: no link named " + link);
  }
  return pruning_description::ToEigen(frame);
}

bool ArmModel::SolvePose(const std::string& link, const Eigen::Isometry3d& rMl,
                         const Eigen::VectorXd& q_seed, Eigen::VectorXd* q) const {
  constexpr int kMaxIterations = 300;
  constexpr double kPositionTolerance = 1e-4, kAngleTolerance = 1e-3, kDamping = 1e-4,
                   kDelta = 1e-6;
  constexpr double kMaxStep = 0.2;  // [rad] per iteration: far goals are approached, not overshot
  const int n = pruning_description::kNumArmJoints;
  auto pose_error = [&](const Eigen::VectorXd& joints) {
    const Eigen::Isometry3d current = LinkPose(link, joints);
    Eigen::Matrix<double, 6, 1> e;
    e.head<3>() = rMl.translation() - current.translation();
    const Eigen::AngleAxisd rotation(rMl.linear() * current.linear().transpose());
    e.tail<3>() = rotation.angle() * rotation.axis();
    return e;
  };
  Eigen::VectorXd joints = q_seed;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const Eigen::Matrix<double, 6, 1> e = pose_error(joints);
    if (e.head<3>().norm() < kPositionTolerance && e.tail<3>().norm() < kAngleTolerance) {
      *q = joints;
      return true;
    }
    // Numerical Jacobian of the error (the tree's FK is all this model has; six joints).
    Eigen::Matrix<double, 6, Eigen::Dynamic> jacobian(6, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd moved = joints;
      moved[j] += kDelta;
      jacobian.col(j) = (e - pose_error(moved)) / kDelta;
    }
    const Eigen::MatrixXd normal =
        jacobian.transpose() * jacobian + kDamping * Eigen::MatrixXd::Identity(n, n);
    Eigen::VectorXd step = normal.ldlt().solve(jacobian.transpose() * e);
    const double largest = step.cwiseAbs().maxCoeff();
    if (largest > kMaxStep) step *= kMaxStep / largest;
    joints += step;
    for (int j = 0; j < n; ++j) {
      joints[j] =
          std::min(std::max(joints[j], urdf_limits_[j].min_position), urdf_limits_[j].max_position);
    }
  }
  return false;
}

std::vector<CollisionPart> ArmModel::CollisionParts(const std::vector<std::string>& exclude) const {
  std::vector<CollisionPart> parts;
  std::vector<urdf::LinkSharedPtr> links;
  kinematics_->urdf_model().getLinks(links);
  for (const urdf::LinkSharedPtr& link : links) {
    if (std::find(exclude.begin(), exclude.end(), link->name) != exclude.end()) continue;
    for (const urdf::CollisionSharedPtr& c : link->collision_array) {
      if (!c || !c->geometry) continue;
      CollisionPart part;
      part.link = link->name;
      part.lMp = ToEigen(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::BOX: {
          const auto* box = static_cast<const urdf::Box*>(c->geometry.get());
          part.shape = CollisionPart::Shape::kBox;
          part.size = Eigen::Vector3d(box->dim.x, box->dim.y, box->dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto* cyl = static_cast<const urdf::Cylinder*>(c->geometry.get());
          part.shape = CollisionPart::Shape::kCylinder;
          part.size = Eigen::Vector3d(cyl->radius, cyl->radius, cyl->length);
          break;
        }
        case urdf::Geometry::SPHERE: {
          const auto* sph = static_cast<const urdf::Sphere*>(c->geometry.get());
          part.shape = CollisionPart::Shape::kSphere;
          part.size = Eigen::Vector3d::Constant(sph->radius);
          break;
        }
        default:
          throw std::runtime_error("ArmModel: link " + link->name +
                                   " has a mesh collision; only primitives are supported");
      }
      parts.push_back(part);
    }
  }
  return parts;
}

}  // namespace pruning_sim
