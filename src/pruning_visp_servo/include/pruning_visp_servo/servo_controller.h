// One control cycle of the visual servo: inputs of a frame -> joint command (or a hold).
// Combines the state machine, the robust depth, the control laws and the IK. ROS-free.
#ifndef PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_
#define PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_

#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <string>

#include "pruning_visp_servo/arm_model.h"
#include "pruning_visp_servo/control_law.h"
#include "pruning_visp_servo/fast_ik_solver.h"
#include "pruning_visp_servo/paper_ik_solver.h"
#include "pruning_visp_servo/robust_depth.h"
#include "pruning_visp_servo/servo_params.h"
#include "pruning_visp_servo/servo_state_machine.h"

namespace pruning_visp_servo {

// The tracker's estimate for the servoed target in one frame.
struct TargetObservation {
  double u = 0.0, v = 0.0;  // [px]
  bool visible = false;
  double confidence = 0.0;
  bool fresh = true;        // false: the tracker repeated an old estimate
};

// Everything one cycle needs, in core types.
struct CycleInput {
  double stamp = 0.0;  // stamp of the tracked-points message (= the image) [s]
  double now = 0.0;    // node clock [s]
  std::optional<TargetObservation> target;  // nullopt: the target id is not in the message
  bool have_joints = false;
  Vector6d q = Vector6d::Zero();            // current joints, ArmModel order
  double joints_stamp = 0.0;
  const DepthImage* depth = nullptr;        // the depth frame paired with the stamp, or null
};

// What the cycle produced.
struct CycleOutput {
  bool have_command = false;     // false only when the joints are unknown (send a stop)
  Vector6d q_command = Vector6d::Zero();
  bool moved = false;            // false: q_command is the current q (a hold)
  Phase phase = Phase::kIdle;
  std::string reason;
  double error_u = NAN, error_v = NAN, pixel_error = NAN;  // [px]
  double depth = NAN;            // robust depth [m], NaN when unknown
  double branch_radius = NAN;    // radius compensated in the stop [m], NaN when none
  Vector6d twist = Vector6d::Zero();  // commanded camera twist (camera frame)
  int ik_iterations = 0;
  unsigned cycles = 0;
};

// The servo's core: owns the run, the laws and the IK solver.
class ServoController {
 public:
  // Throws std::invalid_argument on invalid parameters (see ValidateServoParams) or when the
  // arm model's chain is not base_frame -> camera_frame.
  ServoController(std::shared_ptr<const ArmModel> arm, const ServoParams& params);

  // Starts a run on a tracked id. law: nullopt = the configured one. Fails (false, message)
  // without camera intrinsics.
  bool Start(uint32_t target_id, std::optional<ControlLawType> law,
             const std::optional<CameraIntrinsics>& intrinsics, double now,
             std::string* message);
  void Abort(const std::string& reason) { state_machine_.Abort(reason); }
  CycleOutput Step(const CycleInput& input);
  bool Watchdog(double now) { return state_machine_.Watchdog(now); }

  Phase phase() const { return state_machine_.phase(); }
  const std::string& reason() const { return state_machine_.reason(); }
  bool running() const { return state_machine_.running(); }
  uint32_t target_id() const { return target_id_; }
  ControlLawType law() const { return law_; }
  const ServoParams& params() const { return params_; }
  const ArmModel& arm() const { return *arm_; }

 private:
  // With stop/compensate_branch_radius: adds the radius at the target to the samples while
  // approaching (depth below depth/branch_max_z); branch_radius_ = their median.
  void UpdateBranchRadius(const DepthImage& image, double u, double v, double depth);
  // Joint positions for the camera pose baseMcamera from q; false (with reason) on failure.
  bool SolveIk(const Eigen::Isometry3d& baseMcamera, const Vector6d& q, Vector6d* q_command,
               int* iterations, std::string* reason);

  std::shared_ptr<const ArmModel> arm_;
  ServoParams params_;
  ServoStateMachine state_machine_;
  PaperIkSolver paper_ik_;
  std::unique_ptr<FastIkSolver> fast_ik_;  // null when the chain is not a UR DH chain
  PaperLaw paper_law_;
  std::unique_ptr<IbvsLaw> ibvs_law_;
  CameraIntrinsics intrinsics_;
  ControlLawType law_ = ControlLawType::kPaper;
  uint32_t target_id_ = 0;
  std::optional<Eigen::Matrix3d> held_rotation_;  // baseRcamera held during the run
  std::optional<Eigen::Isometry3d> reference_;    // last commanded baseMcamera
  Vector6d last_joint_step_ = Vector6d::Zero();   // joint step sent last cycle (0: held)
  std::optional<Vector6d> last_command_;          // the last joint command that moved the arm
  std::deque<double> branch_radii_;               // last depth/branch_samples estimates [m]
  double branch_radius_ = 0.0;                    // compensated radius [m], 0 = none
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_SERVO_CONTROLLER_H_
