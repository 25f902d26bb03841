// Poses between Eigen (the stack's type) and ViSP (its servo and calibration): aMb either way,
// element by element. ROS-free.
#ifndef PRUNING_VISP_SERVO_VISP_EIGEN_H_
#define PRUNING_VISP_SERVO_VISP_EIGEN_H_

#include <visp3/core/vpHomogeneousMatrix.h>
#include <Eigen/Geometry>

namespace pruning_visp_servo {

inline vpHomogeneousMatrix ToVisp(const Eigen::Isometry3d& aMb) {
  vpHomogeneousMatrix m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) m[i][j] = aMb.linear()(i, j);
    m[i][3] = aMb.translation()[i];
  }
  return m;
}

inline Eigen::Isometry3d FromVisp(const vpHomogeneousMatrix& m) {
  Eigen::Isometry3d aMb = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) aMb.linear()(i, j) = m[i][j];
    aMb.translation()[i] = m[i][3];
  }
  return aMb;
}

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_VISP_EIGEN_H_
