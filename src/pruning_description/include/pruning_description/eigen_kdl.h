// Eigen <-> KDL frame conversions, element by element (no rounding: a round trip gives the same
// bits). tf2_kdl and tf2_eigen convert through geometry_msgs and a quaternion, which is not
// exact, so every C++ user of the stack converts here.
#ifndef PRUNING_DESCRIPTION_EIGEN_KDL_H_
#define PRUNING_DESCRIPTION_EIGEN_KDL_H_

#include <Eigen/Geometry>
#include <kdl/frames.hpp>

namespace pruning_description {

Eigen::Isometry3d ToEigen(const KDL::Frame& frame);
KDL::Frame ToKdl(const Eigen::Isometry3d& pose);

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_EIGEN_KDL_H_
