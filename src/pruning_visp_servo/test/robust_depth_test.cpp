// Robust depth at a pixel: median of valid pixels, min-Z aware.
#include <cmath>

#include <gtest/gtest.h>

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
  Set(&image, 20, 30, 3.0f);   // background through a gap
  Set(&image, 21, 31, 0.0f);   // no data
  Set(&image, 19, 29, NAN);    // invalid
  Set(&image, 22, 32, 0.1f);   // nearer than min-Z: not data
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

}  // namespace
}  // namespace pruning_visp_servo
