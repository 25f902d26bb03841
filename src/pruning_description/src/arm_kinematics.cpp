#include "pruning_description/arm_kinematics.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <urdf_parser/urdf_parser.h>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "pruning_description/eigen_kdl.h"

namespace pruning_description {

const std::vector<std::string>& ArmJointNames() {
  static const std::vector<std::string> names = {"shoulder_pan_joint", "shoulder_lift_joint",
                                                 "elbow_joint",        "wrist_1_joint",
                                                 "wrist_2_joint",      "wrist_3_joint"};
  return names;
}

std::string ReadFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::runtime_error("cannot read " + path);
  std::stringstream buffer;
  buffer << file.rdbuf();
  return buffer.str();
}

std::shared_ptr<const ArmKinematics> ArmKinematics::FromUrdfString(const std::string& urdf_xml,
                                                                   const std::string& root_link,
                                                                   const std::string& tip_link) {
  return FromModel(urdf::parseURDF(urdf_xml), &root_link, tip_link);
}

std::shared_ptr<const ArmKinematics> ArmKinematics::FromUrdfString(const std::string& urdf_xml,
                                                                   const std::string& tip_link) {
  return FromModel(urdf::parseURDF(urdf_xml), nullptr, tip_link);
}

std::shared_ptr<const ArmKinematics> ArmKinematics::FromUrdfFile(const std::string& urdf_path,
                                                                 const std::string& root_link,
                                                                 const std::string& tip_link) {
  std::string urdf_xml;
  try {
    urdf_xml = ReadFile(urdf_path);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("ArmKinematics: ") + e.what());
  }
  return FromUrdfString(urdf_xml, root_link, tip_link);
}

std::shared_ptr<const ArmKinematics> ArmKinematics::FromModel(urdf::ModelInterfaceSharedPtr model,
                                                              const std::string* root_link,
                                                              const std::string& tip_link) {
  if (!model) throw std::runtime_error("ArmKinematics: the URDF does not parse");
  std::shared_ptr<ArmKinematics> arm(new ArmKinematics());
  arm->model_ = model;
  if (!kdl_parser::treeFromUrdfModel(*model, arm->tree_)) {
    throw std::runtime_error("ArmKinematics: kdl_parser could not build a tree from the URDF");
  }
  arm->root_link_ = root_link ? *root_link : arm->tree_.getRootSegment()->first;
  arm->tip_link_ = tip_link;
  if (!arm->tree_.getChain(arm->root_link_, tip_link, arm->chain_)) {
    throw std::runtime_error("ArmKinematics: no chain " + arm->root_link_ + " -> " + tip_link);
  }
  if (arm->chain_.getNrOfJoints() != kNumArmJoints) {
    throw std::runtime_error("ArmKinematics: chain " + arm->root_link_ + " -> " + tip_link +
                             " has " + std::to_string(arm->chain_.getNrOfJoints()) +
                             " movable joints, expected 6");
  }
  arm->ReadJointLimits();
  return arm;
}

void ArmKinematics::ReadJointLimits() {
  int j = 0;
  for (const KDL::Segment& segment : chain_.segments) {
    if (segment.getJoint().getType() == KDL::Joint::None) continue;
    const std::string& name = segment.getJoint().getName();
    const urdf::JointConstSharedPtr joint = model_->getJoint(name);
    if (!joint || !joint->limits ||
        (joint->type != urdf::Joint::REVOLUTE && joint->type != urdf::Joint::PRISMATIC)) {
      throw std::runtime_error("ArmKinematics: joint " + name + " has no position limits");
    }
    joint_names_.push_back(name);
    is_wrist_.push_back(name.find("wrist") != std::string::npos);
    lower_[j] = joint->limits->lower;
    upper_[j] = joint->limits->upper;
    velocity_[j] = joint->limits->velocity;
    if (!(lower_[j] < upper_[j])) {
      throw std::runtime_error("ArmKinematics: joint " + name + " has lower >= upper limit");
    }
    ++j;
  }
}

Eigen::Isometry3d ArmKinematics::Fk(const Vector6d& q) const {
  KDL::JntArray joints(kNumArmJoints);
  joints.data = q;
  KDL::Frame frame;
  KDL::ChainFkSolverPos_recursive solver(chain_);
  if (solver.JntToCart(joints, frame) < 0) throw std::runtime_error("ArmKinematics::Fk failed");
  return ToEigen(frame);
}

Eigen::Isometry3d ArmKinematics::FixedTransform(const std::string& ancestor_link,
                                                const std::string& descendant_link) const {
  KDL::Chain chain;
  if (!tree_.getChain(ancestor_link, descendant_link, chain)) {
    throw std::runtime_error("ArmKinematics: no chain " + ancestor_link + " -> " + descendant_link);
  }
  if (chain.getNrOfJoints() != 0) {
    throw std::runtime_error("ArmKinematics: " + ancestor_link + " -> " + descendant_link +
                             " is not a fixed transform");
  }
  KDL::Frame frame = KDL::Frame::Identity();
  for (const KDL::Segment& segment : chain.segments) frame = frame * segment.pose(0.0);
  return ToEigen(frame);
}

bool ArmKinematics::WithinLimits(const Vector6d& q, double tolerance) const {
  for (int i = 0; i < kNumArmJoints; ++i) {
    if (!(q[i] >= lower_[i] - tolerance && q[i] <= upper_[i] + tolerance)) return false;
  }
  return true;
}

Vector6d ArmKinematics::ClampToLimits(const Vector6d& q) const {
  return q.cwiseMax(lower_).cwiseMin(upper_);
}

}  // namespace pruning_description
