#include "pruning_visp_servo/control_law.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <visp3/core/vpCameraParameters.h>
#include <visp3/core/vpExponentialMap.h>
#include <visp3/core/vpImagePoint.h>
#include <visp3/robot/vpRobot.h>
#include <visp3/visual_features/vpFeatureBuilder.h>
#include <visp3/visual_features/vpFeatureDepth.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/visual_features/vpFeatureThetaU.h>
#include <visp3/vs/vpAdaptiveGain.h>
#include <visp3/vs/vpServo.h>

#include "pruning_visp_servo/visp_eigen.h"

namespace pruning_visp_servo {

bool ParseInteractionMatrixType(const std::string& name, InteractionMatrixType* type) {
  if (name == "current") {
    *type = InteractionMatrixType::kCurrent;
  } else if (name == "desired") {
    *type = InteractionMatrixType::kDesired;
  } else if (name == "mean") {
    *type = InteractionMatrixType::kMean;
  } else {
    return false;
  }
  return true;
}

Eigen::Isometry3d IntegrateTwist(const Vector6d& twist, double dt) {
  vpColVector v(6);
  for (int i = 0; i < 6; ++i) v[i] = twist[i];
  return FromVisp(vpExponentialMap::direct(v, dt));
}

LawOutput PaperLaw::Compute(const LawInput& input) {
  double forward = 0.0;
  if (input.advance && input.depth_valid) {
    forward = params_.forward_step;
    if (params_.land_on_stop_depth) {
      forward = std::min(forward, std::max(0.0, input.depth - input.stop_depth));
    }
  }
  LawOutput out;
  out.step = StepFor(input.error_u, input.error_v, forward, input.dt, input.target_velocity);
  return out;
}

CameraStep PaperLaw::StepFor(double error_u, double error_v, double forward_step, double dt,
                             const Eigen::Vector3d& target_velocity) const {
  const double limit = params_.max_lateral_step;
  // Optical x (right): a target right of the centre (e_u < 0) moves the camera right (+x).
  const double step_x = std::clamp(-params_.gain_lateral * error_u, -limit, limit);
  // Optical y (down): a target below the centre (e_v < 0) moves the camera down (+y).
  const double step_y = std::clamp(-params_.gain_vertical * error_v, -limit, limit);
  // Optical z (forward): toward the target, never backward.
  const double step_z = std::clamp(forward_step, 0.0, params_.forward_step);
  CameraStep step;
  step.cMcnext.translation() << step_x, step_y, step_z;  // orientation held: R = I
  // A moving target: its travel over the period on top (zero for a still one).
  if (target_velocity != Eigen::Vector3d::Zero()) {
    step.cMcnext.translation() += target_velocity * dt;
  }
  if (dt > 0.0) step.twist.head<3>() = step.cMcnext.translation() / dt;
  return step;
}

struct IbvsLaw::Task {
  vpServo servo;   // approaching: point + depth features, vz free
  vpServo align;   // aligning: the point feature only, vz masked (see Compute)
  vpServo orient;  // approaching toward a desired rotation: point + depth + theta-u, 6 DoF
  vpFeaturePoint point;
  vpFeaturePoint point_desired;
  vpFeatureDepth depth;
  vpFeatureDepth depth_desired;
  vpFeatureThetaU rotation{vpFeatureThetaU::cdRc};  // theta-u of c*Rc; s* = 0 (the default)
  vpCameraParameters camera;
};

void IbvsLaw::SetDesiredDepth(double desired_depth) {
  if (!(desired_depth > 0.0)) throw std::invalid_argument("IbvsLaw: desired depth must be > 0");
  desired_depth_ = desired_depth;
  task_->point_desired.buildFrom(0.0, 0.0, desired_depth);
  task_->depth_desired.buildFrom(0.0, 0.0, desired_depth, 0.0);
}

IbvsLaw::IbvsLaw(const IbvsParams& params, const CameraIntrinsics& intrinsics, double desired_depth,
                 double depth_memory)
    : task_(new Task()),
      params_(params),
      intrinsics_(intrinsics),
      desired_depth_(desired_depth),
      depth_memory_(depth_memory) {
  if (!intrinsics.Valid()) throw std::invalid_argument("IbvsLaw: invalid camera intrinsics");
  task_->camera.initPersProjWithoutDistortion(intrinsics.fx, intrinsics.fy, intrinsics.cx,
                                              intrinsics.cy);
  SetDesiredDepth(desired_depth);
  task_->point.buildFrom(0.0, 0.0, desired_depth);
  task_->depth.buildFrom(0.0, 0.0, desired_depth, 0.0);
  for (vpServo* servo : {&task_->servo, &task_->align, &task_->orient}) {
    servo->setServo(vpServo::EYEINHAND_CAMERA);
    switch (params_.interaction) {
      case InteractionMatrixType::kCurrent:
        servo->setInteractionMatrixType(vpServo::CURRENT);
        break;
      case InteractionMatrixType::kDesired:
        servo->setInteractionMatrixType(vpServo::DESIRED);
        break;
      case InteractionMatrixType::kMean:
        servo->setInteractionMatrixType(vpServo::MEAN);
        break;
    }
    servo->setLambda(
        vpAdaptiveGain(params_.gain_at_zero, params_.gain_at_infinity, params_.gain_slope_at_zero));
    servo->addFeature(task_->point, task_->point_desired);
  }
  task_->servo.addFeature(task_->depth, task_->depth_desired);
  task_->orient.addFeature(task_->depth, task_->depth_desired);
  task_->orient.addFeature(task_->rotation);
  vpColVector dof(6, 1.0);
  if (params_.translation_only) dof[3] = dof[4] = dof[5] = 0.0;
  if (params_.translation_only) task_->servo.setCameraDoF(dof);
  // Aligning moves in the image plane only. Zeroing vz after solving the full task instead
  // would leave vx, vy with the coupling term x vz of a vz never sent, and the saturation of
  // that large vz would scale them down several times (a slow, skewed alignment).
  dof[2] = 0.0;
  task_->align.setCameraDoF(dof);
}

IbvsLaw::~IbvsLaw() {
  task_->servo.kill();
  task_->align.kill();
  task_->orient.kill();
}

LawOutput IbvsLaw::Compute(const LawInput& input) {
  LawOutput out;
  double depth = input.depth;
  if (!input.depth_valid) {
    // A depth hole for a few frames (the shear, a leaf edge): the last one for a while.
    if (input.last_valid_depth > 0.0 && input.last_valid_depth_age <= depth_memory_) {
      depth = input.last_valid_depth;
    } else {
      out.hold = true;
      out.hold_reason = "ibvs: no valid depth at the target yet (holding)";
      return out;
    }
  }
  SetDesiredDepth(input.stop_depth);
  const Eigen::Matrix3d* cdRc = input.desired_rotation ? &*input.desired_rotation : nullptr;
  out.step = StepFor(input.u, input.v, depth, input.advance, input.dt, input.target_velocity, cdRc);
  out.hold_orientation = params_.translation_only && !(input.advance && cdRc);
  return out;
}

CameraStep IbvsLaw::StepFor(double u, double v, double depth, bool advance, double dt,
                            const Eigen::Vector3d& target_velocity, const Eigen::Matrix3d* cdRc) {
  if (!(depth > 0.0) || !std::isfinite(u) || !std::isfinite(v) || !(dt > 0.0)) {
    throw std::invalid_argument("IbvsLaw::StepFor: needs finite u, v and depth, dt > 0");
  }
  // Pixel -> normalised coordinates (vpImagePoint takes row, column).
  vpFeatureBuilder::create(task_->point, task_->camera, vpImagePoint(v, u));
  task_->point.set_Z(depth);
  const double x = task_->point.get_x(), y = task_->point.get_y();
  task_->depth.buildFrom(x, y, depth, std::log(depth / desired_depth_));
  const bool orient = advance && cdRc != nullptr;
  if (orient) task_->rotation.buildFrom(ToVisp(Eigen::Isometry3d(*cdRc)));
  vpServo& servo = orient ? task_->orient : advance ? task_->servo : task_->align;
  const vpColVector v_c = servo.computeControlLaw();
  const vpColVector error = servo.getError();
  last_error_ << error[0], error[1], std::log(depth / desired_depth_);

  vpColVector v_max(6);
  for (int i = 0; i < 3; ++i) {
    v_max[i] = advance ? params_.max_linear_velocity : params_.max_align_velocity;
    v_max[i + 3] = params_.max_angular_velocity;
  }
  const vpColVector v_sat = vpRobot::saturateVelocities(v_c, v_max);
  CameraStep step;
  for (int i = 0; i < 6; ++i) step.twist[i] = v_sat[i];
  // A moving target: v = -lambda L+ e + V, the target's velocity V added (zero for a still
  // one), each component within the same saturation; aligning and the Z* limit then hold
  // relative to the target.
  // (The plain law's path is left bit for bit as it was.)
  if (target_velocity != Eigen::Vector3d::Zero()) {
    for (int i = 0; i < 2; ++i) {
      step.twist[i] = std::clamp(step.twist[i] + target_velocity[i], -v_max[i], v_max[i]);
    }
  }
  if (!advance) {
    step.twist[2] = target_velocity[2];
  } else {
    // Never bring the target closer than Z*: the optical-z travel is at most Z - Z*.
    step.twist[2] = std::min(step.twist[2] + target_velocity[2],
                             target_velocity[2] + std::max(0.0, depth - desired_depth_) / dt);
  }
  step.cMcnext = IntegrateTwist(step.twist, dt);
  return step;
}

}  // namespace pruning_visp_servo
