// The control-law interface of the servo and its two laws, the paper's proportional law and
// ViSP's IBVS (docs/controller.md, "Control laws"). ROS-free.
//
// A law turns one cycle's observation (LawInput) into a camera step (LawOutput) and brings its
// own stop rule; the state machine and the controller know no law by name. New laws are made
// by name through the registry (control_law_registry.h).
//
// Camera frame = camera_color_optical_frame: x right, y down, z forward (optical axis).
// Pixel error (docs/interfaces.md, "Conventions"): e = (x_c - x_t, y_c - y_t) = (cx - u, cy - v),
// image centre minus the tracked point. A target right of the centre (u > cx) gives e_u < 0 and
// must move the camera right (+x); a target below the centre (v > cy) gives e_v < 0 and must move
// it down (+y).
#ifndef PRUNING_VISP_SERVO_CONTROL_LAW_H_
#define PRUNING_VISP_SERVO_CONTROL_LAW_H_

#include <memory>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "pruning_description/camera_intrinsics.h"
#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {

// Pinhole intrinsics of the colour camera (from camera_info; no distortion used).
using pruning_description::CameraIntrinsics;

// The camera motion one law asks for the coming control period.
struct CameraStep {
  Eigen::Isometry3d cMcnext = Eigen::Isometry3d::Identity();  // next camera pose in current
  Vector6d twist = Vector6d::Zero();  // [vx vy vz wx wy wz], camera frame [m/s, rad/s]
};

// What a law sees in a cycle that may move the arm (the target seen, inputs fresh).
struct LawInput {
  double u = 0.0, v = 0.0;              // tracked pixel [px]
  double error_u = 0.0, error_v = 0.0;  // image centre minus the tracked pixel [px]
  bool depth_valid = false;             // robust depth at the target this cycle ...
  double depth = 0.0;                   // ... [m], when valid
  double last_valid_depth = 0.0;        // the run's last valid depth [m], 0 = none yet
  double last_valid_depth_age = 0.0;    // [s] since it was measured
  double stop_depth = 0.0;              // where the run stops: stop_depth - branch radius [m]
  bool advance = false;                 // APPROACHING: may move forward; else centring
  double dt = 0.0;                      // control period [s]
  // With motion compensation (docs/controller.md, "Motion compensation") the pixel and depth
  // above are the target predicted to now, and this is its estimated velocity in the camera
  // frame [m/s], which the law adds to its step; zero: a still target (the plain law).
  Eigen::Vector3d target_velocity = Eigen::Vector3d::Zero();
  // With cut orientation (docs/controller.md, "Cut orientation"), once the branch axis is
  // estimated: the rotation c*Rc of the current camera in the one whose blade plane is the cut
  // plane. A law that controls the orientation turns toward it; nullopt: no goal yet.
  std::optional<Eigen::Matrix3d> desired_rotation;
};

// The law's answer for the cycle.
struct LawOutput {
  bool hold = false;  // true: no motion this cycle (hold_reason says why)
  std::string hold_reason;
  CameraStep step;               // the camera motion asked for, when not holding
  bool hold_orientation = true;  // the IK keeps the run's camera orientation
};

// When a run at the stop depth is REACHED (the state machine applies it).
struct StopRule {
  // false: at once (on depth alone); true: once the pixel error is within
  // reach_pixel_tolerance_px, or after reach_settle_cycles at the stop depth.
  bool wait_for_centring = false;
};

// A control law: made per run (with the run's camera intrinsics) by the registry.
class ControlLaw {
 public:
  virtual ~ControlLaw() = default;
  virtual std::string name() const = 0;
  virtual StopRule stop_rule() const = 0;
  virtual LawOutput Compute(const LawInput& input) = 0;
};

// Parameters of the paper's law (docs/controller.md, "Control laws").
struct PaperLawParams {
  double gain_lateral = 4e-5;      // K_x: optical-x step per pixel of e_u [m/px]
  double gain_vertical = 4e-5;     // K_z (paper's name): optical-y step per pixel of e_v [m/px]
  double forward_step = 0.002;     // constant optical-z step per cycle while approaching [m]
  double max_lateral_step = 0.01;  // clamp of each of the x / y steps per cycle [m]
  // true: the last forward step is shortened so that it ends at the stop depth. false: the
  // paper's stop ("motion ceases" once the depth is within stop_depth): full steps until the
  // depth check, so the camera passes the stop depth by up to one forward step.
  bool land_on_stop_depth = true;
};

// The paper's law: x / y steps proportional to the pixel error, constant z step, orientation
// held (the rotation of the step is the identity). Stops on depth alone.
class PaperLaw : public ControlLaw {
 public:
  static constexpr const char* kName = "paper";
  explicit PaperLaw(const PaperLawParams& params) : params_(params) {}
  std::string name() const override { return kName; }
  StopRule stop_rule() const override { return StopRule{false}; }
  // Advancing with a valid depth: the forward step, shortened to end at the stop depth when
  // params.land_on_stop_depth; else no forward step.
  LawOutput Compute(const LawInput& input) override;
  // The step itself. error_u, error_v: image centre minus target [px]; forward_step: the z
  // step for this cycle (clamped to [0, params.forward_step]); dt [s]; target_velocity: the
  // target's (camera frame) [m/s], whose travel over dt is added to the step.
  CameraStep StepFor(double error_u, double error_v, double forward_step, double dt,
                     const Eigen::Vector3d& target_velocity = Eigen::Vector3d::Zero()) const;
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
// v = -lambda(|e|) L+ e (vpServo), saturated, integrated over the control period. Waits for
// the centring at the stop depth. Approaching with a desired rotation it adds the feature
// theta-u of c*Rc (s* = 0) on all six camera DoF: the 2 1/2 D visual servo of Malis et al.
// (point, log-depth and theta-u), which keeps the point centred while the camera turns.
class IbvsLaw : public ControlLaw {
 public:
  static constexpr const char* kName = "ibvs";
  // depth_memory [s]: a cycle without a valid depth uses the run's last one this young, else
  // holds.
  IbvsLaw(const IbvsParams& params, const CameraIntrinsics& intrinsics, double desired_depth,
          double depth_memory = 0.0);
  ~IbvsLaw() override;
  IbvsLaw(const IbvsLaw&) = delete;
  IbvsLaw& operator=(const IbvsLaw&) = delete;

  std::string name() const override { return kName; }
  StopRule stop_rule() const override { return StopRule{true}; }
  // Z* = input.stop_depth; the depth (or the remembered one) into StepFor.
  LawOutput Compute(const LawInput& input) override;
  // u, v: tracked pixel; depth: measured Z at it [m] (> 0); dt [s]. When advance is false
  // vz is zeroed (aligning). vz is limited so that the target does not come closer than Z*.
  // target_velocity: the target's (camera frame) [m/s], added to the law's velocity (the
  // feed-forward that keeps a moving target's error still); the z limits are then relative
  // to the target. cdRc: the desired rotation (LawInput::desired_rotation), used when
  // advancing; null: the orientation as translation_only says.
  CameraStep StepFor(double u, double v, double depth, bool advance, double dt,
                     const Eigen::Vector3d& target_velocity = Eigen::Vector3d::Zero(),
                     const Eigen::Matrix3d* cdRc = nullptr);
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
  double depth_memory_;
  Eigen::Vector3d last_error_ = Eigen::Vector3d::Zero();
};

// Pose increment exp(twist * dt) (se(3) exponential, twist in the current frame).
Eigen::Isometry3d IntegrateTwist(const Vector6d& twist, double dt);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_CONTROL_LAW_H_
