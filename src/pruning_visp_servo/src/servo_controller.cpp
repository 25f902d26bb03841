#include "pruning_visp_servo/servo_controller.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace pruning_visp_servo {
namespace {

constexpr double kMinSpeedScaling = 0.01;  // below: the robot counts as paused (no motion)

// The share s of a rigid motion: s of its translation and of its rotation angle.
Eigen::Isometry3d ScaleMotion(const Eigen::Isometry3d& motion, double s) {
  Eigen::AngleAxisd rotation(motion.linear());
  rotation.angle() *= s;
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() = rotation.toRotationMatrix();
  scaled.translation() = s * motion.translation();
  return scaled;
}

std::string Format(const char* format, double a, double b = 0.0) {
  char buffer[160];
  std::snprintf(buffer, sizeof(buffer), format, a, b);
  return buffer;
}

PaperIkOptions IkOptions(const ServoParams& params) {
  PaperIkOptions options = params.paper_ik;
  options.timeout_s = params.ik_timeout;
  return options;
}

}  // namespace

ServoController::ServoController(std::shared_ptr<const ArmKinematics> arm,
                                 const ServoParams& params)
    : arm_(std::move(arm)),
      params_(params),
      state_machine_(params),
      paper_ik_(arm_, IkOptions(params)),
      law_name_(params.control_law),
      branch_axis_(params.orientation.axis_samples),
      target_motion_(params.motion_compensation) {
  const std::vector<std::string> errors = ValidateServoParams(params_);
  if (!errors.empty()) throw std::invalid_argument("ServoController: " + errors.front());
  if (arm_->root_link() != params_.base_frame || arm_->tip_link() != params_.camera_frame) {
    throw std::invalid_argument("ServoController: the arm model must be the chain " +
                                params_.base_frame + " -> " + params_.camera_frame);
  }
  if (params_.orientation.enabled) {
    // The blade's plane as the camera sees it: the blade frame's z (the URDF's fixed joints).
    try {
      blade_normal_ = arm_->FixedTransform(params_.camera_frame, params_.orientation.blade_frame)
                          .linear()
                          .col(2);
    } catch (const std::runtime_error& error) {
      throw std::invalid_argument("ServoController: orientation/blade_frame: " +
                                  std::string(error.what()));
    }
  }
  // The fast solver is the IK (ik/solver fast) or the paper solver's fallback where its
  // iteration does not converge (near singularities); it needs a UR DH chain.
  FastIkOptions options;
  options.timeout_s = params_.ik_timeout;
  if (params_.ik_solver == IkSolverType::kFast) {
    fast_ik_ = std::make_unique<FastIkSolver>(arm_, options);  // throws if not a UR chain
  } else {
    try {
      fast_ik_ = std::make_unique<FastIkSolver>(arm_, options);
    } catch (const std::runtime_error&) {
      fast_ik_.reset();  // not a UR chain: the paper solver alone
    }
  }
}

bool ServoController::Start(uint32_t target_id, const std::optional<std::string>& law,
                            const std::optional<CameraIntrinsics>& intrinsics, double now,
                            std::string* message) {
  const std::string name = law ? *law : params_.control_law;
  if (!IsControlLaw(name)) {
    *message = "unknown control_law '" + name + "' (" + ControlLawNameList() + ")";
    return false;
  }
  if (!intrinsics || !intrinsics->Valid()) {
    *message = "no valid camera_info received yet: cannot start";
    return false;
  }
  try {
    law_ = MakeControlLaw(name, params_, *intrinsics);
  } catch (const std::invalid_argument& error) {
    *message = "control law '" + name + "' refused to start: " + error.what();
    return false;
  }
  intrinsics_ = *intrinsics;
  law_name_ = name;
  target_id_ = target_id;
  held_rotation_.reset();
  reference_.reset();
  last_joint_step_.setZero();
  last_command_.reset();  // the arm may have been moved since the last run
  last_was_move_ = false;
  holds_left_ = params_.holds_after_run;
  branch_radii_.clear();
  branch_radius_ = 0.0;
  branch_axis_.Reset();
  target_motion_.Reset();
  motion_axes_.reset();
  following_since_ = NAN;
  cut_stamp_ = NAN;
  cut_settle_ = 0;
  state_machine_.Start(now, law_->stop_rule());
  *message = "run started on target " + std::to_string(target_id) + " with law " + law_name_;
  return true;
}

bool ServoController::Fault(const std::string& reason) {
  if (!state_machine_.running()) return false;
  state_machine_.Fault(reason);
  return true;
}

void ServoController::Hold(double now, CycleOutput* out) const {
  if (!last_command_) {
    out->command = CommandKind::kStop;
    return;
  }
  out->command = CommandKind::kHold;
  out->q_stop = planned_stop_;
  out->stop_after = std::max(params_.control_period, planned_stop_time_ - now);
}

bool ServoController::SolveIk(const Eigen::Isometry3d& baseMcamera, const Vector6d& q,
                              Vector6d* q_command, int* iterations, std::string* reason,
                              bool* too_far) {
  *too_far = false;
  IkResult result = params_.ik_solver == IkSolverType::kFast ? fast_ik_->Solve(baseMcamera, q)
                                                             : paper_ik_.Solve(baseMcamera, q);
  if (!result.ok() && params_.ik_solver == IkSolverType::kPaper && fast_ik_ &&
      result.status != IkStatus::kInvalidInput) {
    // Near a singularity the damped iteration crawls; the closed form does not.
    const int paper_iterations = result.iterations;
    const IkResult fallback = fast_ik_->Solve(baseMcamera, q);
    if (fallback.ok() && (fallback.q - q).cwiseAbs().maxCoeff() <= params_.max_joint_step) {
      result = fallback;
      result.iterations += paper_iterations;
    }
  }
  *iterations = result.iterations;
  if (!result.ok()) {
    *reason =
        std::string(result.status == IkStatus::kTimeout
                        ? "IK wall-clock watchdog (machine overloaded?): "
                        : "IK ") +
        ToString(result.status) + " after " + std::to_string(result.iterations) + " iterations" +
        Format(", residual %.2g m / %.2g rad", result.position_residual, result.rotation_residual);
    return false;
  }
  const double jump = (result.q - q).cwiseAbs().maxCoeff();
  if (jump > params_.max_joint_step) {
    *too_far = true;
    *reason = Format("IK solution jumps %.3f rad > safety/max_joint_step %.3f rad", jump,
                     params_.max_joint_step);
    return false;
  }
  *q_command = result.q;
  return true;
}

void ServoController::UpdateBranchRadius(const DepthImage& image, double u, double v,
                                         double depth) {
  if (!params_.compensate_branch_radius || !(depth < params_.depth.branch_max_z)) return;
  const double radius = EstimateBranchRadius(image, u, v, depth, intrinsics_.fx, params_.depth);
  if (!std::isfinite(radius)) return;
  branch_radii_.push_back(radius);
  if (branch_radii_.size() > static_cast<size_t>(params_.depth.branch_samples)) {
    branch_radii_.pop_front();
  }
  std::vector<double> sorted(branch_radii_.begin(), branch_radii_.end());
  std::sort(sorted.begin(), sorted.end());
  const size_t middle = sorted.size() / 2;
  branch_radius_ = sorted.size() % 2 ? sorted[middle] : 0.5 * (sorted[middle - 1] + sorted[middle]);
}

void ServoController::UpdateBranchAxis(const CycleInput& input, double u, double v, double depth) {
  const CutOrientationParams& p = params_.orientation;
  if (!p.enabled || depth < p.estimate_min_depth || depth > p.estimate_max_depth) return;
  const BranchAxisEstimate estimate =
      EstimateBranchAxis(*input.depth, intrinsics_, u, v, depth, p.axis);
  if (!estimate.valid) return;
  // The camera when the image was taken: the axis is a fact about the tree, kept in the base
  // frame while the camera turns.
  const Vector6d& q = input.have_joints_at_image ? input.q_at_image : input.q;
  branch_axis_.Add(arm_->Fk(q).linear() * estimate.axis);
}

bool ServoController::CutNormal(Eigen::Vector3d* base_normal) const {
  const CutOrientationParams& p = params_.orientation;
  if (!p.enabled || branch_axis_.size() < p.min_axis_samples) return false;
  // "Up" is the base frame's z (REP-103: base_link z up, as the world's).
  *base_normal = CutPlaneNormal(branch_axis_.axis(), Eigen::Vector3d::UnitZ(), p.cut_angle);
  return true;
}

CycleObservation ServoController::Observe(const CycleInput& input, CycleOutput* out,
                                          const TargetObservation** target) {
  CycleObservation o;
  o.now = input.now;
  // Stale or unusable inputs: hold (docs/controller.md, "Inputs"). Stamps too far in the future
  // are as bad as old ones: a clock that jumped, or a replayed bag.
  const bool have_joints = input.have_joints && input.q.allFinite();
  if (!have_joints) {
    o.inputs_stale = true;
    o.stale_reason = "no joint states";
  } else if (std::abs(input.now - input.stamp) > params_.stale_timeout) {
    o.inputs_stale = true;
    o.stale_reason = Format("tracked points are %.3f s from now", input.now - input.stamp);
  } else if (std::abs(input.now - input.joints_stamp) > params_.stale_timeout) {
    o.inputs_stale = true;
    o.stale_reason = Format("joint states are %.3f s from now", input.now - input.joints_stamp);
  } else if (!(input.speed_scaling > kMinSpeedScaling)) {
    o.inputs_stale = true;
    o.stale_reason = Format("speed scaling %.2f: the robot is paused", input.speed_scaling);
  } else if (std::abs(input.stamp - input.joints_stamp) > params_.stale_timeout) {
    o.inputs_stale = true;
    o.stale_reason =
        Format("joint states are %.3f s away from the image", input.stamp - input.joints_stamp);
  } else if (input.target && !input.target->fresh) {
    o.inputs_stale = true;
    o.stale_reason = "the tracker repeated its last estimate (not fresh)";
  }
  // Is the target seen?
  *target = input.target ? &*input.target : nullptr;
  const TargetObservation* seen = *target;
  if (!seen) {
    o.unseen_reason = "target id " + std::to_string(target_id_) + " not in the tracked points";
  } else if (!seen->visible) {
    o.unseen_reason = "the tracker reports the target invisible";
  } else if (!(seen->confidence >= params_.min_confidence)) {
    o.unseen_reason = Format("tracker confidence %.2f < safety/min_confidence %.2f",
                             seen->confidence, params_.min_confidence);
  } else if (!std::isfinite(seen->u) || !std::isfinite(seen->v) || seen->u < 0.0 || seen->v < 0.0 ||
             seen->u >= intrinsics_.width || seen->v >= intrinsics_.height) {
    o.unseen_reason = "tracked pixel is NaN or outside the image";
  } else {
    o.target_seen = true;
    out->error_u = intrinsics_.cx - seen->u;
    out->error_v = intrinsics_.cy - seen->v;
    out->pixel_error = std::hypot(out->error_u, out->error_v);
    o.pixel_error = out->pixel_error;
    if (input.depth) {
      const DepthEstimate estimate = RobustDepthAt(*input.depth, seen->u, seen->v, params_.depth);
      o.depth_valid = estimate.valid;
      o.depth = estimate.depth;
      o.depth_mostly_empty = estimate.mostly_empty;
      if (estimate.valid) {
        out->depth = estimate.depth;
        UpdateBranchRadius(*input.depth, seen->u, seen->v, estimate.depth);
        if (have_joints) UpdateBranchAxis(input, seen->u, seen->v, estimate.depth);
      }
    }
  }
  Eigen::Vector3d cut_normal;
  if (have_joints && CutNormal(&cut_normal)) {
    o.cut_plane_error = PlaneAngle(arm_->Fk(input.q).linear() * blade_normal_, cut_normal);
    out->cut_plane_error = o.cut_plane_error;
  }
  o.branch_radius = branch_radius_;
  if (branch_radius_ > 0.0) out->branch_radius = branch_radius_;
  return o;
}

void ServoController::CommandStart(const CycleInput& input, bool previous_was_move,
                                   const Vector6d& previous_joint_step, Vector6d* base,
                                   Vector6d* previous_step) const {
  // Where the controller's trajectory is now, and how fast it moves there. After a move: its
  // point (reached now), at its velocity. After holds: on the last move's braking segment (a
  // constant deceleration from that point to rest at the planned stop), evaluated now. The
  // measured joints at the start of a run, or when the arm is far from the command (moved by
  // something else).
  const double dt = params_.control_period;
  *base = input.q;
  *previous_step = previous_joint_step;
  if (!last_command_) return;
  Vector6d commanded = *last_command_;
  if (!previous_was_move) {
    const double tau =
        std::clamp(input.now - (planned_stop_time_ - last_braking_), 0.0, last_braking_);
    commanded += last_velocity_ * (tau - 0.5 * tau * tau / last_braking_);
    *previous_step = last_velocity_ * (1.0 - tau / last_braking_) * dt;
  }
  if ((commanded - input.q).cwiseAbs().maxCoeff() <= params_.max_joint_step) *base = commanded;
}

bool ServoController::SolveStep(const Eigen::Isometry3d& baseMcamera, const Vector6d& base,
                                bool hold_orientation, CameraStep* step, double* shortened,
                                Eigen::Isometry3d* baseMcamera_next, Vector6d* q_solution,
                                std::string* reason, int* iterations) {
  // Near a singularity a small Cartesian step needs a large joint step: the step is halved (up
  // to kStepHalvings times) before the IK counts as failed, so that the arm slows down there
  // instead of stopping (docs/controller.md, "The IK budget").
  constexpr int kStepHalvings = 3;
  *shortened = 1.0;
  bool solved = false, too_far = true;
  for (int halving = 0; halving <= kStepHalvings && !solved && too_far; ++halving) {
    if (halving > 0) {
      step->cMcnext = ScaleMotion(step->cMcnext, 0.5);
      *shortened *= 0.5;
    }
    *baseMcamera_next = baseMcamera * step->cMcnext;
    if (hold_orientation) baseMcamera_next->linear() = *held_rotation_;
    int solve_iterations = 0;
    solved = SolveIk(*baseMcamera_next, base, q_solution, &solve_iterations, reason, &too_far);
    *iterations += solve_iterations;
  }
  return solved;
}

double ServoController::CommandMove(const CycleInput& input, const Vector6d& base,
                                    const Vector6d& q_solution, const Vector6d& previous_step,
                                    CycleOutput* out) {
  const double dt = params_.control_period;
  const Vector6d joint_step = q_solution - base;
  const double scale = JointStepScale(joint_step, previous_step, dt, params_.joint_motion);
  const Vector6d q_command = base + scale * joint_step;
  if (scale < 1.0) reference_ = arm_->Fk(q_command);
  last_joint_step_ = q_command - base;
  // Then the arm brakes as fast as the joint acceleration limit allows (at least over a period).
  const Vector6d velocity = last_joint_step_ / dt;
  const double max_acceleration = params_.joint_motion.max_acceleration;
  const double braking =
      max_acceleration > 0.0 ? std::max(dt, velocity.cwiseAbs().maxCoeff() / max_acceleration) : dt;
  last_command_ = q_command;
  last_was_move_ = true;
  planned_stop_ = q_command + 0.5 * braking * velocity;
  planned_stop_time_ = input.now + dt + braking;
  last_velocity_ = velocity;
  last_braking_ = braking;
  out->command = CommandKind::kMove;
  out->q_command = q_command;
  out->velocity = velocity;
  out->q_stop = planned_stop_;
  out->stop_after = dt + braking;
  out->moved = true;
  return scale;
}

void ServoController::UpdateTargetMotion(const CycleInput& input, const CycleObservation& o,
                                         const TargetObservation& target) {
  const TargetMotionParams& mc = params_.motion_compensation;
  if (!mc.enabled || !o.target_seen || !o.depth_valid || o.inputs_stale ||
      !input.have_joints_at_image) {
    return;
  }
  // Where the target was at the capture: the camera then (joints at the image's stamp) times
  // the back-projected pixel at its depth.
  const Eigen::Isometry3d baseMcamera = arm_->Fk(input.q_at_image);
  if (!motion_axes_) motion_axes_ = baseMcamera.linear();
  const double z = o.depth;
  const Eigen::Vector3d camera_point((target.u - intrinsics_.cx) / intrinsics_.fx * z,
                                     (target.v - intrinsics_.cy) / intrinsics_.fy * z, z);
  const Eigen::Vector3d position = motion_axes_->transpose() * (baseMcamera * camera_point);
  const Eigen::Vector3d sigma(z * mc.pixel_noise / intrinsics_.fx,
                              z * mc.pixel_noise / intrinsics_.fy,
                              std::max(mc.min_depth_noise, mc.depth_noise_at_1m * z * z));
  target_motion_.Update(input.stamp, position, sigma);
}

bool ServoController::PredictTarget(double now, const Eigen::Isometry3d& baseMcamera,
                                    Eigen::Vector3d* camera_point,
                                    Eigen::Vector3d* camera_velocity) const {
  if (!params_.motion_compensation.enabled || !target_motion_.ready() || !motion_axes_) {
    return false;
  }
  *camera_point = baseMcamera.inverse() * (*motion_axes_ * target_motion_.PositionAt(now));
  *camera_velocity = baseMcamera.linear().transpose() * (*motion_axes_ * target_motion_.velocity());
  return camera_point->z() > 0.0;
}

void ServoController::SeePredicted(const Eigen::Vector3d& camera_point, double* u, double* v,
                                   double* error_u, double* error_v) const {
  *u = intrinsics_.cx + intrinsics_.fx * camera_point.x() / camera_point.z();
  *v = intrinsics_.cy + intrinsics_.fy * camera_point.y() / camera_point.z();
  *error_u = intrinsics_.cx - *u;
  *error_v = intrinsics_.cy - *v;
}

CycleOutput ServoController::Step(const CycleInput& input) {
  CycleOutput out;
  // The joint step of the last cycle, for the acceleration limit; zero unless this cycle moves.
  const Vector6d previous_joint_step = last_joint_step_;
  last_joint_step_.setZero();
  const bool previous_was_move = last_was_move_;
  last_was_move_ = false;  // unless this cycle moves
  out.phase = state_machine_.phase();
  out.reason = state_machine_.reason();
  out.cycles = state_machine_.cycles();
  out.cut_stamp = cut_stamp_;
  const bool cutting = Cutting(input.now);
  if (!state_machine_.running() && !cutting) {
    // After a run a few holds (the arm ends the motion it was given), then nothing: other
    // controllers, MoveIt or the pendant may drive the arm.
    if (holds_left_ > 0) {
      --holds_left_;
      Hold(input.now, &out);
    }
    return out;
  }
  // Until this cycle moves, it holds: braking along the last command's path, never back to
  // the measured joints (they lag a moving arm, or are stale).
  Hold(input.now, &out);

  // 1. Observation -> the state machine's verdict.
  const TargetObservation* target = nullptr;
  CycleObservation o = Observe(input, &out, &target);
  if (target) UpdateTargetMotion(input, o, *target);
  // A compensated run decides its stop on the target as it is now, seen from the camera as
  // it is now (the image is one latency old): the predicted pixel error and depth.
  Eigen::Vector3d predicted_point, predicted_velocity;
  // (The forward kinematics only when there is an estimate to use: not for a plain law.)
  const bool predicted =
      o.target_seen && o.depth_valid && !o.inputs_stale && target_motion_.ready() &&
      PredictTarget(input.now, arm_->Fk(input.q), &predicted_point, &predicted_velocity);
  if (predicted) {
    double u, v, error_u, error_v;
    SeePredicted(predicted_point, &u, &v, &error_u, &error_v);
    o.pixel_error = std::hypot(error_u, error_v);
    o.depth = predicted_point.z();
  }
  const TargetMotionParams& mc = params_.motion_compensation;
  Verdict verdict;
  if (cutting) {
    // Between the stop and the cut the law goes on following the target at the stop depth;
    // an unseen target or stale inputs hold.
    verdict.phase = Phase::kReached;
    verdict.may_move = o.target_seen && !o.inputs_stale;
    verdict.advance = true;
    verdict.reason = std::isnan(cut_stamp_)
                         ? "following the target until the cut (within cut_tolerance)"
                         : "cutting: following the target until the shear has closed";
  } else {
    verdict = state_machine_.Update(o);
    if (verdict.phase == Phase::kReached && mc.enabled) {
      // The stop of a compensated run: from here the arm follows the target until the cut.
      following_since_ = input.now;
      cut_settle_ = 0;
      verdict.may_move = o.target_seen && !o.inputs_stale;
      verdict.advance = true;
    }
  }
  if (verdict.phase == Phase::kReached && std::isfinite(following_since_) &&
      std::isnan(cut_stamp_)) {
    // The cut: once the target, predicted to now and seen from the camera as it is now, has
    // been within cut_tolerance of the cutting point for cut_settle_cycles cycles (or after
    // max_follow_time), the shear closes, cut_closing_time later; the arm follows until then.
    const Eigen::Vector3d cutting_point(0.0, 0.0, params_.stop_depth - o.branch_radius);
    const bool inside = predicted && (predicted_point - cutting_point).norm() <= mc.cut_tolerance;
    cut_settle_ = inside ? cut_settle_ + 1 : 0;
    if (cut_settle_ >= mc.cut_settle_cycles || input.now - following_since_ >= mc.max_follow_time) {
      cut_stamp_ = input.now + mc.cut_closing_time;
      verdict.may_move = verdict.may_move && Cutting(input.now);
      verdict.reason = cut_settle_ >= mc.cut_settle_cycles
                           ? "cutting: the target is within cut_tolerance"
                           : "cutting: max_follow_time without the target within cut_tolerance";
    }
  }
  out.phase = verdict.phase;
  out.reason = verdict.reason;
  out.cycles = state_machine_.cycles();
  out.cut_stamp = cut_stamp_;
  if (!verdict.may_move) return out;

  // 2. The law: a camera step from the commanded camera pose.
  Vector6d base, previous_step;
  CommandStart(input, previous_was_move, previous_joint_step, &base, &previous_step);
  const Eigen::Isometry3d measured = arm_->Fk(base);
  if (!held_rotation_) held_rotation_ = measured.linear();
  if (reference_) {
    const Vector6d drift = PoseError(*reference_, measured);
    if (drift.head<3>().norm() > params_.reference_resync_distance ||
        drift.tail<3>().norm() > 10.0 * params_.reference_resync_distance) {
      reference_.reset();
    }
  }
  if (!reference_) reference_ = measured;
  LawInput law_input;
  law_input.u = target->u;
  law_input.v = target->v;
  law_input.error_u = out.error_u;
  law_input.error_v = out.error_v;
  law_input.depth_valid = o.depth_valid;
  law_input.depth = o.depth;
  law_input.last_valid_depth = state_machine_.last_valid_depth();
  law_input.last_valid_depth_age = input.now - state_machine_.last_valid_depth_time();
  law_input.stop_depth = params_.stop_depth - o.branch_radius;
  law_input.advance = verdict.advance;
  law_input.dt = params_.control_period;
  // Motion compensation: the law steps from the commanded camera pose (reached now) toward
  // the target where it is now, and adds its velocity.
  if (PredictTarget(input.now + mc.prediction_lead, *reference_, &predicted_point,
                    &predicted_velocity)) {
    SeePredicted(predicted_point, &law_input.u, &law_input.v, &law_input.error_u,
                 &law_input.error_v);
    law_input.depth_valid = true;
    law_input.depth = predicted_point.z();
    law_input.target_velocity = predicted_velocity;
    out.target_velocity = predicted_velocity;
  }
  Eigen::Vector3d cut_normal;
  if (CutNormal(&cut_normal)) {
    // The rotation that turns the blade plane onto the cut plane with the least turn of the
    // view, from the commanded pose (the one the law steps from): c*Rc = (cRc*)^T.
    const Eigen::Vector3d camera_normal = reference_->linear().transpose() * cut_normal;
    law_input.desired_rotation =
        BladeAlignment(blade_normal_, camera_normal, Eigen::Vector3d::UnitZ()).transpose();
  }
  LawOutput law_output = law_->Compute(law_input);
  if (law_output.hold) {
    out.reason = law_output.hold_reason;
    return out;
  }
  CameraStep& step = law_output.step;
  // The scaled controller runs its clock at the speed scaling factor: in one period the arm
  // covers that share of a step, so the law's step is scaled likewise, in Cartesian space
  // before the IK, where the integrated reference keeps steps below the IK's tolerance adding up.
  const double scaling = std::min(1.0, input.speed_scaling);
  if (scaling < 1.0) step.cMcnext = ScaleMotion(step.cMcnext, scaling);

  // 3. IK, then the joint motion limits.
  double shortened = 1.0;
  Eigen::Isometry3d baseMcamera_next;
  Vector6d q_solution;
  std::string ik_reason;
  if (!SolveStep(*reference_, base, law_output.hold_orientation, &step, &shortened,
                 &baseMcamera_next, &q_solution, &ik_reason, &out.ik_iterations)) {
    state_machine_.ReportIkFailure(ik_reason);
    out.phase = state_machine_.phase();
    out.reason = state_machine_.reason();
    return out;
  }
  state_machine_.ReportIkSuccess();
  reference_ = baseMcamera_next;
  // A turned camera stays turned: a later cycle that holds the orientation holds this one.
  if (!law_output.hold_orientation) held_rotation_ = baseMcamera_next.linear();
  const double scale = CommandMove(input, base, q_solution, previous_step, &out);
  out.twist = scale * scaling * shortened * step.twist;
  return out;
}

}  // namespace pruning_visp_servo
