// Headless OpenGL 3.3 core RGB-D renderer through EGL (NVIDIA EGL device or Mesa llvmpipe).
//
// Pixel convention: see camera_model.h. The projection puts the point (x, y, z) of the optical
// frame at the centre of pixel (u, v) = (fx x / z + cx, fy y / z + cy); row 0 of the returned
// images is the top image row (v = 0), column 0 the left one. Depth is linear: the z
// coordinate in the optical frame [m], 0 where nothing was hit (sky).
#ifndef PRUNING_SIM_RENDERER_H_
#define PRUNING_SIM_RENDERER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pruning_sim/camera_model.h"
#include "pruning_sim/mesh.h"

namespace pruning_sim {

// The light of a frame (docs/evaluation.md, "Low sun and shadows"). Colour = albedo * (0.30 +
// 0.55 * sun_strength * max(n . sun, 0) * lit + 0.25 * sky(n)) * exposure, clamped to [0, 1];
// lit is 0 in the sun's shadow, 1 in the sun (and everywhere without shadows). The defaults
// are the flat light of the still scenario.
struct Light {
  Eigen::Vector3f sun_direction = Eigen::Vector3f(0.4f, -0.5f, 0.77f);  // towards the sun, world
  float sun_strength = 1.0f;  // scale of the direct sunlight (>= 0)
  float exposure = 1.0f;      // the camera's gain on every colour (> 0)
};

// Renderer settings.
struct RendererOptions {
  CameraIntrinsics camera = pruning_description::D435Intrinsics640x480();
  double near_clip = 0.02;  // [m]
  double far_clip = 60.0;   // [m]
  Eigen::Vector3f sky_color = Eigen::Vector3f(0.62f, 0.74f, 0.90f);
  uint32_t texture_seed = 7;        // bark texture noise seed
  std::string egl_device = "auto";  // auto | device | surfaceless
  // Shadow mapping of the sun: a depth map of shadow_map_size^2 texels seen from the sun,
  // covering a square of 2 * shadow_extent [m] (across the sun's rays) centred shadow_look_ahead
  // [m] ahead of the camera; outside it nothing is shadowed. It is re-rendered only when the
  // geometry, the sun or the square moved.
  bool shadows = false;
  int shadow_map_size = 2048;
  double shadow_extent = 1.5;      // [m]
  double shadow_look_ahead = 1.0;  // [m]
};

// Colour image (rgb8, row-major, top row first) and linear depth [m].
struct RenderOutput {
  std::vector<uint8_t> rgb;
  std::vector<float> depth;
};

// Owns one EGL context and its GL objects; use from one thread only.
class Renderer {
 public:
  explicit Renderer(const RendererOptions& options);  // throws std::runtime_error
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Uploads a mesh once (one vertex buffer each); returns its handle.
  int AddMesh(const Mesh& mesh);
  // Drops every mesh.
  void ClearMeshes();
  // Pose of a mesh in the world (identity by default).
  void SetModelPose(int handle, const Eigen::Isometry3d& wMo);
  // Wind sway of every vertex with sway modes (amplitude [m], frequency [Hz], time [s]).
  void SetWind(double amplitude, double frequency, double time);
  // The light of the next frames (throws std::invalid_argument on a bad value).
  void SetLight(const Light& light);
  const Light& light() const;

  // Renders the world seen from the colour optical frame at wMc (pose of the camera in the world).
  void Render(const Eigen::Isometry3d& wMc, RenderOutput* out);

  const RendererOptions& options() const { return options_; }
  // GL_RENDERER / GL_VERSION strings and which EGL path was taken.
  std::string Description() const;
  // Number of triangles uploaded.
  size_t triangle_count() const;
  // Shadow maps rendered so far (each Render with shadows renders one only when needed).
  uint64_t shadow_map_renders() const;

 private:
  struct Impl;
  RendererOptions options_;
  std::unique_ptr<Impl> impl_;
};

// The procedural bark texture (RGBA8, size x size, tileable), as uploaded to GL.
std::vector<uint8_t> MakeBarkTexture(int size, uint32_t seed);

// The sun's orthographic view of RendererOptions' shadow square for a camera at wMc: maps a world
// point to shadow-map texture coordinates (x, y in [0, 1] inside the square) and depth (0 at
// 40 m towards the sun, 1 at 40 m away from it). The square's centre snaps to a grid of whole
// texels (a quarter metre or so), so that it does not move, and the shadows do not shimmer,
// while the camera moves a little.
Eigen::Matrix4d ShadowMatrix(const RendererOptions& options, const Eigen::Vector3f& sun_direction,
                             const Eigen::Isometry3d& wMc);

// The OpenGL projection matrix of the pixel convention above (optical frame -> clip space).
Eigen::Matrix4d ProjectionMatrix(const CameraIntrinsics& camera, double near_clip, double far_clip);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_RENDERER_H_
