// Every parameter of the servo (laws, stop, safety, IK), as one typed struct, its validation and
// its reading from the node's parameter tree (pruning_description/param_reader.h). ROS-free: the
// node hands over the tree of the parameter server, the tests the one of config/visp_servo.yaml.
#ifndef PRUNING_VISP_SERVO_SERVO_PARAMS_H_
#define PRUNING_VISP_SERVO_SERVO_PARAMS_H_

#include <string>
#include <vector>

#include "pruning_description/param_reader.h"
#include "pruning_visp_servo/control_law.h"
#include "pruning_visp_servo/cut_orientation.h"
#include "pruning_visp_servo/joint_motion_limits.h"
#include "pruning_visp_servo/paper_ik_solver.h"
#include "pruning_visp_servo/robust_depth.h"
#include "pruning_visp_servo/target_motion.h"

namespace pruning_visp_servo {

enum class IkSolverType { kPaper, kFast };
bool ParseIkSolver(const std::string& name, IkSolverType* type);
bool ParseJacobianType(const std::string& name, JacobianType* type);

// Parameter keys in comments are those of config/visp_servo.yaml.
struct ServoParams {
  // --- Control (docs/controller.md).
  std::string control_law = PaperLaw::kName;  // control_law: a registered law (paper | ibvs)
  double control_period = 1.0 / 30.0;         // control_period: dt [s] (D435 at 30 fps)
  double stop_depth = 0.20;                   // stop_depth: target depth that ends the run [m]
  double stop_depth_tolerance = 0.001;        // stop_depth_tolerance [m]
  // The depth camera sees the branch surface, one radius nearer than the pruning point on its
  // axis: stop at stop_depth - r (r estimated from the depth image, see EstimateBranchRadius),
  // the IBVS Z* too. stop/compensate_branch_radius
  bool compensate_branch_radius = false;
  bool align_before_approach = true;      // align_before_approach: centre first, then advance
  double align_threshold_px = 15.0;       // align_threshold_px: ALIGNING -> APPROACHING [px]
  double realign_threshold_px = 60.0;     // realign_threshold_px: APPROACHING -> ALIGNING [px]
  double reach_pixel_tolerance_px = 1.0;  // reach_pixel_tolerance_px (ibvs) [px]
  int reach_settle_cycles = 30;           // reach_settle_cycles (ibvs): at Z* this long = REACHED
  // The commanded camera pose is integrated from the last command (steps smaller than the
  // IK tolerance then add up) and re-synchronised to the measured pose when they differ by
  // more than this: reference_resync_distance [m] (rotation: 10x this in rad).
  double reference_resync_distance = 0.01;
  PaperLawParams paper;     // paper/...
  IbvsParams ibvs;          // ibvs/...
  RobustDepthParams depth;  // depth/...
  // The target's motion estimated and followed by the laws, the cut made while following it
  // (docs/controller.md, "Motion compensation"): motion_compensation/...
  TargetMotionParams motion_compensation;
  // The blade plane turned onto the cut plane, the branch axis estimated from the depth image
  // (docs/controller.md, "Cut orientation"): orientation/...
  CutOrientationParams orientation;

  // --- Safety (docs/bad_input.md).
  double min_confidence = 0.5;   // safety/min_confidence: below = not seen [0..1]
  int lost_after_frames = 3;     // safety/lost_after_frames: unseen frames before LOST
  double lost_timeout = 3.0;     // safety/lost_timeout: LOST longer -> FAULT [s]
  double stale_timeout = 0.1;    // safety/stale_timeout: older input -> hold [s]
  double fault_timeout = 1.0;    // safety/fault_timeout: stale longer -> FAULT [s]
  double run_timeout = 60.0;     // safety/run_timeout: a run longer -> FAULT [s]
  double depth_memory = 0.5;     // safety/depth_memory: ibvs may reuse a depth this old [s]
  double depth_timeout = 2.0;    // safety/depth_timeout: no valid depth -> FAULT [s]
  int max_ik_failures = 3;       // safety/max_ik_failures: consecutive -> FAULT
  double max_joint_step = 0.15;  // safety/max_joint_step: per cycle, any joint [rad]
  int holds_after_run = 3;       // output/holds_after_run: hold commands after a run ends

  // --- Joint motion (joint_motion_limits.h): each cycle's joint step is time-scaled to this.
  JointMotionLimits joint_motion{1.5, 3.0};  // motion/max_joint_velocity [rad/s],
                                             // motion/max_joint_acceleration [rad/s^2]

  // --- IK.
  IkSolverType ik_solver = IkSolverType::kPaper;  // ik/solver: paper | fast
  // ik/jacobian, ik/max_iterations, ...: the paper's values, with ik/predictor_step on as in
  // config/visp_servo.yaml (absent keys keep these defaults).
  PaperIkOptions paper_ik = [] {
    PaperIkOptions options;
    options.predictor_step = true;
    return options;
  }();
  double ik_timeout = 0.02;  // ik/timeout [s] (both solvers); 0: no wall-clock watchdog

  // --- Frames and inputs.
  std::string base_frame = "base_link";                     // frames/base
  std::string camera_frame = "camera_color_optical_frame";  // frames/camera (IK chain tip)
  int depth_buffer_size = 10;            // input/depth_buffer_size: depth frames kept by stamp
  double depth_stamp_tolerance = 0.005;  // input/depth_stamp_tolerance: pairing slack [s]
  double depth_unit = 0.001;             // input/depth_unit: metres per 16UC1 count
  // Tracked points whose depth frame has not arrived yet wait this long (wall clock) for it,
  // so that the result does not depend on message arrival order: input/depth_wait [s]. Under
  // simulated time they wait for the frame itself (or a newer depth or tracked-points
  // message), never on the wall clock; 0 turns the wait off.
  double depth_wait = 0.05;
};

// One message per bad value, each starting with its key, e.g.
// "paper/gain_lateral: must be > 0, got -1". Empty when the parameters are valid.
std::vector<std::string> ValidateServoParams(const ServoParams& params);

// The file the node's parameters come from, named in every message.
constexpr char kServoConfigFile[] = "visp_servo.yaml";

// Reads every key of visp_servo.yaml from the reader's tree into params (absent keys keep the
// defaults above), refuses unknown keys and adds the messages of ValidateServoParams: the
// reader then holds every problem, each as "~key (visp_servo.yaml): rule, got value".
void ReadServoParams(pruning_description::ParamReader* reader, ServoParams* params);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_SERVO_PARAMS_H_
