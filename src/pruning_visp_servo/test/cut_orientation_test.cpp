// The cut orientation's pieces without the loop: the branch axis from a ray-cast cylinder's
// depth image, the cut plane's normal, the angle between planes, the blade alignment and the
// axis filter.
#include <cmath>

#include <gtest/gtest.h>

#include "cylinder_depth.h"
#include "pruning_visp_servo/cut_orientation.h"

namespace pruning_visp_servo {
namespace {

constexpr double kDeg = M_PI / 180.0;

// The branch of radius r along cAxis whose surface point nearest the camera along the ray
// through (u, v) is the target: its depth image, the pixel and the robust depth there.
struct BranchView {
  DepthImage image;
  double u = 0.0, v = 0.0, z = 0.0;
};

BranchView ViewBranch(const Eigen::Vector3d& cAxisPoint, const Eigen::Vector3d& cAxis, double r) {
  BranchView view;
  const CameraIntrinsics k = D435();
  RenderCylinder(k, cAxisPoint, cAxis, r, 0.0f, &view.image);
  view.u = k.cx + k.fx * cAxisPoint.x() / cAxisPoint.z();
  view.v = k.cy + k.fy * cAxisPoint.y() / cAxisPoint.z();
  view.z = RobustDepthAt(view.image, view.u, view.v, RobustDepthParams()).depth;
  return view;
}

TEST(BranchAxis, EstimatedWithinADegreeForBranchesAcrossAndAlongTheView) {
  const CameraIntrinsics k = D435();
  struct Case {
    Eigen::Vector3d axis;
    double radius, depth;
  };
  // Across the image, tilted, pointing 60 deg into the view, thin and thick, near and far.
  const Case cases[] = {{{1.0, 0.0, 0.0}, 0.005, 0.25},
                        {{1.0, 0.3, 0.0}, 0.0125, 0.25},
                        {{0.5, 0.1, 0.86}, 0.008, 0.3},
                        {{-0.8, 0.6, 0.2}, 0.01, 0.45},
                        {{0.87, -0.37, 0.31}, 0.006, 0.6}};
  for (const Case& c : cases) {
    const BranchView view =
        ViewBranch(Eigen::Vector3d(0.01, -0.005, c.depth + c.radius), c.axis, c.radius);
    ASSERT_GT(view.z, 0.0);
    const BranchAxisEstimate estimate =
        EstimateBranchAxis(view.image, k, view.u, view.v, view.z, BranchAxisParams());
    ASSERT_TRUE(estimate.valid) << estimate.reason << " axis " << c.axis.transpose();
    EXPECT_LT(PlaneAngle(estimate.axis, c.axis), 1.0 * kDeg)
        << c.axis.transpose() << " -> " << estimate.axis.transpose();
    EXPECT_GE(estimate.points, BranchAxisParams().min_points);
  }
}

TEST(BranchAxis, NoEstimateFromAWallNoDepthOrTheShearAlone) {
  const CameraIntrinsics k = D435();
  DepthImage wall;
  wall.width = k.width;
  wall.height = k.height;
  wall.depth_m.assign(static_cast<size_t>(k.width) * k.height, 0.3f);
  BranchAxisEstimate estimate = EstimateBranchAxis(wall, k, 320, 240, 0.3, BranchAxisParams());
  EXPECT_FALSE(estimate.valid);
  EXPECT_NE(estimate.reason.find("not a branch"), std::string::npos) << estimate.reason;
  DepthImage empty = wall;
  empty.depth_m.assign(empty.depth_m.size(), 0.0f);
  estimate = EstimateBranchAxis(empty, k, 320, 240, 0.3, BranchAxisParams());
  EXPECT_FALSE(estimate.valid);
  EXPECT_NE(estimate.reason.find("too few"), std::string::npos) << estimate.reason;
  // Everything nearer than self_view_depth may be the shear: a branch there is not used.
  const BranchView near = ViewBranch(Eigen::Vector3d(0, 0, 0.2), Eigen::Vector3d::UnitX(), 0.008);
  EXPECT_FALSE(EstimateBranchAxis(near.image, k, near.u, near.v, near.z, BranchAxisParams()).valid);
  EXPECT_FALSE(EstimateBranchAxis(wall, k, 320, 240, 0.0, BranchAxisParams()).valid);
}

TEST(BranchAxis, ATwigCrossingInFrontIsNotTakenForTheBranch) {
  const CameraIntrinsics k = D435();
  const Eigen::Vector3d axis(1.0, 0.2, 0.1);
  BranchView view = ViewBranch(Eigen::Vector3d(0.0, 0.0, 0.35), axis, 0.008);
  // A thin twig 1.2 cm in front of the branch, crossing it 1.5 cm from the target.
  DepthImage twig;
  RenderCylinder(k, Eigen::Vector3d(0.015, 0.0, 0.33), Eigen::Vector3d(0.1, 1.0, 0.0), 0.002, 0.0f,
                 &twig);
  for (size_t i = 0; i < twig.depth_m.size(); ++i) {
    if (twig.depth_m[i] > 0.0f &&
        !(view.image.depth_m[i] > 0.0f && view.image.depth_m[i] < twig.depth_m[i])) {
      view.image.depth_m[i] = twig.depth_m[i];
    }
  }
  const BranchAxisEstimate estimate =
      EstimateBranchAxis(view.image, k, view.u, view.v, view.z, BranchAxisParams());
  ASSERT_TRUE(estimate.valid) << estimate.reason;
  // Not part of the branch (another depth), but it hides part of it at a slant, and the patch
  // left is cut obliquely: 1.8 deg here, 1.4 deg at 2 cm, 0.2 deg at 3 cm.
  EXPECT_LT(PlaneAngle(estimate.axis, axis), 2.5 * kDeg) << estimate.axis.transpose();
}

TEST(BranchAxis, TheLeaderBesideASteepLateralIsNotPartOfIt) {
  // A lateral rising 37 deg from the leader, the target 5 cm beyond the leader's surface: the
  // leader (r 2 cm) comes within the neighbourhood beside it, at other depths.
  const CameraIntrinsics k = D435();
  const Eigen::Vector3d lateral = Eigen::Vector3d(0.35, -0.8, -0.45).normalized();
  BranchView view = ViewBranch(Eigen::Vector3d(0.0, 0.0, 0.3), lateral, 0.0055);
  DepthImage leader;
  RenderCylinder(k, Eigen::Vector3d(-0.02, 0.0, 0.33), Eigen::Vector3d(0.0, 1.0, 0.15), 0.02, 0.0f,
                 &leader);
  for (size_t i = 0; i < leader.depth_m.size(); ++i) {
    const float near = view.image.depth_m[i];
    if (leader.depth_m[i] > 0.0f && !(near > 0.0f && near < leader.depth_m[i])) {
      view.image.depth_m[i] = leader.depth_m[i];
    }
  }
  const BranchAxisEstimate estimate =
      EstimateBranchAxis(view.image, k, view.u, view.v, view.z, BranchAxisParams());
  ASSERT_TRUE(estimate.valid) << estimate.reason;
  EXPECT_LT(PlaneAngle(estimate.axis, lateral), 1.0 * kDeg) << estimate.axis.transpose();
  // Without the connectivity (any step allowed) the leader pulls the axis off (22 deg).
  BranchAxisParams anything;
  anything.depth_continuity = 1.0;
  const BranchAxisEstimate blind =
      EstimateBranchAxis(view.image, k, view.u, view.v, view.z, anything);
  EXPECT_FALSE(blind.valid && PlaneAngle(blind.axis, lateral) < 1.0 * kDeg);
}

TEST(CutPlane, PerpendicularOrTiltedUpByTheCutAngle) {
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.0, 0.2).normalized();
  EXPECT_LT((CutPlaneNormal(axis, up, 0.0) - axis).norm(), 1e-12);
  const Eigen::Vector3d tilted = CutPlaneNormal(axis, up, 20.0 * kDeg);
  EXPECT_NEAR(std::acos(tilted.dot(axis)), 20.0 * kDeg, 1e-9);
  EXPECT_GT(tilted.z(), axis.z());                              // toward up
  EXPECT_NEAR(tilted.y(), 0.0, 1e-12);                          // about the horizontal line across
  EXPECT_NEAR(CutPlaneNormal(up, up, 0.3).norm(), 1.0, 1e-12);  // a vertical branch: defined
  EXPECT_NEAR(std::acos(CutPlaneNormal(up, up, 0.3).dot(up)), 0.3, 1e-9);
}

TEST(CutPlane, PlaneAngleIsUnoriented) {
  const Eigen::Vector3d a(0.0, 0.924, 0.382), b(1.0, 0.0, 0.0);
  EXPECT_NEAR(PlaneAngle(a, b), 90.0 * kDeg, 1e-3);
  EXPECT_NEAR(PlaneAngle(a, -a), 0.0, 1e-12);
  EXPECT_NEAR(PlaneAngle(Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1, 1, 0)), 45.0 * kDeg, 1e-12);
}

TEST(CutPlane, BladeAlignmentMatchesThePlanesAndTurnsTheViewLeast) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.0, 0.924, 0.382).normalized();  // the shear's
  const Eigen::Vector3d view = Eigen::Vector3d::UnitZ();
  for (const Eigen::Vector3d& d :
       {Eigen::Vector3d(1.0, 0.15, 0.3), Eigen::Vector3d(0.6, -0.3, 0.74),
        Eigen::Vector3d(-0.3, -0.9, 0.1), Eigen::Vector3d(0, 0, 1)}) {
    const Eigen::Matrix3d R = BladeAlignment(n, d, view);
    EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-12);
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_LT(PlaneAngle(R * n, d), 1e-9) << d.transpose();
    // No rotation that matches the planes turns the view less: sample the free turn about d
    // (both signs of d) applied to this one.
    const double turned = std::acos(std::clamp((R * view).dot(view), -1.0, 1.0));
    for (int k = 0; k < 72; ++k) {
      const Eigen::Matrix3d other = Eigen::AngleAxisd(k * 5.0 * kDeg, d.normalized()) * R;
      EXPECT_LT(PlaneAngle(other * n, d), 1e-9);
      EXPECT_GE(std::acos(std::clamp((other * view).dot(view), -1.0, 1.0)), turned - 1e-9) << k;
      const Eigen::Matrix3d flipped = Eigen::AngleAxisd(M_PI, d.unitOrthogonal()) * other;
      EXPECT_GE(std::acos(std::clamp((flipped * view).dot(view), -1.0, 1.0)), turned - 1e-9) << k;
    }
  }
  // Already matching, seen the same way: nothing to turn.
  EXPECT_LT((BladeAlignment(n, n, view) - Eigen::Matrix3d::Identity()).norm(), 1e-12);
}

TEST(CutPlane, TheAxisFilterIgnoresTheEstimatesSignsAndKeepsTheLastOnes) {
  BranchAxisFilter filter(3);
  EXPECT_EQ(filter.axis(), Eigen::Vector3d::Zero());
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 0.1, 0.0).normalized();
  filter.Add(Eigen::Vector3d(0.0, 0.0, 1.0));  // pushed out by the three below
  filter.Add(axis);
  filter.Add(-axis);
  filter.Add(axis);
  EXPECT_EQ(filter.size(), 3);
  EXPECT_LT(PlaneAngle(filter.axis(), axis), 1e-9);
  filter.Reset();
  EXPECT_EQ(filter.size(), 0);
}

}  // namespace
}  // namespace pruning_visp_servo
