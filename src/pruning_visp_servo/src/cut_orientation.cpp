#include "pruning_visp_servo/cut_orientation.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Eigenvalues>

namespace pruning_visp_servo {
namespace {

// Principal axes of points: eigenvalues ascending, eigenvectors as columns.
Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> PrincipalAxes(
    const std::vector<Eigen::Vector3d>& points, Eigen::Vector3d* centroid) {
  *centroid = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) *centroid += p;
  *centroid /= static_cast<double>(points.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) scatter += (p - *centroid) * (p - *centroid).transpose();
  return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter / points.size());
}

double LineDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& centroid,
                    const Eigen::Vector3d& axis) {
  const Eigen::Vector3d d = p - centroid;
  return (d - d.dot(axis) * axis).norm();
}

}  // namespace

BranchAxisEstimate EstimateBranchAxis(const DepthImage& image,
                                      const pruning_description::CameraIntrinsics& k, double u,
                                      double v, double z, const BranchAxisParams& params) {
  BranchAxisEstimate out;
  if (!(z > 0.0) || !k.Valid() || image.width <= 0 || image.height <= 0) {
    out.reason = "no depth at the target";
    return out;
  }
  const Eigen::Vector3d target((u - k.cx) / k.fx * z, (v - k.cy) / k.fy * z, z);
  const double radius = params.neighbourhood_radius;
  // The window that holds the ball's projection (its nearest part is at z - radius).
  const int half = static_cast<int>(std::ceil(radius * k.fx / std::max(1e-3, z - radius)));
  const int stride = std::max(1, (2 * half + 1) / std::max(1, params.max_samples_per_side));
  // The window sampled on a grid; a sample is a candidate when its point is valid, beyond the
  // shear's reach and within the ball.
  const int row0 = static_cast<int>(std::floor(v)), col0 = static_cast<int>(std::floor(u));
  const int cells = 2 * (half / stride) + 1, centre = half / stride;
  std::vector<Eigen::Vector3d> grid(static_cast<size_t>(cells) * cells);
  std::vector<char> candidate(grid.size(), 0);
  for (int i = 0; i < cells; ++i) {
    for (int j = 0; j < cells; ++j) {
      const int row = row0 + (i - centre) * stride, col = col0 + (j - centre) * stride;
      if (row < 0 || col < 0 || row >= image.height || col >= image.width) continue;
      const double depth = image.At(row, col);
      if (!(depth > params.self_view_depth) || !std::isfinite(depth)) continue;
      const Eigen::Vector3d p((col + 0.5 - k.cx) / k.fx * depth, (row + 0.5 - k.cy) / k.fy * depth,
                              depth);
      const size_t index = static_cast<size_t>(i) * cells + j;
      grid[index] = p;
      candidate[index] = (p - target).norm() <= radius;
    }
  }
  // The branch is the part connected to the target's own surface: grown from the sample at the
  // target over neighbours whose depth steps by at most depth_continuity plus twice their
  // spacing (a surface seen at a grazing angle). Another branch, or the leader beside a steep
  // lateral, comes within the ball but is not connected to it inside it.
  const double spacing = stride * z / k.fx;
  const double max_step = params.depth_continuity + 2.0 * spacing;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> queue;
  auto seed_cell = [&]() {
    for (int ring = 0; ring <= 2; ++ring) {
      for (int di = -ring; di <= ring; ++di) {
        for (int dj = -ring; dj <= ring; ++dj) {
          const int i = centre + di, j = centre + dj;
          if (i >= 0 && j >= 0 && i < cells && j < cells && candidate[i * cells + j]) {
            return i * cells + j;
          }
        }
      }
    }
    return -1;
  };
  const int first = seed_cell();
  if (first >= 0) {
    candidate[first] = 2;  // 2: taken
    queue.push_back(first);
  }
  for (size_t head = 0; head < queue.size(); ++head) {
    const int cell = queue[head];
    points.push_back(grid[cell]);
    const int i = cell / cells, j = cell % cells;
    const int neighbours[4][2] = {{i - 1, j}, {i + 1, j}, {i, j - 1}, {i, j + 1}};
    for (const auto& n : neighbours) {
      if (n[0] < 0 || n[1] < 0 || n[0] >= cells || n[1] >= cells) continue;
      const int next = n[0] * cells + n[1];
      if (candidate[next] != 1 || std::abs(grid[next].z() - grid[cell].z()) > max_step) continue;
      candidate[next] = 2;
      queue.push_back(next);
    }
  }
  if (static_cast<int>(points.size()) < params.min_points) {
    out.points = static_cast<int>(points.size());
    out.reason = "too few branch points around the target";
    return out;
  }
  // Refitted without what lies far off the line (a twig, a wire crossing the ball): points
  // farther than three times the median distance dropped, a few times over.
  constexpr int kRefits = 3;
  std::vector<Eigen::Vector3d> inliers = points;
  Eigen::Vector3d centroid;
  auto axes = PrincipalAxes(inliers, &centroid);
  for (int refit = 0; refit < kRefits; ++refit) {
    const Eigen::Vector3d axis = axes.eigenvectors().col(2);
    std::vector<double> distances;
    for (const Eigen::Vector3d& p : inliers) distances.push_back(LineDistance(p, centroid, axis));
    std::vector<double> sorted = distances;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    const double keep = 3.0 * sorted[sorted.size() / 2];
    std::vector<Eigen::Vector3d> kept;
    for (size_t i = 0; i < inliers.size(); ++i) {
      if (distances[i] <= keep) kept.push_back(inliers[i]);
    }
    if (kept.size() == inliers.size() || static_cast<int>(kept.size()) < params.min_points) {
      inliers.swap(kept);
      break;
    }
    inliers.swap(kept);
    axes = PrincipalAxes(inliers, &centroid);
  }
  out.points = static_cast<int>(inliers.size());
  if (out.points < params.min_points) {
    out.reason = "too few branch points around the target";
    return out;
  }
  // (axes are those of the inliers: refitted after each drop, unchanged when nothing dropped.)
  const double along = std::sqrt(std::max(0.0, axes.eigenvalues()[2]));
  const double across = std::sqrt(std::max(0.0, axes.eigenvalues()[1]));
  out.elongation = across > 0.0 ? along / across : INFINITY;
  if (!(out.elongation >= params.min_elongation)) {
    out.reason = "the points around the target are not a branch (not elongated)";
    return out;
  }
  out.axis = axes.eigenvectors().col(2).normalized();
  out.valid = true;
  return out;
}

void BranchAxisFilter::Add(const Eigen::Vector3d& axis) {
  axes_.push_back(axis.normalized());
  while (static_cast<int>(axes_.size()) > samples_) axes_.pop_front();
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& a : axes_) sum += a * a.transpose();
  axis_ = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(sum).eigenvectors().col(2).normalized();
}

}  // namespace pruning_visp_servo
