// Test helpers: the D435 colour intrinsics at 640x480, and the aligned 16UC1 depth image (in
// metres, millimetre steps) of a cylinder.
#ifndef PRUNING_VISP_SERVO_TEST_CYLINDER_DEPTH_H_
#define PRUNING_VISP_SERVO_TEST_CYLINDER_DEPTH_H_

#include <algorithm>
#include <cmath>

#include <Eigen/Core>

#include "pruning_visp_servo/control_law.h"
#include "pruning_visp_servo/robust_depth.h"

namespace pruning_visp_servo {

// The simulated D435 at 640x480 (pruning_description/config/d435_640x480.yaml).
inline CameraIntrinsics D435() {
  CameraIntrinsics k;
  k.fx = k.fy = 615.0;
  k.cx = 320.0;
  k.cy = 240.0;
  k.width = 640;
  k.height = 480;
  return k;
}

// Ray-casts a cylinder (axis through cP0 along cAxis, both in the camera frame) of the given
// radius; pixels missing it read background (0 = no data). Depth quantised to 1 mm (16UC1).
inline void RenderCylinder(const CameraIntrinsics& k, const Eigen::Vector3d& cP0,
                           const Eigen::Vector3d& cAxis, double radius, float background,
                           DepthImage* image) {
  const Eigen::Vector3d a = cAxis.normalized();
  const Eigen::Vector3d p = cP0 - cP0.dot(a) * a;  // axis point, part normal to the axis
  image->width = k.width;
  image->height = k.height;
  image->depth_m.assign(static_cast<size_t>(k.width) * k.height, background);
  for (int row = 0; row < k.height; ++row) {
    for (int col = 0; col < k.width; ++col) {
      const Eigen::Vector3d ray((col + 0.5 - k.cx) / k.fx, (row + 0.5 - k.cy) / k.fy, 1.0);
      const Eigen::Vector3d d = ray - ray.dot(a) * a;
      // |t d - p|^2 = r^2 for the ray point t * ray (t = its depth Z).
      const double qa = d.squaredNorm(), qb = -2.0 * d.dot(p);
      const double qc = p.squaredNorm() - radius * radius;
      const double discriminant = qb * qb - 4.0 * qa * qc;
      if (qa <= 0.0 || discriminant < 0.0) continue;
      const double t = (-qb - std::sqrt(discriminant)) / (2.0 * qa);
      if (t <= 0.0) continue;
      image->depth_m[static_cast<size_t>(row) * k.width + col] =
          static_cast<float>(std::round(t * 1000.0) / 1000.0);
    }
  }
}

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_TEST_CYLINDER_DEPTH_H_
