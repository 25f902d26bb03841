// The committed URDF against the official UR5e DH parameters (docs/interfaces.md, "Conventions"),
// through the same path every C++ consumer uses: urdfdom parses it, kdl_parser turns it into a KDL
// chain.
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <urdf_parser/urdf_parser.h>
#include <Eigen/Geometry>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/frames.hpp>
#include <kdl/tree.hpp>
#include <kdl_parser/kdl_parser.hpp>

#include "pruning_description/arm_kinematics.h"
#include "pruning_description/eigen_kdl.h"

namespace {

constexpr double kPositionTolerance = 1e-6;  // [m]
constexpr double kRotationTolerance = 1e-6;  // [rad]
constexpr int kRandomConfigurations = 1000;

using pruning_description::ArmJointNames;
using pruning_description::ToEigen;

// Standard DH: T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i); pose of tool0 in 'base'.
Eigen::Isometry3d DhForwardKinematics(const Eigen::Matrix<double, 6, 1>& q) {
  const double d[6] = {0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996};
  const double a[6] = {0.0, -0.425, -0.3922, 0.0, 0.0, 0.0};
  const double alpha[6] = {M_PI / 2, 0.0, 0.0, M_PI / 2, -M_PI / 2, 0.0};
  Eigen::Isometry3d baseMtool = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    baseMtool = baseMtool * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
                Eigen::Translation3d(a[i], 0.0, d[i]) *
                Eigen::AngleAxisd(alpha[i], Eigen::Vector3d::UnitX());
  }
  return baseMtool;
}

double RotationAngle(const Eigen::Matrix3d& aRb, const Eigen::Matrix3d& aRc) {
  return Eigen::AngleAxisd(aRb.transpose() * aRc).angle();
}

class KinematicsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = urdf::parseURDFFile(PRUNING_URDF_PATH);
    ASSERT_TRUE(model_) << "urdfdom could not parse " << PRUNING_URDF_PATH;
    ASSERT_TRUE(kdl_parser::treeFromUrdfModel(*model_, tree_)) << "kdl_parser failed";
  }

  KDL::Chain Chain(const std::string& root, const std::string& tip) const {
    KDL::Chain chain;
    EXPECT_TRUE(tree_.getChain(root, tip, chain)) << "no chain " << root << " -> " << tip;
    return chain;
  }

  static Eigen::Isometry3d Fk(const KDL::Chain& chain, const Eigen::Matrix<double, 6, 1>& q) {
    KDL::JntArray joints(chain.getNrOfJoints());
    for (unsigned i = 0; i < chain.getNrOfJoints(); ++i) joints(i) = q[i];
    KDL::Frame frame;
    KDL::ChainFkSolverPos_recursive solver(chain);
    EXPECT_GE(solver.JntToCart(joints, frame), 0);
    return ToEigen(frame);
  }

  // Fixed-joint offset parentMchild read from the URDF model.
  Eigen::Isometry3d FixedOffset(const std::string& joint_name) const {
    const auto joint = model_->getJoint(joint_name);
    EXPECT_TRUE(joint) << "no joint " << joint_name;
    const urdf::Pose& origin = joint->parent_to_joint_origin_transform;
    double x, y, z, w;
    origin.rotation.getQuaternion(x, y, z, w);
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::Quaterniond(w, x, y, z).toRotationMatrix();
    pose.translation() << origin.position.x, origin.position.y, origin.position.z;
    return pose;
  }

  Eigen::Matrix<double, 6, 1> RandomWithinLimits(std::mt19937& rng) const {
    Eigen::Matrix<double, 6, 1> q;
    for (int i = 0; i < 6; ++i) {
      const auto limits = model_->getJoint(ArmJointNames()[i])->limits;
      q[i] = std::uniform_real_distribution<double>(limits->lower, limits->upper)(rng);
    }
    return q;
  }

  urdf::ModelInterfaceSharedPtr model_;
  KDL::Tree tree_;
};

TEST_F(KinematicsTest, EveryNamedFrameExists) {
  for (const char* link :
       {"world", "base_link", "base", "shoulder_link", "upper_arm_link", "forearm_link",
        "wrist_1_link", "wrist_2_link", "wrist_3_link", "flange", "tool0", "camera_link",
        "camera_color_frame", "camera_color_optical_frame", "camera_depth_frame",
        "camera_depth_optical_frame", "pruner_tcp", "warthog_base_link"}) {
    EXPECT_TRUE(model_->getLink(link)) << "missing link " << link;
  }
}

TEST_F(KinematicsTest, JointLimitsAreTheUr5eLimits) {
  for (const std::string& name : ArmJointNames()) {
    const auto joint = model_->getJoint(name);
    ASSERT_TRUE(joint && joint->limits) << name;
    const double range = name == "elbow_joint" ? M_PI : 2 * M_PI;
    EXPECT_NEAR(joint->limits->lower, -range, 1e-12) << name;
    EXPECT_NEAR(joint->limits->upper, range, 1e-12) << name;
    EXPECT_NEAR(joint->limits->velocity, M_PI, 1e-12) << name << ": 180 deg/s";
  }
}

TEST_F(KinematicsTest, ChainEqualsOfficialDhOnRandomConfigurations) {
  const KDL::Chain chain = Chain("base_link", "tool0");
  ASSERT_EQ(chain.getNrOfJoints(), 6u);
  // 'base' is the DH frame 0 (the controller's frame): base_link turned by pi about z.
  const Eigen::Isometry3d base_linkMbase = FixedOffset("base_link-base_fixed_joint");
  std::mt19937 rng(20250101);
  double worst_position = 0.0, worst_rotation = 0.0;
  for (int n = 0; n < kRandomConfigurations; ++n) {
    const Eigen::Matrix<double, 6, 1> q = RandomWithinLimits(rng);
    const Eigen::Isometry3d expected = base_linkMbase * DhForwardKinematics(q);
    const Eigen::Isometry3d actual = Fk(chain, q);
    worst_position =
        std::max(worst_position, (actual.translation() - expected.translation()).norm());
    worst_rotation = std::max(worst_rotation, RotationAngle(actual.linear(), expected.linear()));
  }
  EXPECT_LE(worst_position, kPositionTolerance) << "worst position difference [m]";
  EXPECT_LE(worst_rotation, kRotationTolerance) << "worst rotation difference [rad]";
}

TEST_F(KinematicsTest, ChainJointsAreTheUrJointsInOrder) {
  const KDL::Chain chain = Chain("base_link", "tool0");
  std::vector<std::string> names;
  for (const KDL::Segment& segment : chain.segments) {
    if (segment.getJoint().getType() != KDL::Joint::None)
      names.push_back(segment.getJoint().getName());
  }
  ASSERT_EQ(names.size(), 6u);
  EXPECT_EQ(names, ArmJointNames());
}

TEST_F(KinematicsTest, ArmKinematicsIsTheChainWithTheUrdfLimits) {
  const auto arm =
      pruning_description::ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link", "tool0");
  EXPECT_EQ(arm->joint_names(), ArmJointNames());
  const KDL::Chain chain = Chain("base_link", "tool0");
  std::mt19937 rng(11);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Matrix<double, 6, 1> q = RandomWithinLimits(rng);
    // The same KDL solver on the same chain: the same bits.
    EXPECT_TRUE(arm->Fk(q).matrix() == Fk(chain, q).matrix());
    EXPECT_TRUE(arm->WithinLimits(q));
    const KDL::Frame frame = pruning_description::ToKdl(arm->Fk(q));
    EXPECT_TRUE(ToEigen(frame).matrix() == arm->Fk(q).matrix()) << "the round trip is exact";
  }
  for (int i = 0; i < 6; ++i) {
    const auto limits = model_->getJoint(ArmJointNames()[i])->limits;
    EXPECT_EQ(arm->lower_limits()[i], limits->lower);
    EXPECT_EQ(arm->upper_limits()[i], limits->upper);
    EXPECT_EQ(arm->velocity_limits()[i], limits->velocity);
  }
  // Without a root link the chain starts at the URDF's root.
  const auto from_world = pruning_description::ArmKinematics::FromUrdfString(
      pruning_description::ReadFile(PRUNING_URDF_PATH), "tool0");
  EXPECT_EQ(from_world->root_link(), "world");
  EXPECT_THROW(pruning_description::ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link",
                                                                "camera_link_typo"),
               std::runtime_error);
  EXPECT_THROW(pruning_description::ArmKinematics::FromUrdfString("<robot", "tool0"),
               std::runtime_error);
}

TEST_F(KinematicsTest, OpticalAxisIsToolAxisAndTcpIsOnIt) {
  const KDL::Chain to_tool = Chain("base_link", "tool0");
  const KDL::Chain to_optical = Chain("base_link", "camera_color_optical_frame");
  const KDL::Chain to_tcp = Chain("base_link", "pruner_tcp");
  std::mt19937 rng(7);
  for (int n = 0; n < 100; ++n) {
    const Eigen::Matrix<double, 6, 1> q = RandomWithinLimits(rng);
    const Eigen::Isometry3d base_linkMtool0 = Fk(to_tool, q);
    const Eigen::Isometry3d base_linkMoptical = Fk(to_optical, q);
    const Eigen::Isometry3d base_linkMtcp = Fk(to_tcp, q);
    const Eigen::Vector3d tool_z = base_linkMtool0.linear().col(2);
    const Eigen::Vector3d optical_z = base_linkMoptical.linear().col(2);
    EXPECT_LE((optical_z - tool_z).norm(), kRotationTolerance) << "optical z != tool0 z";
    // pruner_tcp = optical centre + 0.20 m along optical z.
    const Eigen::Vector3d expected_tcp = base_linkMoptical.translation() + 0.20 * optical_z;
    EXPECT_LE((base_linkMtcp.translation() - expected_tcp).norm(), kPositionTolerance);
    EXPECT_LE(RotationAngle(base_linkMtcp.linear(), base_linkMoptical.linear()),
              kRotationTolerance);
  }
}

TEST_F(KinematicsTest, OpticalFrameIsZForwardXRightYDown) {
  // camera_link (x forward, y left, z up) -> optical (z forward, x right, y down).
  const KDL::Chain chain = Chain("camera_link", "camera_color_optical_frame");
  Eigen::Matrix<double, 6, 1> none = Eigen::Matrix<double, 6, 1>::Zero();
  const Eigen::Matrix3d linkRoptical = Fk(chain, none).linear();
  EXPECT_LE((linkRoptical.col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  EXPECT_LE((linkRoptical.col(0) + Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LE((linkRoptical.col(1) + Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

}  // namespace
