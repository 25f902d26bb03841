#include "pruning_visp_servo/servo_params.h"

#include "pruning_description/param_reader.h"
#include "pruning_visp_servo/control_law_registry.h"

namespace pruning_visp_servo {
bool ParseIkSolver(const std::string& name, IkSolverType* type) {
  if (name == "paper") {
    *type = IkSolverType::kPaper;
  } else if (name == "fast") {
    *type = IkSolverType::kFast;
  } else {
    return false;
  }
  return true;
}

bool ParseJacobianType(const std::string& name, JacobianType* type) {
  if (name == "finite_difference") {
    *type = JacobianType::kFiniteDifference;
  } else if (name == "analytic") {
    *type = JacobianType::kAnalytic;
  } else {
    return false;
  }
  return true;
}

std::vector<std::string> ValidateServoParams(const ServoParams& p) {
  pruning_description::ParamChecks check;
  check.Rule(
      IsControlLaw(p.control_law), "control_law",
      "must be a registered law (" + ControlLawNameList() + "), got '" + p.control_law + "'");
  check.InRange("control_period", p.control_period, 1e-3, 1.0);
  check.InRange("stop_depth", p.stop_depth, 0.05, 2.0);
  check.InRange("stop_depth_tolerance", p.stop_depth_tolerance, 0.0, 0.05);
  check.Positive("align_threshold_px", p.align_threshold_px);
  check.Positive("realign_threshold_px", p.realign_threshold_px);
  check.Rule(p.realign_threshold_px >= p.align_threshold_px, "realign_threshold_px",
             "must be >= align_threshold_px");
  check.Positive("reach_pixel_tolerance_px", p.reach_pixel_tolerance_px);
  check.Rule(p.reach_settle_cycles >= 1, "reach_settle_cycles", "must be >= 1");

  check.InRange("reference_resync_distance", p.reference_resync_distance, 1e-4, 0.1);
  check.InRange("paper/gain_lateral", p.paper.gain_lateral, 1e-9, 1e-2);
  check.InRange("paper/gain_vertical", p.paper.gain_vertical, 1e-9, 1e-2);
  check.InRange("paper/forward_step", p.paper.forward_step, 0.0, 0.02);
  check.InRange("paper/max_lateral_step", p.paper.max_lateral_step, 1e-6, 0.05);

  check.Positive("ibvs/gain_at_zero", p.ibvs.gain_at_zero);
  check.Positive("ibvs/gain_at_infinity", p.ibvs.gain_at_infinity);
  check.Rule(p.ibvs.gain_at_zero >= p.ibvs.gain_at_infinity, "ibvs/gain_at_zero",
             "must be >= ibvs/gain_at_infinity");
  check.Positive("ibvs/gain_slope_at_zero", p.ibvs.gain_slope_at_zero);
  check.InRange("ibvs/max_linear_velocity", p.ibvs.max_linear_velocity, 1e-6, 0.5);
  check.InRange("ibvs/max_align_velocity", p.ibvs.max_align_velocity, 1e-6, 0.5);
  check.InRange("ibvs/max_angular_velocity", p.ibvs.max_angular_velocity, 1e-6, 2.0);
  if (p.control_law == IbvsLaw::kName) {
    check.Rule(p.ibvs.gain_at_zero * p.control_period < 1.0, "ibvs/gain_at_zero",
               "gain * control_period must be < 1 (discrete-time stability)");
  }

  check.Rule(p.depth.window_half_size >= 0 && p.depth.window_half_size <= 20,
             "depth/window_half_size", "must be in [0, 20]");
  check.NonNegative("depth/min_z", p.depth.min_z);
  check.Positive("depth/max_z", p.depth.max_z);
  check.Rule(p.depth.max_z > p.depth.min_z, "depth/max_z", "must be > depth/min_z");
  check.InRange("depth/min_valid_fraction", p.depth.min_valid_fraction, 0.0, 1.0);
  check.Rule(p.stop_depth >= p.depth.min_z, "stop_depth",
             "must be >= depth/min_z (the stop must be seen by the depth sensor)");
  check.InRange("depth/branch_depth_band", p.depth.branch_depth_band, 1e-3, 0.1);
  check.InRange("depth/max_branch_radius", p.depth.max_branch_radius, 1e-3, 0.1);
  check.InRange("depth/branch_max_z", p.depth.branch_max_z, 0.05, 2.0);
  check.Rule(p.depth.branch_samples >= 1 && p.depth.branch_samples <= 1000, "depth/branch_samples",
             "must be in [1, 1000]");
  if (p.compensate_branch_radius) {
    check.Rule(p.stop_depth - p.depth.max_branch_radius >= p.depth.min_z, "depth/max_branch_radius",
               "stop_depth - depth/max_branch_radius must be >= depth/min_z "
               "(stop/compensate_branch_radius: the compensated stop must be seen)");
  }

  const TargetMotionParams& mc = p.motion_compensation;
  check.InRange("motion_compensation/acceleration_noise", mc.acceleration_noise, 1e-6, 100.0);
  check.InRange("motion_compensation/pixel_noise", mc.pixel_noise, 1e-3, 20.0);
  check.InRange("motion_compensation/depth_noise_at_1m", mc.depth_noise_at_1m, 0.0, 0.1);
  check.InRange("motion_compensation/min_depth_noise", mc.min_depth_noise, 1e-5, 0.05);
  check.InRange("motion_compensation/jump_distance", mc.jump_distance, 1e-4, 0.5);
  check.InRange("motion_compensation/max_gap", mc.max_gap, 1e-3, 5.0);
  check.Rule(mc.min_updates >= 2 && mc.min_updates <= 300, "motion_compensation/min_updates",
             "must be in [2, 300]");
  check.InRange("motion_compensation/prediction_lead", mc.prediction_lead, 0.0, 0.5);
  check.InRange("motion_compensation/cut_tolerance", mc.cut_tolerance, 1e-5, 0.05);
  check.Rule(mc.cut_settle_cycles >= 1 && mc.cut_settle_cycles <= 100,
             "motion_compensation/cut_settle_cycles", "must be in [1, 100]");
  check.InRange("motion_compensation/max_follow_time", mc.max_follow_time, 0.0, 2.0);
  check.InRange("motion_compensation/cut_closing_time", mc.cut_closing_time, 0.0, 0.5);

  check.InRange("safety/min_confidence", p.min_confidence, 0.0, 1.0);
  check.Rule(p.lost_after_frames >= 1, "safety/lost_after_frames", "must be >= 1");
  check.Positive("safety/lost_timeout", p.lost_timeout);
  check.Positive("safety/stale_timeout", p.stale_timeout);
  check.Positive("safety/fault_timeout", p.fault_timeout);
  check.Rule(p.fault_timeout >= p.stale_timeout, "safety/fault_timeout",
             "must be >= safety/stale_timeout");
  check.Positive("safety/run_timeout", p.run_timeout);
  check.NonNegative("safety/depth_memory", p.depth_memory);
  check.Positive("safety/depth_timeout", p.depth_timeout);
  check.Rule(p.max_ik_failures >= 1, "safety/max_ik_failures", "must be >= 1");
  check.InRange("safety/max_joint_step", p.max_joint_step, 1e-4, 0.5);
  check.Rule(p.holds_after_run >= 0 && p.holds_after_run <= 100, "output/holds_after_run",
             "must be in [0, 100]");
  check.NonNegative("motion/max_joint_velocity", p.joint_motion.max_velocity);
  check.NonNegative("motion/max_joint_acceleration", p.joint_motion.max_acceleration);

  check.Rule(p.paper_ik.max_iterations >= 1 && p.paper_ik.max_iterations <= 100000,
             "ik/max_iterations", "must be in [1, 100000]");
  check.Positive("ik/position_tolerance", p.paper_ik.position_tolerance);
  check.Positive("ik/rotation_tolerance", p.paper_ik.rotation_tolerance);
  check.NonNegative("ik/damping", p.paper_ik.damping);
  check.InRange("ik/max_joint_step", p.paper_ik.max_joint_step, 1e-4, 1.0);
  check.InRange("ik/max_wrist_step", p.paper_ik.max_wrist_step, 1e-4, 1.0);
  check.NonNegative("ik/timeout", p.ik_timeout);  // 0: no watchdog
  check.Rule(p.ik_timeout < p.control_period, "ik/timeout", "must be < control_period");

  const CutOrientationParams& o = p.orientation;
  check.Rule(!o.enabled || p.control_law == IbvsLaw::kName, "orientation/enabled",
             "needs control_law ibvs (the law with the theta-u feature)");
  check.Rule(!o.blade_frame.empty(), "orientation/blade_frame", "must not be empty");
  check.InRange("orientation/cut_angle", o.cut_angle, -1.2, 1.2);
  check.Positive("orientation/estimate_min_depth", o.estimate_min_depth);
  check.Rule(o.estimate_max_depth > o.estimate_min_depth, "orientation/estimate_max_depth",
             "must be > orientation/estimate_min_depth");
  check.Rule(o.axis_samples >= 1 && o.axis_samples <= 1000, "orientation/axis_samples",
             "must be in [1, 1000]");
  check.Rule(o.min_axis_samples >= 1 && o.min_axis_samples <= o.axis_samples,
             "orientation/min_axis_samples", "must be in [1, orientation/axis_samples]");
  check.InRange("orientation/tolerance", o.tolerance, 1e-4, 0.5);
  check.InRange("orientation/neighbourhood_radius", o.axis.neighbourhood_radius, 0.005, 0.2);
  check.NonNegative("orientation/self_view_depth", o.axis.self_view_depth);
  check.InRange("orientation/depth_continuity", o.axis.depth_continuity, 1e-4, 0.1);
  check.Rule(o.axis.max_samples_per_side >= 5 && o.axis.max_samples_per_side <= 400,
             "orientation/max_samples_per_side", "must be in [5, 400]");
  check.Rule(o.axis.min_points >= 5, "orientation/min_points", "must be >= 5");
  check.Rule(o.axis.min_elongation >= 1.0, "orientation/min_elongation", "must be >= 1");

  check.Rule(!p.base_frame.empty(), "frames/base", "must not be empty");
  check.Rule(!p.camera_frame.empty(), "frames/camera", "must not be empty");
  check.Rule(p.depth_buffer_size >= 1 && p.depth_buffer_size <= 100, "input/depth_buffer_size",
             "must be in [1, 100]");
  check.InRange("input/depth_stamp_tolerance", p.depth_stamp_tolerance, 0.0, 0.1);
  check.InRange("input/depth_unit", p.depth_unit, 1e-6, 1.0);
  check.InRange("input/depth_wait", p.depth_wait, 0.0, 0.5);
  return check.errors();
}

namespace {

// The law and its stop (control_law, ..., stop/, paper/, ibvs/).
void ReadControl(pruning_description::ParamReader* r, ServoParams* p) {
  r->Get("control_law", &p->control_law);  // checked against the registry by validation
  r->Get("control_period", &p->control_period);
  r->Get("stop_depth", &p->stop_depth);
  r->Get("stop_depth_tolerance", &p->stop_depth_tolerance);
  r->Get("stop/compensate_branch_radius", &p->compensate_branch_radius);
  r->Get("align_before_approach", &p->align_before_approach);
  r->Get("align_threshold_px", &p->align_threshold_px);
  r->Get("realign_threshold_px", &p->realign_threshold_px);
  r->Get("reach_pixel_tolerance_px", &p->reach_pixel_tolerance_px);
  r->Get("reach_settle_cycles", &p->reach_settle_cycles);
  r->Get("reference_resync_distance", &p->reference_resync_distance);
  r->Get("paper/gain_lateral", &p->paper.gain_lateral);
  r->Get("paper/gain_vertical", &p->paper.gain_vertical);
  r->Get("paper/forward_step", &p->paper.forward_step);
  r->Get("paper/max_lateral_step", &p->paper.max_lateral_step);
  r->Get("paper/land_on_stop_depth", &p->paper.land_on_stop_depth);
  r->Get("ibvs/gain_at_zero", &p->ibvs.gain_at_zero);
  r->Get("ibvs/gain_at_infinity", &p->ibvs.gain_at_infinity);
  r->Get("ibvs/gain_slope_at_zero", &p->ibvs.gain_slope_at_zero);
  r->Get("ibvs/max_linear_velocity", &p->ibvs.max_linear_velocity);
  r->Get("ibvs/max_align_velocity", &p->ibvs.max_align_velocity);
  r->Get("ibvs/max_angular_velocity", &p->ibvs.max_angular_velocity);
  r->Get("ibvs/translation_only", &p->ibvs.translation_only);
  r->GetEnum("ibvs/interaction", &ParseInteractionMatrixType, "current | desired | mean",
             &p->ibvs.interaction);
  TargetMotionParams& mc = p->motion_compensation;
  r->Get("motion_compensation/enabled", &mc.enabled);
  r->Get("motion_compensation/acceleration_noise", &mc.acceleration_noise);
  r->Get("motion_compensation/pixel_noise", &mc.pixel_noise);
  r->Get("motion_compensation/depth_noise_at_1m", &mc.depth_noise_at_1m);
  r->Get("motion_compensation/min_depth_noise", &mc.min_depth_noise);
  r->Get("motion_compensation/jump_distance", &mc.jump_distance);
  r->Get("motion_compensation/max_gap", &mc.max_gap);
  r->Get("motion_compensation/min_updates", &mc.min_updates);
  r->Get("motion_compensation/prediction_lead", &mc.prediction_lead);
  r->Get("motion_compensation/cut_tolerance", &mc.cut_tolerance);
  r->Get("motion_compensation/cut_settle_cycles", &mc.cut_settle_cycles);
  r->Get("motion_compensation/max_follow_time", &mc.max_follow_time);
  r->Get("motion_compensation/cut_closing_time", &mc.cut_closing_time);
  CutOrientationParams& o = p->orientation;
  r->Get("orientation/enabled", &o.enabled);
  r->Get("orientation/blade_frame", &o.blade_frame);
  r->Get("orientation/cut_angle", &o.cut_angle);
  r->Get("orientation/estimate_min_depth", &o.estimate_min_depth);
  r->Get("orientation/estimate_max_depth", &o.estimate_max_depth);
  r->Get("orientation/axis_samples", &o.axis_samples);
  r->Get("orientation/min_axis_samples", &o.min_axis_samples);
  r->Get("orientation/tolerance", &o.tolerance);
  r->Get("orientation/neighbourhood_radius", &o.axis.neighbourhood_radius);
  r->Get("orientation/self_view_depth", &o.axis.self_view_depth);
  r->Get("orientation/depth_continuity", &o.axis.depth_continuity);
  r->Get("orientation/max_samples_per_side", &o.axis.max_samples_per_side);
  r->Get("orientation/min_points", &o.axis.min_points);
  r->Get("orientation/min_elongation", &o.axis.min_elongation);
}

// The robust depth and the safety checks (depth/, safety/, output/).
void ReadDepthAndSafety(pruning_description::ParamReader* r, ServoParams* p) {
  r->Get("depth/window_half_size", &p->depth.window_half_size);
  r->Get("depth/min_z", &p->depth.min_z);
  r->Get("depth/max_z", &p->depth.max_z);
  r->Get("depth/min_valid_fraction", &p->depth.min_valid_fraction);
  r->Get("depth/branch_depth_band", &p->depth.branch_depth_band);
  r->Get("depth/max_branch_radius", &p->depth.max_branch_radius);
  r->Get("depth/branch_max_z", &p->depth.branch_max_z);
  r->Get("depth/branch_samples", &p->depth.branch_samples);
  r->Get("safety/min_confidence", &p->min_confidence);
  r->Get("safety/lost_after_frames", &p->lost_after_frames);
  r->Get("safety/lost_timeout", &p->lost_timeout);
  r->Get("safety/stale_timeout", &p->stale_timeout);
  r->Get("safety/fault_timeout", &p->fault_timeout);
  r->Get("safety/run_timeout", &p->run_timeout);
  r->Get("safety/depth_memory", &p->depth_memory);
  r->Get("safety/depth_timeout", &p->depth_timeout);
  r->Get("safety/max_ik_failures", &p->max_ik_failures);
  r->Get("safety/max_joint_step", &p->max_joint_step);
  r->Get("output/holds_after_run", &p->holds_after_run);
}

// The IK, the joint motion, the frames and the inputs (ik/, motion/, frames/, input/).
void ReadIkAndInputs(pruning_description::ParamReader* r, ServoParams* p) {
  r->GetEnum("ik/solver", &ParseIkSolver, "paper | fast", &p->ik_solver);
  r->GetEnum("ik/jacobian", &ParseJacobianType, "finite_difference | analytic",
             &p->paper_ik.jacobian);
  r->Get("ik/max_iterations", &p->paper_ik.max_iterations);
  r->Get("ik/position_tolerance", &p->paper_ik.position_tolerance);
  r->Get("ik/rotation_tolerance", &p->paper_ik.rotation_tolerance);
  r->Get("ik/damping", &p->paper_ik.damping);
  r->Get("ik/max_joint_step", &p->paper_ik.max_joint_step);
  r->Get("ik/max_wrist_step", &p->paper_ik.max_wrist_step);
  r->Get("ik/predictor_step", &p->paper_ik.predictor_step);
  r->Get("motion/max_joint_velocity", &p->joint_motion.max_velocity);
  r->Get("motion/max_joint_acceleration", &p->joint_motion.max_acceleration);
  r->Get("ik/timeout", &p->ik_timeout);
  r->Get("frames/base", &p->base_frame);
  r->Get("frames/camera", &p->camera_frame);
  r->Get("input/depth_buffer_size", &p->depth_buffer_size);
  r->Get("input/depth_stamp_tolerance", &p->depth_stamp_tolerance);
  r->Get("input/depth_unit", &p->depth_unit);
  r->Get("input/depth_wait", &p->depth_wait);
}

}  // namespace

void ReadServoParams(pruning_description::ParamReader* r, ServoParams* p) {
  ReadControl(r, p);
  ReadDepthAndSafety(r, p);
  ReadIkAndInputs(r, p);
  r->RefuseUnknownKeys();
  r->AddChecks(ValidateServoParams(*p));
}

}  // namespace pruning_visp_servo
