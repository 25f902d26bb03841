// Kinematic arm from the URDF, joint position controller limits, Bullet contacts.
#include <cmath>

#include <gtest/gtest.h>

#include "pruning_sim/arm_model.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/simulator.h"

namespace pruning_sim {
namespace {

std::string Urdf() { return pruning_description::ReadFile(PRUNING_URDF_PATH); }

TEST(ArmModelTest, StartPoseLooksAtTheRow) {
  const ArmModel arm(Urdf());
  EXPECT_EQ(arm.root_link(), "world");
  const Eigen::VectorXd q = DefaultStartPose();
  const Eigen::Isometry3d wMc = arm.LinkPose("camera_color_optical_frame", q);
  EXPECT_NEAR((wMc.translation() - Eigen::Vector3d(0.0, 0.30, 1.20)).norm(), 0.0, 1e-4);
  EXPECT_NEAR(wMc.linear().col(2).dot(Eigen::Vector3d::UnitY()), 1.0, 1e-4);   // z forward = +y
  EXPECT_NEAR(wMc.linear().col(1).dot(-Eigen::Vector3d::UnitZ()), 1.0, 1e-4);  // y down
  const Eigen::Isometry3d wMt = arm.LinkPose("pruner_tcp", q);
  EXPECT_NEAR((wMt.translation() - wMc * Eigen::Vector3d(0, 0, 0.2)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(arm.LinkPose("base_link", q).translation().z(), 0.83, 1e-12);
  EXPECT_GE(arm.CollisionParts({}).size(), 10u);
}

TEST(ArmModelTest, SolvePoseFindsTheJointsOfAReachablePoseAndRefusesAnUnreachableOne) {
  const ArmModel arm(Urdf());
  Eigen::VectorXd goal_q = DefaultStartPose();
  goal_q << goal_q[0] + 0.2, goal_q[1] - 0.15, goal_q[2] + 0.1, goal_q[3] - 0.1, goal_q[4] + 0.1,
      goal_q[5];
  const Eigen::Isometry3d goal = arm.LinkPose("camera_color_optical_frame", goal_q);
  Eigen::VectorXd q;
  ASSERT_TRUE(arm.SolvePose("camera_color_optical_frame", goal, DefaultStartPose(), &q));
  const Eigen::Isometry3d reached = arm.LinkPose("camera_color_optical_frame", q);
  EXPECT_LT((reached.translation() - goal.translation()).norm(), 1e-4);
  EXPECT_LT(Eigen::AngleAxisd(reached.linear() * goal.linear().transpose()).angle(), 1e-3);
  Eigen::Isometry3d far = goal;
  far.translation() += Eigen::Vector3d(0.0, 3.0, 0.0);  // 3 m beyond: out of the UR5e's reach
  EXPECT_FALSE(arm.SolvePose("camera_color_optical_frame", far, DefaultStartPose(), &q));
}

TEST(ContactTest, ShearTouchingABranchIsReported) {
  const ArmModel arm(Urdf());
  const Eigen::VectorXd q = DefaultStartPose();
  const auto poses = arm.LinkPoses(q);
  // The lower shear blade (URDF: box on shear_link at (-0.03, 0.0075, 0.1725) in tool0).
  const Eigen::Vector3d blade = poses.at("shear_link") * Eigen::Vector3d(-0.03, 0.0075, 0.1725);
  Orchard orchard;
  Branch b;
  b.id = 0;
  b.tree_id = 7;
  b.type = Branch::Type::kLateral;
  b.points = {blade - Eigen::Vector3d(0.2, 0, 0), blade + Eigen::Vector3d(0.2, 0, 0)};
  b.radii = {0.01, 0.01};
  b.sway.resize(2);
  orchard.branches.push_back(b);
  orchard.trunk_x = {0.0};
  orchard.ground_z = 0.0;

  CollisionScene scene;
  scene.SetRobot(arm.CollisionParts({"world", "warthog_base_link"}));
  scene.SetWorld(orchard);
  scene.UpdateRobot(poses);
  std::vector<ContactInfo> contacts = scene.Query();
  bool shear = false;
  for (const ContactInfo& c : contacts) {
    if (c.robot_link == "shear_link" && c.world_object == "tree_7/branch_0") {
      shear = true;
      EXPECT_GE(c.penetration, 0.0);
      EXPECT_LT((c.position - blade).norm(), 0.05);
    }
    EXPECT_NE(c.world_object, "ground");  // the arm is far above the ground
  }
  EXPECT_TRUE(shear);

  // The same branch 0.3 m further away: no contact.
  for (Eigen::Vector3d& p : orchard.branches[0].points) p += Eigen::Vector3d(0, 0.3, 0);
  scene.SetWorld(orchard);
  scene.UpdateRobot(poses);
  EXPECT_TRUE(scene.Query().empty());
}

}  // namespace
}  // namespace pruning_sim
