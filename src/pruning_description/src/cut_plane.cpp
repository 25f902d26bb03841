#include "pruning_description/cut_plane.h"

#include <algorithm>
#include <cmath>

namespace pruning_description {
namespace {

// The orthonormal frame of a unit vector a and a second vector b not along it (Gram-Schmidt),
// as the columns (a, b', a x b').
Eigen::Matrix3d Frame(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  Eigen::Vector3d second = b - b.dot(a) * a;
  second = second.norm() > 1e-9 ? second.normalized() : a.unitOrthogonal();
  Eigen::Matrix3d frame;
  frame << a, second, a.cross(second);
  return frame;
}

}  // namespace

Eigen::Vector3d CutPlaneNormal(const Eigen::Vector3d& axis, const Eigen::Vector3d& up,
                               double cut_angle) {
  const Eigen::Vector3d a = axis.normalized();
  if (cut_angle == 0.0) return a;
  // The horizontal line across the branch; the tilt turns the normal toward up about it.
  Eigen::Vector3d across = up.cross(a);
  if (across.norm() < 1e-6) across = up.cross(Eigen::Vector3d::UnitX());
  if (across.norm() < 1e-6) across = Eigen::Vector3d::UnitY();
  across.normalize();
  // Rotating a about `across` by -cut_angle lifts it toward up (a x up = -across).
  const Eigen::Vector3d tilted = Eigen::AngleAxisd(-cut_angle, across) * a;
  return tilted.normalized();
}

double PlaneAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d na = a.normalized(), nb = b.normalized();
  // atan2 of |a x b| and |a . b|: accurate near 0 where acos is not.
  return std::atan2(na.cross(nb).norm(), std::abs(na.dot(nb)));
}

Eigen::Matrix3d BladeAlignment(const Eigen::Vector3d& blade_normal,
                               const Eigen::Vector3d& cut_normal,
                               const Eigen::Vector3d& view_axis) {
  const Eigen::Vector3d n = blade_normal.normalized(), v = view_axis.normalized();
  // The blade normal and the view keep their angle (c = cos) under any rotation: the new view
  // lies on the cone of that angle about the cut normal d, nearest the old view.
  const double c = std::clamp(n.dot(v), -1.0, 1.0);
  const Eigen::Matrix3d from = Frame(n, v);
  Eigen::Matrix3d best = Eigen::Matrix3d::Identity();
  double best_view = -2.0, best_angle = 0.0;
  for (const double sign : {1.0, -1.0}) {
    const Eigen::Vector3d d = sign * cut_normal.normalized();
    Eigen::Vector3d across = v - v.dot(d) * d;
    if (across.norm() < 1e-9) across = d.unitOrthogonal();  // the view along d: any side
    const Eigen::Vector3d new_view = c * d + std::sqrt(1.0 - c * c) * across.normalized();
    const Eigen::Matrix3d rotation = Frame(d, new_view) * from.transpose();
    const double view = v.dot(new_view), angle = Eigen::AngleAxisd(rotation).angle();
    if (view > best_view + 1e-6 || (std::abs(view - best_view) <= 1e-6 && angle < best_angle)) {
      best = rotation;
      best_view = view;
      best_angle = angle;
    }
  }
  return best;
}

}  // namespace pruning_description
