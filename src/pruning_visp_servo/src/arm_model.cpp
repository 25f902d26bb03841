#include "pruning_visp_servo/arm_model.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <urdf_model/model.h>
#include <urdf_parser/urdf_parser.h>
#include <kdl_parser/kdl_parser.hpp>

namespace pruning_visp_servo {

std::shared_ptr<const ArmModel> ArmModel::FromUrdfString(const std::string& urdf_xml,
                                                         const std::string& root_link,
                                                         const std::string& tip_link) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(urdf_xml);
  if (!model) throw std::runtime_error("ArmModel: the URDF does not parse");
  std::shared_ptr<ArmModel> arm(new ArmModel());
  arm->root_link_ = root_link;
  arm->tip_link_ = tip_link;
  if (!kdl_parser::treeFromUrdfModel(*model, arm->tree_)) {
    throw std::runtime_error("ArmModel: kdl_parser could not build a tree from the URDF");
  }
  if (!arm->tree_.getChain(root_link, tip_link, arm->chain_)) {
    throw std::runtime_error("ArmModel: no chain " + root_link + " -> " + tip_link);
  }
  if (arm->chain_.getNrOfJoints() != kNumJoints) {
    throw std::runtime_error("ArmModel: chain " + root_link + " -> " + tip_link + " has " +
                             std::to_string(arm->chain_.getNrOfJoints()) +
                             " movable joints, expected 6");
  }
  int j = 0;
  for (const KDL::Segment& segment : arm->chain_.segments) {
    if (segment.getJoint().getType() == KDL::Joint::None) continue;
    const std::string& name = segment.getJoint().getName();
    const urdf::JointConstSharedPtr joint = model->getJoint(name);
    if (!joint || !joint->limits ||
        (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::PRISMATIC)) {
      throw std::runtime_error("ArmModel: joint " + name + " has no position limits");
    }
    arm->joint_names_.push_back(name);
    arm->is_wrist_.push_back(name.find("wrist") != std::string::npos);
    arm->lower_[j] = joint->limits->lower;
    arm->upper_[j] = joint->limits->upper;
    arm->velocity_[j] = joint->limits->velocity;
    if (!(arm->lower_[j] < arm->upper_[j])) {
      throw std::runtime_error("ArmModel: joint " + name + " has lower >= upper limit");
    }
    ++j;
  }
  return arm;
}

std::shared_ptr<const ArmModel> ArmModel::FromUrdfFile(const std::string& urdf_path,
                                                       const std::string& root_link,
                                                       const std::string& tip_link) {
  std::ifstream file(urdf_path);
  if (!file) throw std::runtime_error("ArmModel: cannot read " + urdf_path);
  std::stringstream buffer;
  buffer << file.rdbuf();
  return FromUrdfString(buffer.str(), root_link, tip_link);
}

Eigen::Isometry3d ArmModel::Fk(const Vector6d& q) const {
  KDL::JntArray joints(kNumJoints);
  joints.data = q;
  KDL::Frame frame;
  KDL::ChainFkSolverPos_recursive solver(chain_);
  if (solver.JntToCart(joints, frame) < 0) throw std::runtime_error("ArmModel::Fk failed");
  return ToEigen(frame);
}

Matrix6d ArmModel::AnalyticJacobian(const Vector6d& q) const {
  KDL::JntArray joints(kNumJoints);
  joints.data = q;
  KDL::Jacobian jacobian(kNumJoints);
  KDL::ChainJntToJacSolver solver(chain_);
  if (solver.JntToJac(joints, jacobian) < 0) {
    throw std::runtime_error("ArmModel::AnalyticJacobian failed");
  }
  return jacobian.data;
}

Eigen::Isometry3d ArmModel::FixedTransform(const std::string& ancestor_link,
                                           const std::string& descendant_link) const {
  KDL::Chain chain;
  if (!tree_.getChain(ancestor_link, descendant_link, chain)) {
    throw std::runtime_error("ArmModel: no chain " + ancestor_link + " -> " + descendant_link);
  }
  if (chain.getNrOfJoints() != 0) {
    throw std::runtime_error("ArmModel: " + ancestor_link + " -> " + descendant_link +
                             " is not a fixed transform");
  }
  KDL::Frame frame = KDL::Frame::Identity();
  for (const KDL::Segment& segment : chain.segments) frame = frame * segment.pose(0.0);
  return ToEigen(frame);
}

bool ArmModel::WithinLimits(const Vector6d& q, double tolerance) const {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(q[i] >= lower_[i] - tolerance && q[i] <= upper_[i] + tolerance)) return false;
  }
  return true;
}

Vector6d ArmModel::ClampToLimits(const Vector6d& q) const {
  return q.cwiseMax(lower_).cwiseMin(upper_);
}

Eigen::Isometry3d ToEigen(const KDL::Frame& frame) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    pose.translation()[r] = frame.p[r];
    for (int c = 0; c < 3; ++c) pose.linear()(r, c) = frame.M(r, c);
  }
  return pose;
}

KDL::Frame ToKdl(const Eigen::Isometry3d& pose) {
  const Eigen::Matrix3d& r = pose.linear();
  const Eigen::Vector3d& t = pose.translation();
  return KDL::Frame(KDL::Rotation(r(0, 0), r(0, 1), r(0, 2), r(1, 0), r(1, 1), r(1, 2), r(2, 0),
                                  r(2, 1), r(2, 2)),
                    KDL::Vector(t[0], t[1], t[2]));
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

}  // namespace pruning_visp_servo
