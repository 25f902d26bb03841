// One control cycle of the visual servo: inputs of a frame -> joint command (or a hold).
// Combines the state machine, the robust depth, the control laws and the IK. ROS-free.
#ifndef PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_
#define PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_

#include <cmath>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "pruning_visp_servo/control_law.h"
#include "pruning_visp_servo/control_law_registry.h"
#include "pruning_visp_servo/cut_orientation.h"
#include "pruning_visp_servo/fast_ik_solver.h"
#include "pruning_visp_servo/ik_types.h"
#include "pruning_visp_servo/paper_ik_solver.h"
#include "pruning_visp_servo/robust_depth.h"
#include "pruning_visp_servo/servo_params.h"
#include "pruning_visp_servo/servo_state_machine.h"
#include "pruning_visp_servo/target_motion.h"

namespace pruning_visp_servo {

// The tracker's estimate for the servoed target in one frame.
struct TargetObservation {
  double u = 0.0, v = 0.0;  // [px]
  bool visible = false;
  double confidence = 0.0;
  bool fresh = true;  // false: the tracker repeated an old estimate
};

// Everything one cycle needs, in core types.
struct CycleInput {
  double stamp = 0.0;                       // stamp of the tracked-points message (= the image) [s]
  double now = 0.0;                         // node clock [s]
  double speed_scaling = 1.0;               // the arm controller's speed scaling factor [0, 1]
  std::optional<TargetObservation> target;  // nullopt: the target id is not in the message
  bool have_joints = false;
  Vector6d q = Vector6d::Zero();  // current joints, ArmKinematics order
  double joints_stamp = 0.0;
  // The joints when the image was captured (at stamp), from the node's joint history: motion
  // compensation places the target with them, the camera having moved since.
  bool have_joints_at_image = false;
  Vector6d q_at_image = Vector6d::Zero();
  const DepthImage* depth = nullptr;  // the depth frame paired with the stamp, or null
};

// The arm command of a cycle, in real time (the node turns it into a JointTrajectory for the
// scaled controller, docs/controller.md):
// - kMove: reach q_command one control period from now moving at `velocity`, then brake to
//   rest at q_stop, stop_after seconds from now (the fastest stop the joint acceleration
//   limit allows, at least one period): if the next command is late, the arm goes on
//   smoothly and stops there instead of stopping dead at q_command.
// - kHold: no new motion: go on braking to q_stop, reached stop_after from now (the same path
//   the last kMove planned, so a hold never reverses a moving arm).
// - kStop: hold where the arm is (an empty trajectory): nothing was commanded in this run.
// - kNone: send nothing (outside a run, after its last holds).
enum class CommandKind { kNone, kMove, kHold, kStop };

// What the cycle produced.
struct CycleOutput {
  CommandKind command = CommandKind::kNone;
  Vector6d q_command = Vector6d::Zero();  // kMove: the position one period ahead [rad]
  Vector6d velocity = Vector6d::Zero();   // kMove: joint velocity there [rad/s]
  Vector6d q_stop = Vector6d::Zero();     // kMove, kHold: where the arm comes to rest [rad]
  double stop_after = 0.0;                // kMove, kHold: [s] from now
  bool moved = false;                     // true for kMove
  Phase phase = Phase::kIdle;
  std::string reason;
  double error_u = NAN, error_v = NAN, pixel_error = NAN;  // [px]
  double depth = NAN;                                      // robust depth [m], NaN when unknown
  double branch_radius = NAN;  // radius compensated in the stop [m], NaN when none
  // Cut orientation: the angle between the blade plane and the cut plane the servo believes in
  // (from its branch axis estimate) [rad], NaN while it has none.
  double cut_plane_error = NAN;
  Vector6d twist = Vector6d::Zero();  // commanded camera twist (camera frame)
  int ik_iterations = 0;
  unsigned cycles = 0;
  // Motion compensation: the target's estimated velocity (camera frame) [m/s], NaN while not
  // estimated; and the moment the shear closes [s] (decided after the stop, the law following
  // the target until then), NaN before and without compensation (the cut then waits for the
  // arm to rest).
  Eigen::Vector3d target_velocity = Eigen::Vector3d::Constant(NAN);
  double cut_stamp = NAN;
};

// The servo's core: owns the run, the laws and the IK solver.
class ServoController {
 public:
  // Throws std::invalid_argument on invalid parameters (see ValidateServoParams) or when the
  // arm model's chain is not base_frame -> camera_frame.
  ServoController(std::shared_ptr<const ArmKinematics> arm, const ServoParams& params);

  // Starts a run on a tracked id. law: a registered law's name, nullopt = the configured one.
  // Fails (false, message) for an unknown law or without camera intrinsics.
  bool Start(uint32_t target_id, const std::optional<std::string>& law,
             const std::optional<CameraIntrinsics>& intrinsics, double now, std::string* message);
  // Ends the run at once and sends nothing more: whoever aborts takes the arm over (the last
  // command already brings it to rest).
  void Abort(const std::string& reason) {
    state_machine_.Abort(reason);
    holds_left_ = 0;
  }
  // Ends a running run as FAULT (e.g. the robot program stopped); false when none runs.
  bool Fault(const std::string& reason);
  CycleOutput Step(const CycleInput& input);
  bool Watchdog(double now) { return state_machine_.Watchdog(now); }

  Phase phase() const { return state_machine_.phase(); }
  const std::string& reason() const { return state_machine_.reason(); }
  bool running() const { return state_machine_.running(); }
  // Running, or a compensated run following its target between the stop and the cut: the
  // cycle needs the target.
  bool following(double now) const { return running() || Cutting(now); }
  uint32_t target_id() const { return target_id_; }
  // The running (or last) run's law; the configured one before any run.
  const std::string& law() const { return law_name_; }
  const ServoParams& params() const { return params_; }
  const ArmKinematics& arm() const { return *arm_; }

 private:
  // The cycle's inputs reduced to facts for the state machine; fills out's error, depth and
  // branch radius. *target: the observation when present.
  CycleObservation Observe(const CycleInput& input, CycleOutput* out,
                           const TargetObservation** target);
  // Where this cycle's command starts (joints) and the joint step of the last period there.
  void CommandStart(const CycleInput& input, bool previous_was_move,
                    const Vector6d& previous_joint_step, Vector6d* base,
                    Vector6d* previous_step) const;
  // The law's camera step as joints: baseMcamera_next solved by the IK from base, the step
  // halved up to kStepHalvings times while the IK asks too large a joint step. False (with
  // reason) when the IK failed.
  bool SolveStep(const Eigen::Isometry3d& baseMcamera, const Vector6d& base, bool hold_orientation,
                 CameraStep* step, double* shortened, Eigen::Isometry3d* baseMcamera_next,
                 Vector6d* q_solution, std::string* reason, int* iterations);
  // The joint step limited by the joint motion limits, the braking plan and out's kMove;
  // returns the share of the step kept by the limits.
  double CommandMove(const CycleInput& input, const Vector6d& base, const Vector6d& q_solution,
                     const Vector6d& previous_step, CycleOutput* out);
  // Motion compensation: the target measured this cycle into the estimator (when seen with a
  // depth and the joints at the image are known).
  void UpdateTargetMotion(const CycleInput& input, const CycleObservation& o,
                          const TargetObservation& target);
  // Motion compensation: the target predicted to now, in (and its velocity relative to the
  // axes of) the camera at baseMcamera; false while the estimate is not ready or when the
  // point would be behind the camera.
  bool PredictTarget(double now, const Eigen::Isometry3d& baseMcamera,
                     Eigen::Vector3d* camera_point, Eigen::Vector3d* camera_velocity) const;
  // Its pixel and the pixel error (image centre minus it).
  void SeePredicted(const Eigen::Vector3d& camera_point, double* u, double* v, double* error_u,
                    double* error_v) const;
  // True while a compensated run follows its target between the stop and the cut.
  bool Cutting(double now) const {
    return state_machine_.phase() == Phase::kReached && std::isfinite(following_since_) &&
           (std::isnan(cut_stamp_) || now < cut_stamp_);
  }
  // With stop/compensate_branch_radius: adds the radius at the target to the samples while
  // approaching (depth below depth/branch_max_z); branch_radius_ = their median.
  void UpdateBranchRadius(const DepthImage& image, double u, double v, double depth);
  // With orientation/enabled, target depth in the estimate range: the branch axis at the
  // target into branch_axis_ (base frame, from the camera at the image's capture).
  void UpdateBranchAxis(const CycleInput& input, double u, double v, double depth);
  // The desired cut plane's normal (base frame) from branch_axis_; false while too few
  // estimates.
  bool CutNormal(Eigen::Vector3d* base_normal) const;
  // Fills out's command with a hold: braking to the last planned stop, or kStop.
  void Hold(double now, CycleOutput* out) const;
  // Joint positions for the camera pose baseMcamera from q; false (with reason) on failure,
  // *too_far when the solution was found but lies more than safety/max_joint_step away.
  bool SolveIk(const Eigen::Isometry3d& baseMcamera, const Vector6d& q, Vector6d* q_command,
               int* iterations, std::string* reason, bool* too_far);

  std::shared_ptr<const ArmKinematics> arm_;
  ServoParams params_;
  ServoStateMachine state_machine_;
  PaperIkSolver paper_ik_;
  std::unique_ptr<FastIkSolver> fast_ik_;  // null when the chain is not a UR DH chain
  std::unique_ptr<ControlLaw> law_;        // the run's law, made at Start
  std::string law_name_;
  CameraIntrinsics intrinsics_;
  uint32_t target_id_ = 0;
  std::optional<Eigen::Matrix3d> held_rotation_;  // baseRcamera held during the run
  std::optional<Eigen::Isometry3d> reference_;    // last commanded baseMcamera
  Vector6d last_joint_step_ = Vector6d::Zero();   // joint step sent last cycle (0: held)
  // What was commanded last in this run: the next move starts from last_command_ after a
  // move, from planned_stop_ after a hold (where the controller's trajectory then is).
  std::optional<Vector6d> last_command_;  // q_command of the last kMove
  bool last_was_move_ = false;
  Vector6d planned_stop_ = Vector6d::Zero();    // q_stop of the last kMove
  double planned_stop_time_ = 0.0;              // [s] when the arm is at rest there
  Vector6d last_velocity_ = Vector6d::Zero();   // velocity of the last kMove [rad/s]
  double last_braking_ = 1.0;                   // its braking duration [s] (> 0)
  int holds_left_ = 0;                          // holds still sent after the run ended
  TargetMotionEstimator target_motion_;         // motion_compensation
  std::optional<Eigen::Matrix3d> motion_axes_;  // baseR of the estimator's axes (the first
                                                // view's camera: its z is the depth's)
  double following_since_ = NAN;  // motion compensation: the stop's clock [s] (NaN: none yet)
  double cut_stamp_ = NAN;        // ... when the shear closes [s] (NaN: not decided yet)
  int cut_settle_ = 0;            // ... cycles in a row with the target within cut_tolerance
  Eigen::Vector3d blade_normal_ = Eigen::Vector3d::UnitZ();  // camera frame (orientation/)
  BranchAxisFilter branch_axis_;                             // base frame
  std::deque<double> branch_radii_;  // last depth/branch_samples estimates [m]
  double branch_radius_ = 0.0;       // compensated radius [m], 0 = none
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_
