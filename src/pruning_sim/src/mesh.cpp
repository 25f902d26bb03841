#include "pruning_sim/mesh.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace pruning_sim {
namespace {

Vertex MakeVertex(const Eigen::Vector3d& p, const Eigen::Vector3d& n, double u, double v,
                  const Appearance& a, const SwayMode& s1, const SwayMode& s2) {
  Vertex vx;
  for (int i = 0; i < 3; ++i) {
    vx.position[i] = static_cast<float>(p[i]);
    vx.normal[i] = static_cast<float>(n[i]);
    vx.color[i] = a.color[i];
    vx.sway1[i] = s1.direction[i];
    vx.sway2[i] = s2.direction[i];
  }
  vx.sway1[3] = s1.phase;
  vx.sway2[3] = s2.phase;
  vx.uv[0] = static_cast<float>(u);
  vx.uv[1] = static_cast<float>(v);
  vx.tex_mix = a.tex_mix;
  return vx;
}

// A unit vector perpendicular to `axis`, continuous along a smoothly bending polyline.
Eigen::Vector3d Perpendicular(const Eigen::Vector3d& axis, const Eigen::Vector3d& previous) {
  Eigen::Vector3d p = previous - previous.dot(axis) * axis;
  if (p.norm() < 1e-6) {
    p = std::abs(axis.z()) < 0.9 ? axis.cross(Eigen::Vector3d::UnitZ())
                                 : axis.cross(Eigen::Vector3d::UnitX());
  }
  return p.normalized();
}

}  // namespace

void AppendTube(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& radii,
                const std::vector<std::pair<SwayMode, SwayMode>>& sway, int sides,
                const Appearance& appearance, Mesh* mesh) {
  const size_t n = points.size();
  if (n < 2 || radii.size() != n || sway.size() != n || sides < 3) {
    throw std::invalid_argument("AppendTube: need >= 2 points, one radius and sway per point");
  }
  const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
  Eigen::Vector3d side_ref = Eigen::Vector3d::Zero();
  double length = 0.0;
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d axis = (i + 1 < n ? points[i + 1] - points[i] : points[i] - points[i - 1]);
    if (i > 0 && i + 1 < n) axis = points[i + 1] - points[i - 1];
    axis.normalize();
    if (i > 0) length += (points[i] - points[i - 1]).norm();
    side_ref = Perpendicular(axis, side_ref);
    const Eigen::Vector3d other = axis.cross(side_ref);
    // Circumference in texture units so texels stay roughly square on thin and thick branches.
    const double circumference = 2.0 * M_PI * radii[i] * appearance.uv_scale;
    const double u_scale = std::max(1.0, std::round(circumference));
    for (int s = 0; s <= sides; ++s) {
      const double a = 2.0 * M_PI * s / sides;
      const Eigen::Vector3d normal = std::cos(a) * side_ref + std::sin(a) * other;
      mesh->vertices.push_back(MakeVertex(points[i] + radii[i] * normal, normal,
                                          u_scale * s / sides, length * appearance.uv_scale,
                                          appearance, sway[i].first, sway[i].second));
    }
  }
  const uint32_t ring = static_cast<uint32_t>(sides + 1);
  for (uint32_t i = 0; i + 1 < n; ++i) {
    for (uint32_t s = 0; s < static_cast<uint32_t>(sides); ++s) {
      const uint32_t a = base + i * ring + s, b = a + 1, c = a + ring, d = c + 1;
      mesh->indices.insert(mesh->indices.end(), {a, b, d, a, d, c});
    }
  }
  // Tip cap: a fan around the last point.
  const Eigen::Vector3d tip_axis = (points[n - 1] - points[n - 2]).normalized();
  const uint32_t centre = static_cast<uint32_t>(mesh->vertices.size());
  mesh->vertices.push_back(MakeVertex(points[n - 1], tip_axis, 0.0, length * appearance.uv_scale,
                                      appearance, sway[n - 1].first, sway[n - 1].second));
  const uint32_t last = base + static_cast<uint32_t>(n - 1) * ring;
  for (uint32_t s = 0; s < static_cast<uint32_t>(sides); ++s) {
    mesh->indices.insert(mesh->indices.end(), {last + s, last + s + 1, centre});
  }
}

void AppendGround(double cx, double cy, double z, double size, const Appearance& appearance,
                  Mesh* mesh) {
  AppendSquare(Eigen::Vector3d(cx, cy, z), Eigen::Vector3d::UnitZ(), size, appearance, mesh);
}

void AppendSquare(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double size,
                  const Appearance& appearance, Mesh* mesh) {
  const SwayMode none;
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d e1 = Perpendicular(n, Eigen::Vector3d::UnitX());
  const Eigen::Vector3d e2 = n.cross(e1);
  const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
  const double h = 0.5 * size;
  const double corners[4][2] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  for (const auto& c : corners) {
    const Eigen::Vector3d p = centre + c[0] * e1 + c[1] * e2;
    mesh->vertices.push_back(MakeVertex(p, n, (c[0] + h) * appearance.uv_scale,
                                        (c[1] + h) * appearance.uv_scale, appearance, none, none));
  }
  mesh->indices.insert(mesh->indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

void AppendChessboard(int inner_columns, int inner_rows, double square, Mesh* mesh) {
  if (inner_columns < 1 || inner_rows < 1 || !(square > 0)) {
    throw std::invalid_argument("AppendChessboard: need >= 1 inner corner each way and square > 0");
  }
  Appearance white, black;
  white.tex_mix = black.tex_mix = 0.0f;
  black.color = Eigen::Vector3f::Constant(0.03f);
  const Eigen::Vector3d facing(0.0, 0.0, -1.0);
  const int columns = inner_columns + 1, rows = inner_rows + 1;
  const Eigen::Vector3d centre(0.5 * (inner_columns - 1) * square, 0.5 * (inner_rows - 1) * square,
                               0.002);
  AppendSquare(centre, facing, (std::max(columns, rows) + 2) * square, white, mesh);
  for (int i = 0; i < columns; ++i) {
    for (int j = 0; j < rows; ++j) {
      if ((i + j) % 2) continue;
      AppendSquare(Eigen::Vector3d((i - 0.5) * square, (j - 0.5) * square, 0.0), facing, square,
                   black, mesh);
    }
  }
}

void AppendDisk(const Eigen::Vector3d& centre, const Eigen::Vector3d& normal, double radius,
                int segments, const Appearance& appearance, Mesh* mesh) {
  if (segments < 3 || !(radius > 0))
    throw std::invalid_argument("AppendDisk: need >= 3 segments, radius > 0");
  const SwayMode none;
  const Eigen::Vector3d n = normal.normalized();
  const Eigen::Vector3d e1 = Perpendicular(n, Eigen::Vector3d::UnitX());
  const Eigen::Vector3d e2 = n.cross(e1);
  const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
  mesh->vertices.push_back(MakeVertex(centre, n, 0, 0, appearance, none, none));
  for (int s = 0; s < segments; ++s) {
    const double a = 2.0 * M_PI * s / segments;
    mesh->vertices.push_back(MakeVertex(centre + radius * (std::cos(a) * e1 + std::sin(a) * e2), n,
                                        0, 0, appearance, none, none));
  }
  for (int s = 0; s < segments; ++s) {
    mesh->indices.insert(mesh->indices.end(),
                         {base, base + 1 + static_cast<uint32_t>(s),
                          base + 1 + static_cast<uint32_t>((s + 1) % segments)});
  }
}

Eigen::Vector3d SwayOffset(const SwayMode& own, const SwayMode& parent, double amplitude,
                           double frequency, double time) {
  const double w = 2.0 * M_PI * frequency * time;
  return amplitude * (own.direction.cast<double>() * std::sin(w + own.phase) +
                      parent.direction.cast<double>() * std::sin(w + parent.phase));
}

}  // namespace pruning_sim
