// The control laws alone: signs of the paper's law and ViSP IBVS on a free-flying kinematic
// camera looking at a static 3D point.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "cylinder_depth.h"
#include "pruning_visp_servo/control_law.h"

namespace pruning_visp_servo {
namespace {

// Pixel and depth of a point given in the camera frame.
void Project(const CameraIntrinsics& k, const Eigen::Vector3d& cP, double* u, double* v) {
  *u = k.cx + k.fx * cP.x() / cP.z();
  *v = k.cy + k.fy * cP.y() / cP.z();
}

TEST(PaperLawTest, TargetRightAndBelowMovesTheCameraRightAndDown) {
  const PaperLaw law{PaperLawParams()};
  const CameraIntrinsics k = D435();
  // Target at (cx + 100, cy + 60): e = centre - target = (-100, -60).
  const CameraStep step = law.StepFor(k.cx - (k.cx + 100), k.cy - (k.cy + 60), 0.0, 1.0 / 30);
  EXPECT_GT(step.cMcnext.translation().x(), 0.0) << "optical x (right) must grow";
  EXPECT_GT(step.cMcnext.translation().y(), 0.0) << "optical y (down) must grow";
  EXPECT_DOUBLE_EQ(step.cMcnext.translation().z(), 0.0);
  EXPECT_TRUE(step.cMcnext.linear().isIdentity(1e-15)) << "orientation must be held";
  // Left and above: the opposite.
  const CameraStep back = law.StepFor(+100, +60, 0.0, 1.0 / 30);
  EXPECT_LT(back.cMcnext.translation().x(), 0.0);
  EXPECT_LT(back.cMcnext.translation().y(), 0.0);
}

TEST(PaperLawTest, StepsAreProportionalClampedAndForwardIsConstant) {
  PaperLawParams params;
  params.gain_lateral = 1e-4;
  params.gain_vertical = 2e-4;
  params.forward_step = 0.003;
  params.max_lateral_step = 0.005;
  const PaperLaw law(params);
  const CameraStep step = law.StepFor(-10.0, 10.0, 0.003, 0.1);
  EXPECT_NEAR(step.cMcnext.translation().x(), 1e-3, 1e-12);
  EXPECT_NEAR(step.cMcnext.translation().y(), -2e-3, 1e-12);
  EXPECT_NEAR(step.cMcnext.translation().z(), 0.003, 1e-12);
  EXPECT_NEAR(step.twist[0], 1e-2, 1e-12);  // step / dt
  const CameraStep big = law.StepFor(-1000.0, 0.0, 0.01, 0.1);
  EXPECT_NEAR(big.cMcnext.translation().x(), 0.005, 1e-12) << "lateral clamp";
  EXPECT_NEAR(big.cMcnext.translation().z(), 0.003, 1e-12) << "forward never above the step";
  EXPECT_NEAR(law.StepFor(0.0, 0.0, -0.01, 0.1).cMcnext.translation().z(), 0.0, 1e-12)
      << "never backward";
}

TEST(PaperLawTest, ClosedLoopOnAKinematicCameraCentresTheTarget) {
  const PaperLaw law{PaperLawParams()};
  const CameraIntrinsics k = D435();
  Eigen::Isometry3d wMc = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d wP(0.06, 0.04, 0.5);
  double u = 0, v = 0;
  Project(k, wMc.inverse() * wP, &u, &v);
  const double initial_error = std::hypot(k.cx - u, k.cy - v);
  for (int cycle = 0; cycle < 300; ++cycle) {
    Project(k, wMc.inverse() * wP, &u, &v);
    wMc = wMc * law.StepFor(k.cx - u, k.cy - v, 0.0, 1.0 / 30).cMcnext;
  }
  Project(k, wMc.inverse() * wP, &u, &v);
  EXPECT_GT(initial_error, 80.0);
  EXPECT_LT(std::hypot(k.cx - u, k.cy - v), 0.5);
}

TEST(IbvsLawTest, KinematicCameraConvergesOnAStaticPointAndStopsAtZStar) {
  const CameraIntrinsics k = D435();
  constexpr double kZStar = 0.20;
  constexpr double kDt = 1.0 / 30;
  IbvsLaw law(IbvsParams(), k, kZStar);
  Eigen::Isometry3d wMc = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d wP(0.09, -0.06, 0.65);  // about (405, 183) px at Z = 0.65 m
  double u = 0, v = 0;
  double min_depth = 1e9;
  for (int cycle = 0; cycle < 900; ++cycle) {
    const Eigen::Vector3d cP = wMc.inverse() * wP;
    min_depth = std::min(min_depth, cP.z());
    Project(k, cP, &u, &v);
    const CameraStep step = law.StepFor(u, v, cP.z(), true, kDt);
    EXPECT_LE(std::abs(step.twist[0]), IbvsParams().max_linear_velocity + 1e-12);
    EXPECT_NEAR(step.twist.tail<3>().norm(), 0.0, 1e-12) << "translation-only by default";
    wMc = wMc * step.cMcnext;
  }
  const Eigen::Vector3d cP = wMc.inverse() * wP;
  Project(k, cP, &u, &v);
  EXPECT_LT(std::hypot(k.cx - u, k.cy - v), 0.5) << "u " << u << " v " << v;
  EXPECT_NEAR(cP.z(), kZStar, 1e-3);
  EXPECT_GE(min_depth, kZStar - 1e-6) << "never nearer than Z*";
}

TEST(IbvsLawTest, SixDofVariantAlsoConverges) {
  const CameraIntrinsics k = D435();
  IbvsParams params;
  params.translation_only = false;
  IbvsLaw law(params, k, 0.25);
  Eigen::Isometry3d wMc = Eigen::Isometry3d::Identity();
  const Eigen::Vector3d wP(-0.05, 0.04, 0.5);
  double u = 0, v = 0;
  for (int cycle = 0; cycle < 900; ++cycle) {
    const Eigen::Vector3d cP = wMc.inverse() * wP;
    Project(k, cP, &u, &v);
    wMc = wMc * law.StepFor(u, v, cP.z(), true, 1.0 / 30).cMcnext;
  }
  const Eigen::Vector3d cP = wMc.inverse() * wP;
  Project(k, cP, &u, &v);
  EXPECT_LT(std::hypot(k.cx - u, k.cy - v), 0.5);
  EXPECT_NEAR(cP.z(), 0.25, 1e-3);
}

TEST(IbvsLawTest, NotAdvancingKeepsTheDepth) {
  IbvsLaw law(IbvsParams(), D435(), 0.2);
  const CameraStep step = law.StepFor(400.0, 300.0, 0.6, false, 1.0 / 30);
  EXPECT_DOUBLE_EQ(step.twist[2], 0.0);
  EXPECT_GT(step.twist[0], 0.0) << "target right: camera right";
  EXPECT_GT(step.twist[1], 0.0) << "target below: camera down";
}

TEST(IbvsLawTest, AligningIsThePointTaskAloneInTheImagePlane) {
  // Not advancing, the law is v = -lambda(|e|) L+ e of the point feature with vz masked:
  // (vx, vy) = lambda Z (x, y), not shrunk by the depth feature's large log(Z / Z*) error.
  IbvsParams params;
  params.max_linear_velocity = params.max_align_velocity = 10.0;  // no saturation here
  IbvsLaw law(params, D435(), 0.2);
  const CameraIntrinsics k = D435();
  const double u = k.cx + 60.0, v = k.cy - 30.0, depth = 0.6;
  const CameraStep step = law.StepFor(u, v, depth, false, 1.0 / 30);
  const double x = (u - k.cx) / k.fx, y = (v - k.cy) / k.fy;
  const double spread = params.gain_at_zero - params.gain_at_infinity;
  // vpServo evaluates vpAdaptiveGain at the infinity norm of L+ e = -Z (x, y).
  const double norm = depth * std::max(std::abs(x), std::abs(y));
  const double lambda =
      spread * std::exp(-params.gain_slope_at_zero * norm / spread) + params.gain_at_infinity;
  EXPECT_NEAR(step.twist[0], lambda * depth * x, 1e-9);
  EXPECT_NEAR(step.twist[1], lambda * depth * y, 1e-9);
  EXPECT_DOUBLE_EQ(step.twist[2], 0.0);
  EXPECT_NEAR(law.last_error()[2], std::log(depth / 0.2), 1e-12);
}

TEST(IbvsLawTest, AMovingTargetsVelocityIsAddedAndTheStopDepthHoldsRelativeToIt) {
  // Centred at Z*: the plain law asks nothing; with the target's velocity it moves with it.
  IbvsLaw law(IbvsParams(), D435(), 0.2);
  const CameraIntrinsics k = D435();
  const Eigen::Vector3d velocity(0.02, -0.01, 0.015);
  const CameraStep still = law.StepFor(k.cx, k.cy, 0.2, true, 1.0 / 30);
  EXPECT_NEAR(still.twist.head<3>().norm(), 0.0, 1e-12);
  const CameraStep moving = law.StepFor(k.cx, k.cy, 0.2, true, 1.0 / 30, velocity);
  EXPECT_NEAR((moving.twist.head<3>() - velocity).norm(), 0.0, 1e-12);
  // Aligning keeps the distance to the target, so it moves in z as the target does.
  const CameraStep aligning = law.StepFor(k.cx + 30.0, k.cy, 0.5, false, 1.0 / 30, velocity);
  EXPECT_DOUBLE_EQ(aligning.twist[2], velocity.z());
  EXPECT_GT(aligning.twist[0], velocity.x()) << "target right: faster right than the target";
  // The paper's law adds the target's travel over the period to its step.
  PaperLaw paper{PaperLawParams()};
  const CameraStep paper_still = paper.StepFor(-20.0, 10.0, 0.002, 1.0 / 30);
  const CameraStep paper_moving = paper.StepFor(-20.0, 10.0, 0.002, 1.0 / 30, velocity);
  EXPECT_NEAR(
      (paper_moving.cMcnext.translation() - paper_still.cMcnext.translation() - velocity / 30.0)
          .norm(),
      0.0, 1e-12);
}

TEST(IbvsLawTest, RejectsBadInput) {
  IbvsLaw law(IbvsParams(), D435(), 0.2);
  EXPECT_THROW(law.StepFor(320.0, 240.0, 0.0, true, 1.0 / 30), std::invalid_argument);
  EXPECT_THROW(law.StepFor(NAN, 240.0, 0.5, true, 1.0 / 30), std::invalid_argument);
  EXPECT_THROW(IbvsLaw(IbvsParams(), CameraIntrinsics(), 0.2), std::invalid_argument);
}

TEST(PaperLawTest, InterfaceLandsOnTheStopDepthAndStopsOnDepthAlone) {
  PaperLawParams params;
  params.forward_step = 0.005;
  PaperLaw law(params);
  EXPECT_FALSE(law.stop_rule().wait_for_centring);
  LawInput input;
  input.advance = input.depth_valid = true;
  input.depth = 0.203;
  input.stop_depth = 0.200;
  input.dt = 1.0 / 30;
  LawOutput out = law.Compute(input);
  ASSERT_FALSE(out.hold);
  EXPECT_TRUE(out.hold_orientation);
  EXPECT_NEAR(out.step.cMcnext.translation().z(), 0.003, 1e-12) << "shortened to the stop";
  input.advance = false;
  EXPECT_DOUBLE_EQ(law.Compute(input).step.cMcnext.translation().z(), 0.0) << "aligning";
  input.advance = true;
  input.depth_valid = false;
  EXPECT_DOUBLE_EQ(law.Compute(input).step.cMcnext.translation().z(), 0.0) << "no depth";
}

TEST(IbvsLawTest, InterfaceRemembersADepthForAWhileThenHolds) {
  IbvsLaw law(IbvsParams(), D435(), 0.2, /*depth_memory=*/0.5);
  EXPECT_TRUE(law.stop_rule().wait_for_centring);
  LawInput input;
  input.u = 400.0;
  input.v = 300.0;
  input.advance = true;
  input.stop_depth = 0.2;
  input.dt = 1.0 / 30;
  input.depth_valid = false;
  input.last_valid_depth = 0.6;
  input.last_valid_depth_age = 0.4;
  const LawOutput remembered = law.Compute(input);
  ASSERT_FALSE(remembered.hold);
  EXPECT_GT(remembered.step.twist[2], 0.0) << "advances on the remembered depth";
  input.last_valid_depth_age = 0.6;
  const LawOutput held = law.Compute(input);
  EXPECT_TRUE(held.hold);
  EXPECT_NE(held.hold_reason.find("no valid depth"), std::string::npos) << held.hold_reason;
}

}  // namespace
}  // namespace pruning_visp_servo
