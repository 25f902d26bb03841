// EGL renderer: exact projection (marker at its projected pixel), depth and D435 model, texture,
// light (sun strength, exposure) and the sun's shadows.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "pruning_sim/renderer.h"

namespace pruning_sim {
namespace {

class RendererTest : public ::testing::Test {
 protected:
  void SetUp() override {
    renderer_.reset(new Renderer(RendererOptions()));
    Light light;
    light.sun_direction = Eigen::Vector3f(0, 0, -1);  // the camera looks along world +z here
    renderer_->SetLight(light);
  }
  std::unique_ptr<Renderer> renderer_;
};

Appearance Flat(float r, float g, float b) {
  Appearance a;
  a.color = Eigen::Vector3f(r, g, b);
  a.tex_mix = 0.0f;
  return a;
}

TEST_F(RendererTest, MarkerRendersAtItsProjectedPixel) {
  const CameraIntrinsics cam = pruning_description::D435Intrinsics640x480();
  // Points in the optical frame (camera at the world origin), some at fractional pixels.
  const Eigen::Vector3d points[] = {{0.0, 0.0, 1.0},
                                    {0.1234, -0.0567, 0.8},
                                    {-0.31, 0.2222, 1.7},
                                    {0.0071, 0.0033, 0.3},
                                    {0.52, -0.33, 1.2}};
  RenderOutput out;
  double worst = 0.0;
  for (const Eigen::Vector3d& p : points) {
    renderer_->ClearMeshes();
    Mesh marker;
    // A disk of 12 px radius: the centroid of the pixel centres it covers estimates its
    // centre to a small fraction of a pixel (a square would quantise it to whole pixels).
    const double radius_px = 12.0;
    AppendDisk(p, Eigen::Vector3d(0, 0, -1), radius_px * p.z() / cam.fx, 96, Flat(1, 0, 0),
               &marker);
    renderer_->AddMesh(marker);
    renderer_->Render(Eigen::Isometry3d::Identity(), &out);
    double su = 0, sv = 0;
    int n = 0;
    for (int j = 0; j < cam.height; ++j) {
      for (int i = 0; i < cam.width; ++i) {
        const uint8_t* px = &out.rgb[(static_cast<size_t>(j) * cam.width + i) * 3];
        if (px[0] > 100 && px[1] < 30 && px[2] < 30) {
          su += i;
          sv += j;
          ++n;
        }
      }
    }
    ASSERT_GT(n, 400) << "marker not found for " << p.transpose();
    double u, v;
    ASSERT_TRUE(ProjectPoint(cam, p, &u, &v));
    // The issue asks <= 0.5 px; 0.25 px also catches a half-pixel convention slip.
    EXPECT_NEAR(su / n, u, 0.25) << p.transpose();
    EXPECT_NEAR(sv / n, v, 0.25) << p.transpose();
    worst = std::max(worst, std::max(std::abs(su / n - u), std::abs(sv / n - v)));
    // Linear depth at the marker's centre pixel is its z.
    const size_t centre = static_cast<size_t>(std::lround(v)) * cam.width + std::lround(u);
    EXPECT_NEAR(out.depth[centre], p.z(), 1e-4);
  }
  std::printf("marker centroid vs projection: worst error %.3f px\n", worst);
  RecordProperty("worst_marker_error_px", std::to_string(worst));
}

TEST_F(RendererTest, D435DepthModelMatchesNoiseAndRange) {
  const CameraIntrinsics cam = pruning_description::D435Intrinsics640x480();
  const DepthModel model;
  const double z = 1.5;
  Mesh wall;
  AppendSquare(Eigen::Vector3d(0, 0, z), Eigen::Vector3d(0, 0, -1), 1.0, Flat(0.5, 0.5, 0.5),
               &wall);
  renderer_->AddMesh(wall);
  RenderOutput out;
  renderer_->Render(Eigen::Isometry3d::Identity(), &out);
  const DepthNoiser noiser(model, cam.fx, 3);
  std::vector<uint16_t> d1, d2;
  noiser.Apply(out.depth, 10, &d1);
  noiser.Apply(out.depth, 10, &d2);
  EXPECT_EQ(d1, d2);  // seeded
  const double rms = DepthNoiseRms(model, cam.fx, z);
  double sum = 0, sum2 = 0, max_err = 0;
  int n = 0;
  for (int j = 200; j < 280; ++j) {
    for (int i = 280; i < 360; ++i) {
      const double err = d1[j * cam.width + i] * model.depth_unit - z;
      sum += err;
      sum2 += err * err;
      max_err = std::max(max_err, std::abs(err));
      ++n;
    }
  }
  const double mean = sum / n, std_dev = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.1 * rms + model.depth_unit);
  EXPECT_NEAR(std_dev, rms, 0.1 * rms);
  EXPECT_LT(max_err, 5.0 * rms + model.depth_unit);
  // Sky (nothing hit) reads 0; so does anything nearer than min_z.
  EXPECT_EQ(d1[0], 0);
  std::vector<float> near(out.depth.size(), static_cast<float>(0.9 * model.min_z));
  noiser.Apply(near, 0, &d1);
  EXPECT_EQ(d1[1000], 0);
}

TEST_F(RendererTest, BarkTextureHasHighFrequencyDetail) {
  Mesh wall;
  Appearance bark;
  bark.color = Eigen::Vector3f(0.62f, 0.48f, 0.38f);
  AppendSquare(Eigen::Vector3d(0, 0, 0.4), Eigen::Vector3d(0, 0, -1), 0.6, bark, &wall);
  renderer_->AddMesh(wall);
  RenderOutput out;
  renderer_->Render(Eigen::Isometry3d::Identity(), &out);
  // Mean absolute luminance difference between neighbouring pixels, and a local-contrast check.
  const int w = 640;
  double grad = 0;
  int n = 0;
  for (int j = 100; j < 380; ++j) {
    for (int i = 100; i < 540; ++i) {
      const uint8_t* a = &out.rgb[(j * w + i) * 3];
      const uint8_t* b = &out.rgb[(j * w + i + 1) * 3];
      const uint8_t* c = &out.rgb[((j + 1) * w + i) * 3];
      grad += std::abs(a[1] - b[1]) + std::abs(a[1] - c[1]);
      ++n;
    }
  }
  EXPECT_GT(grad / n, 6.0) << "bark texture too smooth for a point tracker";
  // Same input, same image.
  RenderOutput again;
  renderer_->Render(Eigen::Isometry3d::Identity(), &again);
  EXPECT_EQ(out.rgb, again.rgb);
}

TEST_F(RendererTest, DistantBarkFactorIsTheTexturesMeanColour) {
  const std::vector<uint8_t> bark = MakeBarkTexture(512, RendererOptions().texture_seed);
  double mean[3] = {0, 0, 0};
  for (size_t i = 0; i < bark.size(); i += 4)
    for (int c = 0; c < 3; ++c) mean[c] += bark[i + c] / 255.0;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(1.6 * mean[c] / (bark.size() / 4), kDistantBarkFactor[c], 0.005) << "channel " << c;
  }
}

// A grey wall 1.5 m ahead of the camera (at the world origin, looking along +z), a 10 cm plate
// 1.2 m ahead, and the sun behind the camera and to its right, towards (0.3, 0, -1): the plate's
// shadow falls on the wall 9 cm to the left of the plate, from 57 to 16 px left of the centre
// column, the plate itself covering +-26 px.
class ShadowTest : public ::testing::Test {
 protected:
  void SetUp() override {
    RendererOptions options;
    options.shadows = true;
    renderer_.reset(new Renderer(options));
    plain_.reset(new Renderer(RendererOptions()));
    for (Renderer* r : {renderer_.get(), plain_.get()}) {
      Light light;
      light.sun_direction = Eigen::Vector3f(0.3f, 0.0f, -1.0f);
      r->SetLight(light);
      Mesh wall, plate;
      AppendSquare(Eigen::Vector3d(0, 0, 1.5), Eigen::Vector3d(0, 0, -1), 2.0,
                   Flat(0.8f, 0.8f, 0.8f), &wall);
      AppendSquare(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(0, 0, -1), 0.1,
                   Flat(0.2f, 0.2f, 0.9f), &plate);
      r->AddMesh(wall);
      plate_ = r->AddMesh(plate);
    }
  }
  // Green of the wall's pixel `left` px left of the principal point, on its row.
  static int WallGreen(const RenderOutput& out, int left) {
    const CameraIntrinsics cam = pruning_description::D435Intrinsics640x480();
    const int i = static_cast<int>(std::lround(cam.cx)) - left,
              j = static_cast<int>(std::lround(cam.cy));
    return out.rgb[(static_cast<size_t>(j) * cam.width + i) * 3 + 1];
  }
  std::unique_ptr<Renderer> renderer_, plain_;
  int plate_ = -1;
};

TEST_F(ShadowTest, ThePlatesShadowFallsWhereTheSunsRaysPutItAndNowhereElse) {
  RenderOutput shadowed, flat;
  renderer_->Render(Eigen::Isometry3d::Identity(), &shadowed);
  plain_->Render(Eigen::Isometry3d::Identity(), &flat);
  // In the sun: 0.8 * (0.30 + 0.55 * cos(16.7 deg)) = 0.661 of 255; in the shadow: ambient 0.30.
  const double lit = 255.0 * 0.8 * (0.30 + 0.55 * (1.0 / std::sqrt(1.09)));
  const double dark = 255.0 * 0.8 * 0.30;
  for (int left : {36, 45, 52}) {
    EXPECT_NEAR(WallGreen(shadowed, left), dark, 1.5) << left << " px left: in the shadow";
    EXPECT_NEAR(WallGreen(flat, left), lit, 1.5) << left << " px left, without shadows";
  }
  for (int left : {-60, -30, 65, 90, 200}) {  // right of the plate, left of the shadow
    EXPECT_NEAR(WallGreen(shadowed, left), lit, 1.5) << left << " px left: in the sun";
  }
  // Only the wall's shadowed part differs from the render without shadows.
  size_t differing = 0;
  for (size_t k = 0; k < flat.rgb.size(); ++k) differing += flat.rgb[k] != shadowed.rgb[k];
  const double shadow_pixels = (57.0 - 26.0) * (0.1 * 615.0 / 1.5) * 3;  // columns x rows x rgb
  EXPECT_GT(differing, 0.7 * shadow_pixels);
  EXPECT_LT(differing, 1.3 * shadow_pixels);
  EXPECT_EQ(shadowed.depth, flat.depth);
}

TEST_F(ShadowTest, SunStrengthAndExposureScaleTheColour) {
  RenderOutput out;
  Light light = renderer_->light();
  light.exposure = 0.5f;
  renderer_->SetLight(light);
  renderer_->Render(Eigen::Isometry3d::Identity(), &out);
  EXPECT_NEAR(WallGreen(out, 200), 0.5 * 255.0 * 0.8 * (0.30 + 0.55 / std::sqrt(1.09)), 1.0);
  EXPECT_NEAR(WallGreen(out, 45), 0.5 * 255.0 * 0.8 * 0.30, 1.0);
  light.exposure = 1.0f;
  light.sun_strength = 0.0f;  // no sun: the ambient light alone, shadow or not
  renderer_->SetLight(light);
  renderer_->Render(Eigen::Isometry3d::Identity(), &out);
  EXPECT_NEAR(WallGreen(out, 200), 255.0 * 0.8 * 0.30, 1.0);
  EXPECT_NEAR(WallGreen(out, 45), 255.0 * 0.8 * 0.30, 1.0);
  light.exposure = 0.0f;
  EXPECT_THROW(renderer_->SetLight(light), std::invalid_argument);
  light.exposure = 1.0f;
  light.sun_direction = Eigen::Vector3f::Zero();
  EXPECT_THROW(renderer_->SetLight(light), std::invalid_argument);
}

TEST_F(ShadowTest, TheShadowMapIsRenderedAgainOnlyWhenSomethingTheSunSeesMoved) {
  RenderOutput out;
  Eigen::Isometry3d camera = Eigen::Isometry3d::Identity();
  renderer_->Render(camera, &out);
  renderer_->Render(camera, &out);
  EXPECT_EQ(renderer_->shadow_map_renders(), 1u);
  camera.translation().x() = 0.002;  // within the square's grid: the same square
  renderer_->Render(camera, &out);
  renderer_->SetWind(0.0, 0.5, 1.0);  // still air at another time: nothing moved
  renderer_->Render(camera, &out);
  EXPECT_EQ(renderer_->shadow_map_renders(), 1u);
  Eigen::Isometry3d moved = Eigen::Isometry3d::Identity();
  moved.translation().x() = 0.2;
  renderer_->SetModelPose(plate_, moved);
  renderer_->Render(camera, &out);
  EXPECT_EQ(renderer_->shadow_map_renders(), 2u);
  // The plate moved 20 cm to the right, and so did its shadow: 45 px left is in the sun now.
  EXPECT_NEAR(WallGreen(out, 45), 255.0 * 0.8 * (0.30 + 0.55 / std::sqrt(1.09)), 1.5);
  camera.translation().x() = 1.0;  // the camera a metre on: another square
  renderer_->Render(camera, &out);
  EXPECT_EQ(renderer_->shadow_map_renders(), 3u);
}

TEST(ProjectionTest, ConventionPixelCentreAtInteger) {
  const CameraIntrinsics cam = pruning_description::D435Intrinsics640x480();
  double u, v;
  ASSERT_TRUE(ProjectPoint(cam, Eigen::Vector3d(0, 0, 1), &u, &v));
  EXPECT_DOUBLE_EQ(u, cam.cx);
  EXPECT_DOUBLE_EQ(v, cam.cy);
  EXPECT_FALSE(ProjectPoint(cam, Eigen::Vector3d(0, 0, -1), &u, &v));
  EXPECT_TRUE(InImage(cam, -0.49, 479.49));
  EXPECT_FALSE(InImage(cam, 639.5, 10));
  // The GL matrix maps (u, v) to window coordinates (u + 0.5, v + 0.5).
  const Eigen::Matrix4d p = ProjectionMatrix(cam, 0.02, 60.0);
  const Eigen::Vector4d clip = p * Eigen::Vector4d(0.1, -0.05, 0.7, 1.0);
  ProjectPoint(cam, Eigen::Vector3d(0.1, -0.05, 0.7), &u, &v);
  EXPECT_NEAR((clip.x() / clip.w() + 1) * 0.5 * cam.width, u + 0.5, 1e-9);
  EXPECT_NEAR((clip.y() / clip.w() + 1) * 0.5 * cam.height, v + 0.5, 1e-9);
}

}  // namespace
}  // namespace pruning_sim
