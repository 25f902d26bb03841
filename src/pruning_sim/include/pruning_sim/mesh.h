// Triangle meshes for the renderer: interleaved vertices with bark UVs and wind-sway modes.
#ifndef PRUNING_SIM_MESH_H_
#define PRUNING_SIM_MESH_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace pruning_sim {

// One wind-sway mode: the point moves by amplitude * sin(2 pi f t + phase) * direction, where
// direction already carries the point's weight (0 at a branch base, growing to the tip).
struct SwayMode {
  Eigen::Vector3f direction = Eigen::Vector3f::Zero();
  float phase = 0.0f;  // [rad]
};

// Interleaved vertex, laid out exactly as the renderer's vertex buffer (20 floats).
struct Vertex {
  float position[3];
  float normal[3];
  float uv[2];     // bark texture coordinates (1 unit = one texture tile)
  float color[3];  // albedo (multiplied with the bark texture by tex_mix)
  float tex_mix;   // 0: plain colour, 1: colour * bark texture
  float sway1[4];  // own sway mode: direction xyz, phase
  float sway2[4];  // parent's sway mode at the attachment point: direction xyz, phase
};
static_assert(sizeof(Vertex) == 20 * sizeof(float), "Vertex must be tightly packed");

// An indexed triangle list.
struct Mesh {
  std::vector<Vertex> vertices;
  std::vector<uint32_t> indices;
  bool casts_shadows = true;  // false: not in the sun's shadow pass (the ground: nothing below it)
  // Every triangle is wound counter-clockwise seen from outside a closed surface (AppendTube's
  // tubes): the renderer may skip the faces turned away from the camera.
  bool closed = false;
};

// What a bark-textured surface averages to when its texture is finer than a pixel: 1.6 times
// the mean colour of MakeBarkTexture (renderer.h; a test holds the two together). Far geometry
// (the clutter's background rows) takes it as a plain colour and skips the texture.
constexpr float kDistantBarkFactor[3] = {0.80f, 0.72f, 0.62f};

// Appearance shared by all vertices of one primitive.
struct Appearance {
  Eigen::Vector3f color = Eigen::Vector3f::Ones();
  float tex_mix = 1.0f;
  float uv_scale = 1.0f / 0.08f;  // texture tiles per metre
};

// Tapered tube along a polyline (one ring per point), `sides` facets, closed tip cap.
// sway[i] pairs the two sway modes of ring i. Texture u runs around, v along (metres * scale).
void AppendTube(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& radii,
                const std::vector<std::pair<SwayMode, SwayMode>>& sway, int sides,
                const Appearance& appearance, Mesh* mesh);

// Horizontal square at height z, centred at (cx, cy), side `size`, normal +z.
void AppendGround(double cx, double cy, double z, double size, const Appearance& appearance,
                  Mesh* mesh);

// A camera-facing marker: a square of side `size` centred at `centre`, normal `normal`.
void AppendSquare(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double size,
                  const Appearance& appearance, Mesh* mesh);

// A flat disk (triangle fan, `segments` sides) of radius `radius` centred at `centre`.
void AppendDisk(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double radius,
                int segments, const Appearance& appearance, Mesh* mesh);

// A chessboard of (inner_columns + 1) x (inner_rows + 1) squares of side `square`, in its own
// frame: origin at the first inner corner, x along a row of corners, y along a column, z into
// the board; the black squares in z = 0 facing -z, the white backing 2 mm behind them.
void AppendChessboard(int inner_columns, int inner_rows, double square, Mesh* mesh);

// Sway displacement of a point (the CPU twin of the vertex shader).
Eigen::Vector3d SwayOffset(const SwayMode& own, const SwayMode& parent, double amplitude,
                           double frequency, double time);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_MESH_H_
