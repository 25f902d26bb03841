// The cut plane and the shear's blade plane (docs/controller.md, "Cut orientation"): shared by
// the servo, which turns the blade onto the cut plane, and the simulator, which checks that
// approach's arm before a trial chooses it. ROS-free.
//
// Planes are given by their unit normals and are unoriented: n and -n are the same plane, and
// the angle between two planes is in [0, pi/2].
#ifndef PRUNING_DESCRIPTION_CUT_PLANE_H_
#define PRUNING_DESCRIPTION_CUT_PLANE_H_

#include <Eigen/Geometry>

namespace pruning_description {

// The desired cut plane's normal for a branch along `axis` (unit): the axis itself for a cut
// perpendicular to the branch (cut_angle 0), else the axis tilted by cut_angle [rad] toward
// `up` (unit), about the horizontal line across the branch, so that the cut face looks up by
// cut_angle (water runs off it). For a branch along `up` the tilt is about a fixed line
// (up x unit x, or unit y): there is no "up" side.
Eigen::Vector3d CutPlaneNormal(const Eigen::Vector3d& axis, const Eigen::Vector3d& up,
                               double cut_angle);

// The angle between the planes of normals a and b [rad], in [0, pi/2].
double PlaneAngle(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

// The rotation R (in the frame of the vectors) that turns the blade plane onto the cut plane,
// R * blade_normal = +-cut_normal, and among those (free about the cut normal, and its sign)
// the one that turns the view direction view_axis (the camera's optical axis) least: the
// camera must go on seeing its target, and every degree the view turns by is an orbit of the
// camera around the target (a step of 2 Z sin(angle / 2)), while a roll about the optical
// axis costs no motion. Ties (within 1e-6) go to the smaller rotation.
Eigen::Matrix3d BladeAlignment(const Eigen::Vector3d& blade_normal,
                               const Eigen::Vector3d& cut_normal, const Eigen::Vector3d& view_axis);

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_CUT_PLANE_H_
