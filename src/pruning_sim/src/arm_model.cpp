#include "pruning_sim/arm_model.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include <urdf_parser/urdf_parser.h>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <kdl/tree.hpp>
#include <kdl/treefksolverpos_recursive.hpp>
#include <kdl_parser/kdl_parser.hpp>

namespace pruning_sim {

struct ArmModel::Impl {
  urdf::ModelInterfaceSharedPtr model;
  KDL::Tree tree;
  std::unique_ptr<KDL::TreeFkSolverPos_recursive> fk;
  std::vector<unsigned int> q_index;  // tree q_nr of each of the six joints
  std::vector<std::string> links;     // every segment name
};

namespace {

Eigen::Isometry3d ToEigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()[r] = f.p[r];
  }
  return t;
}

Eigen::Isometry3d ToEigen(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() =
      Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z).toRotationMatrix();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  return t;
}

}  // namespace

const std::vector<std::string>& ArmModel::JointNames() {
  static const std::vector<std::string> names = {"shoulder_pan_joint", "shoulder_lift_joint",
                                                 "elbow_joint",        "wrist_1_joint",
                                                 "wrist_2_joint",      "wrist_3_joint"};
  return names;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

ArmModel::ArmModel(const std::string& urdf_xml) : impl_(new Impl) {
  impl_->model = urdf::parseURDF(urdf_xml);
  if (!impl_->model) throw std::runtime_error("ArmModel: the URDF does not parse");
  if (!kdl_parser::treeFromUrdfModel(*impl_->model, impl_->tree)) {
    throw std::runtime_error("ArmModel: kdl_parser cannot build a tree from the URDF");
  }
  root_ = impl_->tree.getRootSegment()->first;
  impl_->fk.reset(new KDL::TreeFkSolverPos_recursive(impl_->tree));
  for (const auto& s : impl_->tree.getSegments()) impl_->links.push_back(s.first);
  for (const std::string& name : JointNames()) {
    bool found = false;
    for (const auto& s : impl_->tree.getSegments()) {
      const KDL::TreeElement& e = s.second;
      if (e.segment.getJoint().getName() == name &&
          e.segment.getJoint().getType() != KDL::Joint::None) {
        impl_->q_index.push_back(e.q_nr);
        found = true;
      }
    }
    const urdf::JointConstSharedPtr joint = impl_->model->getJoint(name);
    if (!found || !joint || !joint->limits) {
      throw std::runtime_error("ArmModel: the URDF lacks the revolute joint " + name +
                               " with limits");
    }
    JointLimit limit;
    limit.min_position = joint->limits->lower;
    limit.max_position = joint->limits->upper;
    limit.max_velocity = joint->limits->velocity;
    urdf_limits_.push_back(limit);
  }
}

ArmModel::~ArmModel() = default;

std::map<std::string, Eigen::Isometry3d> ArmModel::LinkPoses(const Eigen::VectorXd& q) const {
  std::map<std::string, Eigen::Isometry3d> poses;
  for (const std::string& link : impl_->links) poses[link] = LinkPose(link, q);
  return poses;
}

Eigen::Isometry3d ArmModel::LinkPose(const std::string& link, const Eigen::VectorXd& q) const {
  if (q.size() != static_cast<int>(JointNames().size())) {
    throw std::invalid_argument("ArmModel: need 6 joint positions");
  }
  KDL::JntArray q_tree(impl_->tree.getNrOfJoints());
  for (size_t i = 0; i < impl_->q_index.size(); ++i)
    q_tree(impl_->q_index[i]) = q[static_cast<int>(i)];
  KDL::Frame frame;
  if (link == root_) return Eigen::Isometry3d::Identity();
  if (impl_->fk->JntToCart(q_tree, frame, link) < 0) {
    throw std::invalid_argument("ArmModel: no link named " + link);
  }
  return ToEigen(frame);
}

bool ArmModel::SolvePose(const std::string& link, const Eigen::Isometry3d& rMl,
                         const Eigen::VectorXd& q_seed, Eigen::VectorXd* q) const {
  constexpr int kMaxIterations = 300;
  constexpr double kPositionTolerance = 1e-4, kAngleTolerance = 1e-3, kDamping = 1e-4,
                   kDelta = 1e-6;
  constexpr double kMaxStep = 0.2;  // [rad] per iteration: far goals are approached, not overshot
  const int n = static_cast<int>(JointNames().size());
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
  impl_->model->getLinks(links);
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
