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

// Renderer settings.
struct RendererOptions {
  CameraIntrinsics camera = pruning_description::D435Intrinsics640x480();
  double near_clip = 0.02;  // [m]
  double far_clip = 60.0;   // [m]
  Eigen::Vector3f sky_color = Eigen::Vector3f(0.62f, 0.74f, 0.90f);
  Eigen::Vector3f sun_direction = Eigen::Vector3f(0.4f, -0.5f, 0.77f);  // towards the sun, world
  uint32_t texture_seed = 7;                                            // bark texture noise seed
  std::string egl_device = "auto";  // auto | device | surfaceless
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

  // Renders the world seen from the colour optical frame at wMc (pose of the camera in the world).
  void Render(const Eigen::Isometry3d& wMc, RenderOutput* out);

  const RendererOptions& options() const { return options_; }
  // GL_RENDERER / GL_VERSION strings and which EGL path was taken.
  std::string Description() const;
  // Number of triangles uploaded.
  size_t triangle_count() const;

 private:
  struct Impl;
  RendererOptions options_;
  std::unique_ptr<Impl> impl_;
};

// The procedural bark texture (RGBA8, size x size, tileable), as uploaded to GL.
std::vector<uint8_t> MakeBarkTexture(int size, uint32_t seed);

// The OpenGL projection matrix of the pixel convention above (optical frame -> clip space).
Eigen::Matrix4d ProjectionMatrix(const CameraIntrinsics& camera, double near_clip, double far_clip);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_RENDERER_H_
