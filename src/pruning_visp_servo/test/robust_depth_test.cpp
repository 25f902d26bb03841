// Robust depth at a pixel: median of valid pixels, min-Z aware; branch radius estimate.
#include <cmath>

#include <gtest/gtest.h>

#include "cylinder_depth.h"
#include "pruning_visp_servo/robust_depth.h"

namespace pruning_visp_servo {
namespace {

DepthImage Constant(float z, int width = 64, int height = 48) {
  DepthImage image;
  image.width = width;
  image.height = height;
  image.depth_m.assign(static_cast<size_t>(width) * height, z);
  return image;
}

void Set(DepthImage* image, int row, int col, float z) {
  image->depth_m[static_cast<size_t>(row) * image->width + col] = z;
}

TEST(RobustDepthTest, MedianIgnoresOutliersAndHoles) {
  DepthImage image = Constant(0.5f);
  Set(&image, 20, 30, 3.0f);  // background through a gap
  Set(&image, 21, 31, 0.0f);  // no data
  Set(&image, 19, 29, NAN);   // invalid
  Set(&image, 22, 32, 0.1f);  // nearer than min-Z: not data
  const DepthEstimate estimate = RobustDepthAt(image, 30.5, 20.5, RobustDepthParams());
  ASSERT_TRUE(estimate.valid) << estimate.reason;
  EXPECT_NEAR(estimate.depth, 0.5, 1e-6);
  EXPECT_EQ(estimate.window_pixels, 49);
  EXPECT_EQ(estimate.valid_pixels, 49 - 3);
}

TEST(RobustDepthTest, MostlyEmptyWindowIsNotADepth) {
  DepthImage image = Constant(0.0f);
  Set(&image, 20, 30, 0.5f);
  const DepthEstimate estimate = RobustDepthAt(image, 30.0, 20.0, RobustDepthParams());
  EXPECT_FALSE(estimate.valid);
  EXPECT_TRUE(estimate.mostly_empty);
  EXPECT_FALSE(estimate.reason.empty());
}

TEST(RobustDepthTest, AllBelowMinZIsNotADepth) {
  RobustDepthParams params;
  params.min_z = 0.17;
  const DepthEstimate estimate = RobustDepthAt(Constant(0.15f), 30.0, 20.0, params);
  EXPECT_FALSE(estimate.valid);
  EXPECT_TRUE(estimate.mostly_empty);
}

TEST(RobustDepthTest, OutsideTheImageOrNanPixelIsRejected) {
  const DepthImage image = Constant(0.5f);
  EXPECT_FALSE(RobustDepthAt(image, -1.0, 10.0, RobustDepthParams()).valid);
  EXPECT_FALSE(RobustDepthAt(image, 10.0, 48.0, RobustDepthParams()).valid);
  EXPECT_FALSE(RobustDepthAt(image, NAN, 10.0, RobustDepthParams()).valid);
  EXPECT_FALSE(RobustDepthAt(DepthImage(), 1.0, 1.0, RobustDepthParams()).valid);
}

TEST(RobustDepthTest, WindowIsCutAtTheBorder) {
  const DepthEstimate estimate = RobustDepthAt(Constant(0.7f), 0.0, 0.0, RobustDepthParams());
  ASSERT_TRUE(estimate.valid);
  EXPECT_EQ(estimate.window_pixels, 16);
  EXPECT_NEAR(estimate.depth, 0.7, 1e-6);
}

TEST(RobustDepthTest, EvenCountTakesTheMiddleMean) {
  RobustDepthParams params;
  params.window_half_size = 0;
  DepthImage image = Constant(0.4f, 4, 1);
  EXPECT_NEAR(RobustDepthAt(image, 2.0, 0.0, params).depth, 0.4, 1e-6);
  params.window_half_size = 1;  // pixels 1..3 -> 3 values
  Set(&image, 0, 1, 0.6f);
  Set(&image, 0, 3, 0.0f);  // two valid: 0.6, 0.4 -> 0.5
  EXPECT_NEAR(RobustDepthAt(image, 2.0, 0.0, params).depth, 0.5, 1e-6);
}

// Branch radius at the projection of the cylinder's axis point cP0 (the tracked pixel).
double RadiusAtAxisPoint(const DepthImage& image, const CameraIntrinsics& k,
                         const Eigen::Vector3d& cP0, const RobustDepthParams& params) {
  const double u = k.cx + k.fx * cP0.x() / cP0.z(), v = k.cy + k.fy * cP0.y() / cP0.z();
  const DepthEstimate depth = RobustDepthAt(image, u, v, params);
  EXPECT_TRUE(depth.valid) << depth.reason;
  return EstimateBranchRadius(image, u, v, depth.depth, k.fx, params);
}

TEST(BranchRadiusTest, TiltedCylinderGivesItsRadius) {
  const CameraIntrinsics k = D435();
  const double kRadius = 0.008;
  for (const float background : {2.0f, 0.0f}) {
    for (const double tilt_deg : {30.0, 0.0, 90.0, -60.0, 45.0}) {
      const double tilt = tilt_deg * M_PI / 180.0;
      // Surface at 0.20 m on the optical axis, then 3 cm off it.
      for (const Eigen::Vector3d& cP0 :
           {Eigen::Vector3d(0.0, 0.0, 0.20 + kRadius), Eigen::Vector3d(0.03, -0.02, 0.25)}) {
        DepthImage image;
        RenderCylinder(k, cP0, Eigen::Vector3d(std::cos(tilt), std::sin(tilt), 0.0), kRadius,
                       background, &image);
        const double radius = RadiusAtAxisPoint(image, k, cP0, RobustDepthParams());
        EXPECT_NEAR(radius, kRadius, 1e-3) << "tilt " << tilt_deg << " deg, background "
                                           << background << ", axis point " << cP0.transpose();
      }
    }
  }
}

TEST(BranchRadiusTest, ThickBranchIsClampedAndThinOneStillSeen) {
  const CameraIntrinsics k = D435();
  const Eigen::Vector3d axis(std::cos(0.5), std::sin(0.5), 0.0);
  RobustDepthParams params;
  DepthImage image;
  const Eigen::Vector3d thick(0.0, 0.0, 0.2 + 0.03);
  RenderCylinder(k, thick, axis, 0.03, 2.0f, &image);
  EXPECT_NEAR(RadiusAtAxisPoint(image, k, thick, params), params.max_branch_radius, 1e-9);
  const Eigen::Vector3d thin(0.0, 0.0, 0.2 + 0.005);
  RenderCylinder(k, thin, axis, 0.005, 2.0f, &image);
  EXPECT_NEAR(RadiusAtAxisPoint(image, k, thin, params), 0.005, 1e-3);
}

TEST(BranchRadiusTest, WideSurfaceOrBorderGivesNoEstimate) {
  const CameraIntrinsics k = D435();
  // A wall: every direction runs past any branch width.
  const DepthImage wall = Constant(0.25f, k.width, k.height);
  EXPECT_TRUE(
      std::isnan(EstimateBranchRadius(wall, 320.0, 240.0, 0.25, k.fx, RobustDepthParams())));
  // A branch whose silhouette reaches the image border.
  DepthImage image;
  RenderCylinder(k, Eigen::Vector3d(0.0, 0.0, 0.2), Eigen::Vector3d(1.0, 0.0, 0.0), 0.008, 2.0f,
                 &image);
  EXPECT_TRUE(
      std::isnan(EstimateBranchRadius(image, 2.0, 240.0, 0.192, k.fx, RobustDepthParams())));
  // No data at the pixel, bad inputs.
  EXPECT_TRUE(
      std::isnan(EstimateBranchRadius(image, 320.0, 10.0, 0.192, k.fx, RobustDepthParams())));
  EXPECT_TRUE(
      std::isnan(EstimateBranchRadius(image, NAN, 240.0, 0.192, k.fx, RobustDepthParams())));
  EXPECT_TRUE(
      std::isnan(EstimateBranchRadius(image, 320.0, 240.0, 0.192, 0.0, RobustDepthParams())));
}

}  // namespace
}  // namespace pruning_visp_servo
