// The two control laws of SPEC 5: the paper's proportional law and ViSP's IBVS. ROS-free.
//
// Camera frame = camera_color_optical_frame: x right, y down, z forward (optical axis).
// Pixel error (SPEC 5): e = (x_c - x_t, y_c - y_t) = (cx - u, cy - v), image centre minus the
// tracked point. A target right of the centre (u > cx) gives e_u < 0 and must move the camera
// right (+x); a target below the centre (v > cy) gives e_v < 0 and must move it down (+y).
#ifndef PRUNING_VISP_SERVO_CONTROL_LAW_H_
#define PRUNING_VISP_SERVO_CONTROL_LAW_H_

#include <memory>
#include <string>

#include <Eigen/Geometry>

#include "pruning_visp_servo/arm_model.h"

namespace pruning_visp_servo {

enum class ControlLawType { kPaper, kIbvs };
std::string ToString(ControlLawType law);
// "paper" | "ibvs"; false for anything else.
bool ParseControlLaw(const std::string& name, ControlLawType* law);

// Pinhole intrinsics of the colour camera (from camera_info; no distortion used).
struct CameraIntrinsics {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // [px]
  int width = 0, height = 0;                      // [px]
  bool Valid() const { return fx > 0.0 && fy > 0.0 && width > 0 && height > 0; }
};

// The camera motion one law asks for the coming control period.
struct CameraStep {
  Eigen::Isometry3d cMcnext = Eigen::Isometry3d::Identity();  // next camera pose in current
  Vector6d twist = Vector6d::Zero();  // [vx vy vz wx wy wz], camera frame [m/s, rad/s]
};

// Parameters of the paper's law (SPEC 5.1).
struct PaperLawParams {
  double gain_lateral = 4e-5;     // K_x: optical-x step per pixel of e_u [m/px]
  double gain_vertical = 4e-5;    // K_z (paper's name): optical-y step per pixel of e_v [m/px]
  double forward_step = 0.002;    // constant optical-z step per cycle while approaching [m]
  double max_lateral_step = 0.01; // clamp of each of the x / y steps per cycle [m]
  // true: the last forward step is shortened so that it ends at the stop depth. false: the
  // paper's stop ("motion ceases" once the depth is within stop_depth): full steps until the
  // depth check, so the camera passes the stop depth by up to one forward step.
  bool land_on_stop_depth = true;
};

// The paper's law: x / y steps proportional to the pixel error, constant z step, orientation
// held (the rotation of the step is the identity).
class PaperLaw {
 public:
  explicit PaperLaw(const PaperLawParams& params) : params_(params) {}
  // error_u, error_v: image centre minus target [px]; forward_step: the z step for this cycle
  // (0 while aligning, at most params.forward_step; the caller shortens it to the stop
  // when params.land_on_stop_depth); dt [s].
  CameraStep Compute(double error_u, double error_v, double forward_step, double dt) const;
  const PaperLawParams& params() const { return params_; }

 private:
  PaperLawParams params_;
};

enum class InteractionMatrixType { kCurrent, kDesired, kMean };
bool ParseInteractionMatrixType(const std::string& name, InteractionMatrixType* type);

// Parameters of the IBVS law (vpServo EYEINHAND_CAMERA, point + log-depth features).
struct IbvsParams {
  double gain_at_zero = 3.0;          // adaptive gain lambda(0) [1/s]
  double gain_at_infinity = 1.0;      // adaptive gain lambda(inf) [1/s]
  double gain_slope_at_zero = 30.0;   // d lambda / d |e| at 0
  double max_linear_velocity = 0.1;   // saturation of each of vx, vy, vz [m/s]
  double max_align_velocity = 0.05;   // ... of vx, vy while aligning [m/s] (image speed for
                                      // the tracker: 0.05 m/s at 0.5 m ~ 2 px per frame)
  double max_angular_velocity = 0.3;  // saturation of each of wx, wy, wz [rad/s]
  bool translation_only = true;       // camera DoF mask (1,1,1,0,0,0): orientation held
  InteractionMatrixType interaction = InteractionMatrixType::kCurrent;
};

// ViSP IBVS: s = (x, y, log(Z/Z*)) from the tracked pixel and the measured depth, s* = (0,0,0);
// v = -lambda(|e|) L+ e (vpServo), saturated, integrated over the control period.
class IbvsLaw {
 public:
  IbvsLaw(const IbvsParams& params, const CameraIntrinsics& intrinsics, double desired_depth);
  ~IbvsLaw();
  IbvsLaw(const IbvsLaw&) = delete;
  IbvsLaw& operator=(const IbvsLaw&) = delete;

  // u, v: tracked pixel; depth: measured Z at it [m] (> 0); dt [s]. When advance is false
  // vz is zeroed (aligning). vz is limited so that the target does not come closer than Z*.
  CameraStep Compute(double u, double v, double depth, bool advance, double dt);
  // Moves the goal Z* (e.g. by the branch radius compensation); desired_depth > 0 [m].
  void SetDesiredDepth(double desired_depth);
  // The last vpServo error vector (x, y, log(Z/Z*)).
  Eigen::Vector3d last_error() const { return last_error_; }

 private:
  struct Task;  // vpServo and its features (addFeature keeps pointers: they live together)
  std::unique_ptr<Task> task_;
  IbvsParams params_;
  CameraIntrinsics intrinsics_;
  double desired_depth_;
  Eigen::Vector3d last_error_ = Eigen::Vector3d::Zero();
};

// Pose increment exp(twist * dt) (se(3) exponential, twist in the current frame).
Eigen::Isometry3d IntegrateTwist(const Vector6d& twist, double dt);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_CONTROL_LAW_H_
