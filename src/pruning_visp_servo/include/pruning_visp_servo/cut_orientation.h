// The servo's cut orientation (docs/controller.md, "Cut orientation"): the branch axis
// estimated from the depth image around the tracked point and its filter; the cut plane and the
// blade's alignment with it are pruning_description/cut_plane.h (the simulator checks the same
// approach). ROS-free.
#ifndef PRUNING_VISP_SERVO_CUT_ORIENTATION_H_
#define PRUNING_VISP_SERVO_CUT_ORIENTATION_H_

#include <deque>
#include <string>

#include <Eigen/Geometry>

#include "pruning_description/camera_intrinsics.h"
#include "pruning_description/cut_plane.h"
#include "pruning_visp_servo/robust_depth.h"

namespace pruning_visp_servo {

using pruning_description::BladeAlignment;
using pruning_description::CutPlaneNormal;
using pruning_description::PlaneAngle;

struct BranchAxisParams {
  // Depth pixels whose 3D point lies within this of the target's belong to its branch: less
  // than the distance to the leader. The cut is stub_length = 5 cm from the leader's surface
  // along the lateral, but a steep lateral leaves the leader obliquely and its crotch comes
  // nearer: 3.5 cm took it in on the development seeds (a 10-18 deg error), 2.5 cm did not [m].
  double neighbourhood_radius = 0.025;
  // Nearer than this (camera z) a pixel may be the shear itself, which ends at pruner_tcp
  // (stop_depth ahead of the camera): never used [m].
  double self_view_depth = 0.205;
  int max_samples_per_side = 41;  // the window around the pixel is sampled on at most this grid
  // The branch is the surface connected to the target's within the ball: neighbouring samples
  // whose depths differ by at most this (plus twice their spacing) [m].
  double depth_continuity = 0.004;
  int min_points = 30;  // fewer branch points: no estimate
  // The points' spread along the axis over their spread across it: a patch of a cylinder
  // surface cut out by the ball is elongated (~2 for the thickest laterals); a wall or a blob
  // is not.
  double min_elongation = 1.5;
};

// The servo's cut orientation (visp_servo.yaml orientation/).
struct CutOrientationParams {
  bool enabled = false;  // orientation/enabled: ibvs turns the blade onto the cut
  std::string blade_frame = "shear_blade";  // orientation/blade_frame: URDF link whose z is the
                                            // blade plane's normal (below the camera frame)
  double cut_angle = 0.0;                   // orientation/cut_angle: 0 = perpendicular [rad]
  double estimate_min_depth = 0.24;         // orientation/estimate_min_depth: the axis is estimated
  double estimate_max_depth = 0.6;          // orientation/estimate_max_depth: in this target depth
                                    // range [m] (nearer: the shear enters the neighbourhood)
  int axis_samples = 10;      // orientation/axis_samples: the axis of the last estimates
  int min_axis_samples = 3;   // orientation/min_axis_samples: before the law turns
  double tolerance = 0.0087;  // orientation/tolerance: REACHED waits for the blade
                              // within this of the cut plane (or reach_settle_cycles) [rad]
  BranchAxisParams axis;      // orientation/neighbourhood_radius, ...
};

struct BranchAxisEstimate {
  bool valid = false;
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();  // unit, camera frame (sign arbitrary)
  int points = 0;                                  // branch points used
  double elongation = 0.0;
  std::string reason;  // why not valid
};

// The branch axis at the target seen at pixel (u, v) with robust depth z [m]: the principal
// direction of the branch's surface points (the pixels back-projected, within
// neighbourhood_radius of the target's point and beyond self_view_depth, connected to the
// target's surface by depth steps within depth_continuity), refitted without the points
// farther from that line than three times their median distance.
BranchAxisEstimate EstimateBranchAxis(const DepthImage& image,
                                      const pruning_description::CameraIntrinsics& intrinsics,
                                      double u, double v, double z, const BranchAxisParams& params);

// The branch axis over the last `samples` estimates (base frame): the principal direction of
// their sum of outer products, so that their arbitrary signs do not cancel. Computed once per
// estimate added (the servo reads it twice a cycle).
class BranchAxisFilter {
 public:
  explicit BranchAxisFilter(int samples = 10) : samples_(samples) {}
  void Reset() {
    axes_.clear();
    axis_.setZero();
  }
  void Add(const Eigen::Vector3d& axis);
  int size() const { return static_cast<int>(axes_.size()); }
  const Eigen::Vector3d& axis() const { return axis_; }  // unit; zero when empty

 private:
  int samples_;
  std::deque<Eigen::Vector3d> axes_;
  Eigen::Vector3d axis_ = Eigen::Vector3d::Zero();
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_CUT_ORIENTATION_H_
