// The servo core end to end on the real arm model: a kinematic arm (it reaches every command)
// carrying the camera, a static 3D target, synthetic depth. Signs, state machine, stop.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

#include <gtest/gtest.h>

#include "cylinder_depth.h"
#include "pruning_visp_servo/servo_controller.h"

namespace pruning_visp_servo {
namespace {

constexpr double kDt = 1.0 / 30;
constexpr uint32_t kTargetId = 7;

class ServoControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    arm_ =
        ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link", "camera_color_optical_frame");
    q0_ << 0.0, -1.2, 1.5, -1.9, -1.57, 0.0;
    intrinsics_ = D435();
  }

  std::unique_ptr<ServoController> Started(ServoParams params, const std::string& law,
                                           double now = 0.0) {
    // The IK's wall-clock budget as large as validation allows (< one control period): the
    // results must not depend on how loaded the machine is.
    params.ik_timeout = 0.99 * params.control_period;
    auto controller = std::make_unique<ServoController>(arm_, params);
    std::string message;
    EXPECT_TRUE(controller->Start(kTargetId, law, intrinsics_, now, &message)) << message;
    return controller;
  }

  // A target given in the camera frame at q0, expressed in base_link.
  Eigen::Vector3d TargetAhead(double x, double y, double z) const {
    return arm_->Fk(q0_) * Eigen::Vector3d(x, y, z);
  }

  // The frame a camera at joints q sees of target bP at time t (depth: a plane at its Z).
  CycleInput Frame(const Eigen::Vector3d& bP, const Vector6d& q, double t) {
    const Eigen::Vector3d cP = arm_->Fk(q).inverse() * bP;
    depth_.stamp = t;
    depth_.width = intrinsics_.width;
    depth_.height = intrinsics_.height;
    depth_.depth_m.assign(static_cast<size_t>(depth_.width) * depth_.height,
                          static_cast<float>(cP.z()));
    CycleInput input;
    input.stamp = input.now = input.joints_stamp = t;
    TargetObservation target;
    target.u = intrinsics_.cx + intrinsics_.fx * cP.x() / cP.z();
    target.v = intrinsics_.cy + intrinsics_.fy * cP.y() / cP.z();
    target.visible = true;
    target.confidence = 0.9;
    input.target = target;
    input.have_joints = true;
    input.q = q;
    input.depth = &depth_;
    return input;
  }

  // Frame() with the depth image of a branch (cylinder of radius branch_radius_ along
  // bAxis_) whose axis passes through bP (or bAxisPoint_ when set), when branch_radius_ > 0.
  CycleInput BranchFrame(const Eigen::Vector3d& bP, const Vector6d& q, double t) {
    CycleInput input = Frame(bP, q, t);
    if (branch_radius_ > 0.0) {
      const Eigen::Isometry3d cMb = arm_->Fk(q).inverse();
      RenderCylinder(intrinsics_, cMb * (bAxisPoint_ ? *bAxisPoint_ : bP), cMb.linear() * bAxis_,
                     branch_radius_, 2.0f, &depth_);
    }
    return input;
  }

  // Puts the branch's axis one radius behind bP as the camera at q0 sees it: bP is then the
  // surface point facing the camera (the simulator's pruning points).
  void BranchBehind(const Eigen::Vector3d& bP) {
    const Eigen::Vector3d ray = bP - arm_->Fk(q0_).translation();
    const Eigen::Vector3d away = (ray - ray.dot(bAxis_) * bAxis_).normalized();
    bAxisPoint_ = bP + branch_radius_ * away;
  }

  // Runs the loop with a perfect arm until REACHED / FAULT or max_cycles.
  CycleOutput RunToStop(ServoController* controller, const Eigen::Vector3d& bP, int max_cycles,
                        Vector6d* q) {
    *q = q0_;
    CycleOutput output;
    for (int cycle = 0; cycle < max_cycles; ++cycle) {
      output = controller->Step(BranchFrame(bP, *q, cycle * kDt));
      if (output.moved) *q = output.q_command;
      if (output.phase == Phase::kReached || output.phase == Phase::kFault) break;
    }
    return output;
  }

  Eigen::Vector3d CameraStep(const Vector6d& from, const Vector6d& to) const {
    return (arm_->Fk(from).inverse() * arm_->Fk(to)).translation();
  }

  std::shared_ptr<const ArmKinematics> arm_;
  Vector6d q0_;
  CameraIntrinsics intrinsics_;
  DepthImage depth_;
  double branch_radius_ = 0.0;  // > 0: RunToStop sees a branch, not a plane
  Eigen::Vector3d bAxis_ = Eigen::Vector3d::UnitX();
  std::optional<Eigen::Vector3d> bAxisPoint_;  // set: the branch's axis passes here, not at bP
};

TEST_F(ServoControllerTest, TargetRightAndBelowMovesTheCameraRightAndDown) {
  for (const std::string law : {PaperLaw::kName, IbvsLaw::kName}) {
    auto controller = Started(ServoParams(), law);
    // 0.1 m right and 0.06 m below the axis at 0.5 m: about (443, 314) px.
    const CycleOutput out = controller->Step(Frame(TargetAhead(0.1, 0.06, 0.5), q0_, 0.0));
    ASSERT_TRUE(out.moved) << law << ": " << out.reason;
    EXPECT_EQ(out.phase, Phase::kAligning);
    EXPECT_LT(out.error_u, 0.0);
    EXPECT_LT(out.error_v, 0.0);
    const Eigen::Vector3d step = CameraStep(q0_, out.q_command);
    EXPECT_GT(step.x(), 0.5e-3) << law << ": camera must move right";
    EXPECT_GT(step.y(), 0.3e-3) << law << ": camera must move down";
    EXPECT_NEAR(step.z(), 0.0, 2e-4) << law << ": no advance while aligning";
    // Mirror: left and above.
    auto mirror = Started(ServoParams(), law);
    const CycleOutput back = mirror->Step(Frame(TargetAhead(-0.1, -0.06, 0.5), q0_, 0.0));
    ASSERT_TRUE(back.moved);
    const Eigen::Vector3d back_step = CameraStep(q0_, back.q_command);
    EXPECT_LT(back_step.x(), -0.5e-3);
    EXPECT_LT(back_step.y(), -0.3e-3);
  }
}

TEST_F(ServoControllerTest, PaperLawReachesTheStopDepthWithTheTargetCentred) {
  ServoParams params;
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.07, -0.05, 0.45);
  Vector6d q;
  const CycleOutput out = RunToStop(controller.get(), bP, 600, &q);
  ASSERT_EQ(out.phase, Phase::kReached) << out.reason;
  const Eigen::Vector3d cP = arm_->Fk(q).inverse() * bP;
  EXPECT_NEAR(cP.z(), params.stop_depth, params.stop_depth_tolerance + 1e-4);
  EXPECT_LT(out.pixel_error, 20.0);
  // Once REACHED, every further frame is a hold.
  const CycleOutput after = controller->Step(Frame(bP, q, 30.0));
  EXPECT_FALSE(after.moved);
  EXPECT_EQ(after.command, CommandKind::kHold);  // braking to the last move's planned stop
  EXPECT_LT((after.q_stop - q).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_EQ(after.phase, Phase::kReached);
}

TEST_F(ServoControllerTest, PaperStopWithoutLandingPassesTheStopDepthByLessThanOneStep) {
  // The paper's stop: full forward steps until the depth check. Without the align phase the
  // camera advances from the first cycle. Over several start depths the overshoot is spread
  // over [0, forward_step); with landing every run ends at the stop depth.
  double largest_overshoot = 0.0;
  for (double start_depth : {0.4501, 0.4507, 0.4513, 0.4519}) {
    for (bool land : {true, false}) {
      ServoParams params;
      params.align_before_approach = false;
      params.paper.land_on_stop_depth = land;
      params.paper.forward_step = 0.002;
      auto controller = Started(params, PaperLaw::kName);
      const Eigen::Vector3d bP = TargetAhead(0.0, 0.0, start_depth);
      Vector6d q;
      const CycleOutput out = RunToStop(controller.get(), bP, 600, &q);
      ASSERT_EQ(out.phase, Phase::kReached) << out.reason;
      const double depth = (arm_->Fk(q).inverse() * bP).z();
      if (land) {
        EXPECT_NEAR(depth, params.stop_depth, params.stop_depth_tolerance + 1e-4);
      } else {
        const double overshoot = params.stop_depth + params.stop_depth_tolerance - depth;
        EXPECT_GE(overshoot, -1e-4) << "start depth " << start_depth;
        EXPECT_LT(overshoot, params.paper.forward_step + 1e-4) << "start depth " << start_depth;
        largest_overshoot = std::max(largest_overshoot, overshoot);
      }
    }
  }
  EXPECT_GT(largest_overshoot, 1e-3) << "without landing some run must pass the stop depth";
}

TEST_F(ServoControllerTest, IbvsReachesZStarWithSubPixelErrorAndTheTcpOnTheTarget) {
  ServoParams params;
  params.control_law = IbvsLaw::kName;
  params.reach_pixel_tolerance_px = 0.5;
  params.reach_settle_cycles = 1000;  // only the pixel criterion may end the run here
  params.paper_ik.jacobian = JacobianType::kAnalytic;
  auto controller = Started(params, IbvsLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(-0.08, 0.06, 0.55);
  Vector6d q;
  const CycleOutput out = RunToStop(controller.get(), bP, 900, &q);
  ASSERT_EQ(out.phase, Phase::kReached) << out.reason;
  const Eigen::Vector3d cP = arm_->Fk(q).inverse() * bP;
  const double u = intrinsics_.cx + intrinsics_.fx * cP.x() / cP.z();
  const double v = intrinsics_.cy + intrinsics_.fy * cP.y() / cP.z();
  EXPECT_LT(std::hypot(u - intrinsics_.cx, v - intrinsics_.cy), 0.5);
  EXPECT_NEAR(cP.z(), params.stop_depth, params.stop_depth_tolerance + 1e-4);
  // pruner_tcp is 0.20 m along optical z: centred at the stop depth = TCP on the target.
  const Eigen::Vector3d tcp_error = cP - Eigen::Vector3d(0.0, 0.0, 0.20);
  EXPECT_LT(tcp_error.norm(), 3e-3);
}

// A branch point swaying 1 cm at 0.5 Hz (sideways and in depth) seen with a camera latency of
// two frames: the plain law's arm, at rest after the stop, is as far off as the sway takes
// the point; with motion compensation the arm follows it and the cut lands on it.
struct SwayRun {
  CycleOutput stop;            // the first REACHED cycle
  double stop_time = NAN;      // its clock [s]
  double cut_decided = NAN;    // the cut stamp the servo states [s]
  double at_cut = NAN;         // |pruner_tcp - target| at the cut (compensated) [m]
  double worst_at_rest = 0.0;  // largest |pruner_tcp - target| over 2 s after the stop [m]
};

TEST_F(ServoControllerTest, MotionCompensationFollowsASwayingTargetAndCutsOnIt) {
  const Eigen::Vector3d rest = TargetAhead(0.04, -0.03, 0.45);
  const Eigen::Vector3d sway =
      arm_->Fk(q0_).linear() * Eigen::Vector3d(0.01, 0.0, 0.006);  // camera x and z at q0
  const double w = 2.0 * M_PI * 0.5;
  const auto target_at = [&](double t) -> Eigen::Vector3d { return rest + std::sin(w * t) * sway; };
  constexpr int kLatencyFrames = 2;
  const auto run = [&](bool compensate) {
    ServoParams params;
    params.control_law = IbvsLaw::kName;
    params.motion_compensation.enabled = compensate;
    auto controller = Started(params, IbvsLaw::kName);
    std::vector<Vector6d> q_at{q0_};  // the arm at each cycle's time
    SwayRun result;
    double& stop_time = result.stop_time;
    for (int cycle = 0; cycle < 900; ++cycle) {
      const double now = cycle * kDt;
      const int seen = std::max(0, cycle - kLatencyFrames);  // the image's capture
      CycleInput input = Frame(target_at(seen * kDt), q_at[seen], seen * kDt);
      input.now = input.joints_stamp = now;
      input.q = q_at.back();
      input.have_joints_at_image = true;
      input.q_at_image = q_at[seen];
      const CycleOutput out = controller->Step(input);
      q_at.push_back(out.moved ? out.q_command : q_at.back());  // a kinematic arm
      const Eigen::Vector3d tcp = arm_->Fk(q_at.back()) * Eigen::Vector3d(0.0, 0.0, 0.20);
      const double t_next = now + kDt;
      if (out.phase == Phase::kReached && std::isnan(stop_time)) {
        result.stop = out;
        stop_time = now;
      }
      if (std::isfinite(out.cut_stamp)) result.cut_decided = out.cut_stamp;
      if (std::isfinite(out.cut_stamp) && std::isnan(result.at_cut) && t_next >= out.cut_stamp) {
        result.at_cut = (tcp - target_at(t_next)).norm();
      }
      if (std::isfinite(stop_time)) {
        result.worst_at_rest = std::max(result.worst_at_rest, (tcp - target_at(t_next)).norm());
        if (now > stop_time + 2.0) break;
      }
      if (out.phase == Phase::kFault) break;
    }
    return result;
  };
  const SwayRun plain = run(false);
  ASSERT_EQ(plain.stop.phase, Phase::kReached) << plain.stop.reason;
  EXPECT_TRUE(std::isnan(plain.stop.cut_stamp)) << "no cut while following without compensation";
  EXPECT_TRUE(std::isnan(plain.at_cut));
  EXPECT_GT(plain.worst_at_rest, 0.008) << "the plain arm rests while the point sways on";

  const SwayRun followed = run(true);
  ASSERT_EQ(followed.stop.phase, Phase::kReached) << followed.stop.reason;
  std::printf(
      "plain: up to %.2f mm at rest; compensated: %.2f mm at the cut, %.3f s after the "
      "stop\n",
      1000 * plain.worst_at_rest, 1000 * followed.at_cut,
      followed.cut_decided - followed.stop_time);
  EXPECT_GE(followed.cut_decided - followed.stop_time,
            ServoParams().motion_compensation.cut_closing_time - 1e-9);
  EXPECT_TRUE(followed.stop.target_velocity.allFinite());
  ASSERT_TRUE(std::isfinite(followed.at_cut));
  EXPECT_LT(followed.at_cut, 0.0015) << "the cut lands on the moving point";
}

TEST_F(ServoControllerTest, JointStepsRampUpWithinTheAccelerationLimit) {
  ServoParams params;
  params.control_law = IbvsLaw::kName;
  params.align_before_approach = false;  // the full approach speed from the first cycle
  auto controller = Started(params, IbvsLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.05, 0.03, 0.6);
  const double max_change = params.joint_motion.max_acceleration * kDt * kDt;
  Vector6d q = q0_, previous_step = Vector6d::Zero();
  double largest_step = 0.0;
  int moved = 0;
  for (int cycle = 0; cycle < 40; ++cycle) {
    const CycleOutput out = controller->Step(Frame(bP, q, cycle * kDt));
    if (!out.moved) {           // a hold (e.g. the IK's wall-clock budget on a loaded machine):
      previous_step.setZero();  // the arm rests, and the ramp starts again from zero
      continue;
    }
    ++moved;
    const Vector6d step = out.q_command - q;
    EXPECT_LE((step - previous_step).cwiseAbs().maxCoeff(), max_change + 1e-9) << "cycle " << cycle;
    EXPECT_LE(step.cwiseAbs().maxCoeff(), params.joint_motion.max_velocity * kDt + 1e-9);
    if (moved == 1) {
      EXPECT_NEAR(step.cwiseAbs().maxCoeff(), max_change, 1e-9) << "the first step is scaled";
    }
    largest_step = std::max(largest_step, step.cwiseAbs().maxCoeff());
    previous_step = step;
    q = out.q_command;
  }
  EXPECT_GE(moved, 35);
  EXPECT_GT(largest_step, 2.0 * max_change) << "the arm did speed up";
}

// The pruning point is on the branch axis; the depth camera sees the surface one radius nearer.
TEST_F(ServoControllerTest, BranchRadiusCompensationPutsTheTcpOnTheAxis) {
  branch_radius_ = 0.008;
  const double tilt = 30.0 * M_PI / 180.0;  // the branch in the image at q0
  bAxis_ = arm_->Fk(q0_).linear() * Eigen::Vector3d(std::cos(tilt), std::sin(tilt), 0.0);
  const Eigen::Vector3d bP = TargetAhead(0.03, -0.02, 0.45);
  const Eigen::Vector3d cTcp(0.0, 0.0, 0.20);  // pruner_tcp in the optical frame
  for (const std::string law : {PaperLaw::kName, IbvsLaw::kName}) {
    for (const bool compensate : {true, false}) {
      ServoParams params;
      params.control_law = law;
      params.compensate_branch_radius = compensate;
      params.paper_ik.jacobian = JacobianType::kAnalytic;
      auto controller = Started(params, law);
      Vector6d q;
      const CycleOutput out = RunToStop(controller.get(), bP, 900, &q);
      ASSERT_EQ(out.phase, Phase::kReached) << law << ": " << out.reason;
      const Eigen::Vector3d tcp_error = arm_->Fk(q).inverse() * bP - cTcp;
      if (compensate) {
        EXPECT_LT(tcp_error.norm(), 2e-3) << law << ": " << tcp_error.transpose();
        EXPECT_NEAR(out.branch_radius, branch_radius_, 1e-3) << law;
        EXPECT_NE(out.reason.find("branch radius"), std::string::npos) << out.reason;
      } else {
        // One radius short: the surface, not the axis, is at stop_depth.
        EXPECT_NEAR(tcp_error.z(), branch_radius_, 1.5e-3) << law;
        EXPECT_TRUE(std::isnan(out.branch_radius));
        EXPECT_EQ(out.reason.find("branch radius"), std::string::npos) << out.reason;
      }
    }
  }
}

// Cut orientation: the 2 1/2 D law turns the blade plane onto the plane across the branch,
// whose axis the servo estimates from the depth image, and still lands the TCP on the target.
// Without orientation the blade stays where the start pose put it.
TEST_F(ServoControllerTest, CutOrientationTurnsTheBladeOntoTheCutPlaneAndKeepsTheTcpOnTarget) {
  branch_radius_ = 0.008;
  const Eigen::Vector3d bP = TargetAhead(0.03, -0.02, 0.5);
  const Eigen::Vector3d cTcp(0.0, 0.0, 0.20);
  const Eigen::Vector3d cBlade =
      arm_->FixedTransform("camera_color_optical_frame", "shear_blade").linear().col(2);
  struct Case {
    Eigen::Vector3d camera_axis;  // the branch as the start pose sees it
    double cut_angle;             // [rad]
  };
  // Across the image (the blade plane ~70 deg off), and into the view with a tilted cut.
  for (const Case& c : {Case{{1.0, 0.15, 0.3}, 0.0}, Case{{0.6, -0.3, 0.74}, 20.0 * M_PI / 180}}) {
    bAxis_ = arm_->Fk(q0_).linear() * c.camera_axis.normalized();
    BranchBehind(bP);
    const Eigen::Vector3d cut = CutPlaneNormal(bAxis_, Eigen::Vector3d::UnitZ(), c.cut_angle);
    const double start_angle = PlaneAngle(arm_->Fk(q0_).linear() * cBlade, cut);
    ASSERT_GT(start_angle, 0.5);  // a real turn is needed (> 28 deg)
    for (const bool enabled : {true, false}) {
      ServoParams params;
      params.control_law = IbvsLaw::kName;
      params.paper_ik.jacobian = JacobianType::kAnalytic;
      params.reach_settle_cycles = 300;
      params.orientation.enabled = enabled;
      params.orientation.cut_angle = c.cut_angle;
      auto controller = Started(params, IbvsLaw::kName);
      Vector6d q;
      const CycleOutput out = RunToStop(controller.get(), bP, 1500, &q);
      ASSERT_EQ(out.phase, Phase::kReached) << out.reason;
      const Eigen::Isometry3d baseMcamera = arm_->Fk(q);
      const double angle = PlaneAngle(baseMcamera.linear() * cBlade, cut);
      const Eigen::Vector3d tcp_error = baseMcamera.inverse() * bP - cTcp;
      EXPECT_LT(tcp_error.norm(), 2e-3) << tcp_error.transpose();
      if (enabled) {
        EXPECT_LT(angle, 1.0 * M_PI / 180) << "from " << start_angle << " rad; " << out.reason;
        EXPECT_NEAR(out.cut_plane_error, angle, 0.5 * M_PI / 180);  // what the servo believes
        EXPECT_NE(out.reason.find("off the cut plane"), std::string::npos) << out.reason;
        EXPECT_TRUE(arm_->WithinLimits(q));
      } else {
        EXPECT_NEAR(angle, start_angle, 1e-3);  // the orientation held, like the paper
        EXPECT_TRUE(std::isnan(out.cut_plane_error));
      }
    }
  }
}

TEST_F(ServoControllerTest, CutOrientationNeedsIbvsAndAKnownBladeFrame) {
  ServoParams params;
  params.orientation.enabled = true;  // with the paper law
  EXPECT_THROW(ServoController(arm_, params), std::invalid_argument);
  params.control_law = IbvsLaw::kName;
  params.orientation.blade_frame = "no_such_link";
  EXPECT_THROW(ServoController(arm_, params), std::invalid_argument);
  params.orientation.blade_frame = "shear_blade";
  EXPECT_NO_THROW(ServoController(arm_, params));
}

TEST_F(ServoControllerTest, FastIkGivesTheSameFirstCommand) {
  ServoParams paper_params;
  paper_params.paper_ik.jacobian = JacobianType::kAnalytic;
  ServoParams fast_params = paper_params;
  fast_params.ik_solver = IkSolverType::kFast;
  const Eigen::Vector3d bP = TargetAhead(0.05, 0.05, 0.5);
  const CycleOutput a = Started(paper_params, PaperLaw::kName)->Step(Frame(bP, q0_, 0));
  const CycleOutput b = Started(fast_params, PaperLaw::kName)->Step(Frame(bP, q0_, 0));
  ASSERT_TRUE(a.moved && b.moved);
  EXPECT_LT((CameraStep(q0_, a.q_command) - CameraStep(q0_, b.q_command)).norm(), 2e-4);
}

TEST_F(ServoControllerTest, InvisibleTargetHoldsAtOnceThenLostThenFault) {
  ServoParams params;
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.05, 0.0, 0.5);
  double t = 0.0;
  for (int frame = 1; frame <= params.lost_after_frames; ++frame, t += kDt) {
    CycleInput input = Frame(bP, q0_, t);
    input.target->visible = false;
    const CycleOutput out = controller->Step(input);
    EXPECT_FALSE(out.moved);
    EXPECT_EQ(out.command, CommandKind::kStop) << "nothing commanded yet: hold where the arm is";
    EXPECT_EQ(out.phase, frame < params.lost_after_frames ? Phase::kAligning : Phase::kLost);
  }
  // Seen again before the timeout: back to ALIGNING and moving.
  CycleOutput out = controller->Step(Frame(bP, q0_, t));
  EXPECT_EQ(out.phase, Phase::kAligning);
  EXPECT_TRUE(out.moved);
  // Low confidence counts as unseen; LOST longer than lost_timeout is a FAULT.
  for (t += kDt; t < 1.0 + params.lost_timeout + 0.2; t += kDt) {
    CycleInput input = Frame(bP, q0_, t);
    input.target->confidence = 0.1;
    out = controller->Step(input);
    EXPECT_FALSE(out.moved);
    if (out.phase == Phase::kFault) break;
  }
  EXPECT_EQ(out.phase, Phase::kFault) << out.reason;
  EXPECT_NE(out.reason.find("lost"), std::string::npos) << out.reason;
}

TEST_F(ServoControllerTest, MissingTargetIdOrBadPixelHolds) {
  auto controller = Started(ServoParams(), PaperLaw::kName);
  CycleInput input = Frame(TargetAhead(0.05, 0.0, 0.5), q0_, 0.0);
  input.target.reset();
  EXPECT_FALSE(controller->Step(input).moved);
  input = Frame(TargetAhead(0.05, 0.0, 0.5), q0_, kDt);
  input.target->u = NAN;
  EXPECT_FALSE(controller->Step(input).moved);
  input = Frame(TargetAhead(0.05, 0.0, 0.5), q0_, 2 * kDt);
  input.target->v = 480.0;
  EXPECT_FALSE(controller->Step(input).moved);
}

TEST_F(ServoControllerTest, StaleInputHoldsThenFaultsAfterTheTimeout) {
  ServoParams params;
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.05, 0.0, 0.5);
  // Tracked points older than stale_timeout: hold, phase unchanged.
  CycleInput input = Frame(bP, q0_, 0.0);
  input.now = 0.5;
  CycleOutput out = controller->Step(input);
  EXPECT_FALSE(out.moved);
  EXPECT_EQ(out.phase, Phase::kAligning);
  EXPECT_NE(out.reason.find("old"), std::string::npos) << out.reason;
  // A repeated (not fresh) estimate and joint states far from the image: hold.
  input = Frame(bP, q0_, 0.6);
  input.target->fresh = false;
  EXPECT_FALSE(controller->Step(input).moved);
  input = Frame(bP, q0_, 0.7);
  input.joints_stamp = 0.2;
  EXPECT_FALSE(controller->Step(input).moved);
  // Still stale past fault_timeout: FAULT, and it holds from then on.
  for (double t = 0.8; t < 0.5 + params.fault_timeout + 0.2; t += kDt) {
    input = Frame(bP, q0_, t);
    input.now = t + 1.0;
    out = controller->Step(input);
    EXPECT_FALSE(out.moved);
  }
  EXPECT_EQ(out.phase, Phase::kFault);
  out = controller->Step(Frame(bP, q0_, 5.0));
  EXPECT_FALSE(out.moved);
  EXPECT_EQ(out.phase, Phase::kFault);
}

TEST_F(ServoControllerTest, NoJointStatesGivesNoCommandAndNoMotion) {
  auto controller = Started(ServoParams(), PaperLaw::kName);
  CycleInput input = Frame(TargetAhead(0.05, 0.0, 0.5), q0_, 0.0);
  input.have_joints = false;
  const CycleOutput out = controller->Step(input);
  EXPECT_EQ(out.command, CommandKind::kStop);  // nothing commanded yet: hold where it is
  EXPECT_FALSE(out.moved);
}

TEST_F(ServoControllerTest, RunTimeoutAndWatchdogFault) {
  ServoParams params;
  params.run_timeout = 0.5;
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.2, 0.0, 0.5);
  CycleOutput out;
  for (double t = 0.0; t < 1.0; t += kDt) out = controller->Step(Frame(bP, q0_, t));
  EXPECT_EQ(out.phase, Phase::kFault);
  EXPECT_NE(out.reason.find("timeout"), std::string::npos);

  auto watched = Started(ServoParams(), PaperLaw::kName, 10.0);
  watched->Step(Frame(bP, q0_, 10.0));
  EXPECT_FALSE(watched->Watchdog(10.5));
  EXPECT_TRUE(watched->Watchdog(11.5));
  EXPECT_EQ(watched->phase(), Phase::kFault);
}

TEST_F(ServoControllerTest, InvalidDepthIsNotUsedForTheStopNorToAdvance) {
  ServoParams params;
  auto controller = Started(params, PaperLaw::kName);
  // Target centred (APPROACHING at once) but the depth image has no data.
  const Eigen::Vector3d bP = TargetAhead(0.0, 0.0, 0.21);
  CycleOutput out;
  for (int cycle = 0; cycle < 10; ++cycle) {
    CycleInput input = Frame(bP, q0_, cycle * kDt);
    depth_.depth_m.assign(depth_.depth_m.size(), 0.0f);
    out = controller->Step(input);
    EXPECT_NE(out.phase, Phase::kReached);
    EXPECT_TRUE(std::isnan(out.depth));
    if (out.moved) EXPECT_NEAR(CameraStep(q0_, out.q_command).z(), 0.0, 2e-4) << "no advance";
  }
  EXPECT_EQ(out.phase, Phase::kApproaching);
  // Without valid depth for depth_timeout: FAULT.
  for (double t = 10 * kDt; t < params.depth_timeout + 0.5; t += kDt) {
    CycleInput input = Frame(bP, q0_, t);
    depth_.depth_m.assign(depth_.depth_m.size(), 0.0f);
    out = controller->Step(input);
  }
  EXPECT_EQ(out.phase, Phase::kFault);
}

TEST_F(ServoControllerTest, WhereThePaperIterationFailsTheClosedFormTakesOver) {
  ServoParams params;
  params.paper_ik.max_iterations = 1;      // the paper's loop cannot converge in one iteration
  params.paper_ik.predictor_step = false;  // (the full steps would)
  auto controller = Started(params, PaperLaw::kName);
  const CycleOutput out = controller->Step(Frame(TargetAhead(0.1, 0.0, 0.5), q0_, 0.0));
  EXPECT_TRUE(out.moved) << out.reason;
  EXPECT_GE(out.ik_iterations, 1);  // the paper's failed iteration counts too
}

TEST_F(ServoControllerTest, IkFailureHoldsThenFaults) {
  ServoParams params;
  params.paper_ik.max_iterations = 1;
  params.paper_ik.predictor_step = false;
  params.max_joint_step = 1e-4;  // and the fallback's solution is refused as a jump
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  CycleOutput out;
  for (int cycle = 0; cycle < params.max_ik_failures; ++cycle) {
    out = controller->Step(Frame(bP, q0_, cycle * kDt));
    EXPECT_FALSE(out.moved);
    EXPECT_EQ(out.command, CommandKind::kStop);
  }
  EXPECT_EQ(out.phase, Phase::kFault);
  EXPECT_NE(out.reason.find("IK"), std::string::npos);
}

TEST_F(ServoControllerTest, NearASingularityTheStepIsShortenedBeforeTheIkFails) {
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  // With a tiny joint-step limit every shortened step is refused too; the reason gives the
  // jump of the shortest (1/8) step, so the full step needs about eight times that.
  ServoParams tiny;
  tiny.max_joint_step = 1e-4;  // the smallest the parameter check allows
  const CycleOutput refused = Started(tiny, PaperLaw::kName)->Step(Frame(bP, q0_, 0.0));
  ASSERT_FALSE(refused.moved);
  double eighth_jump = 0.0;
  ASSERT_EQ(std::sscanf(refused.reason.c_str(), "IK failed (holding): IK solution jumps %lf",
                        &eighth_jump),
            1)
      << refused.reason;
  const double full_jump = 8.0 * eighth_jump;
  // A limit between half and the whole of the full step's jump: the servo moves, shortened.
  ServoParams limited;
  limited.max_joint_step = 0.7 * full_jump;
  const CycleOutput shortened = Started(limited, PaperLaw::kName)->Step(Frame(bP, q0_, 0.0));
  EXPECT_TRUE(shortened.moved) << shortened.reason;
  const CycleOutput full = Started(ServoParams(), PaperLaw::kName)->Step(Frame(bP, q0_, 0.0));
  EXPECT_LT(shortened.twist.norm(), full.twist.norm());
  // Below an eighth of it, no shortening is enough: no command, the IK failure is reported.
  limited.max_joint_step = 0.1 * full_jump;
  const CycleOutput failed = Started(limited, PaperLaw::kName)->Step(Frame(bP, q0_, 0.0));
  EXPECT_FALSE(failed.moved);
  EXPECT_NE(failed.reason.find("jumps"), std::string::npos);
}

TEST_F(ServoControllerTest, IdleAndAbortHold) {
  ServoController controller(arm_, ServoParams());
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  CycleOutput out = controller.Step(Frame(bP, q0_, 0.0));
  EXPECT_EQ(out.phase, Phase::kIdle);
  EXPECT_FALSE(out.moved);
  EXPECT_EQ(out.command, CommandKind::kNone);  // outside a run the servo sends nothing
  std::string message;
  ASSERT_TRUE(controller.Start(kTargetId, std::nullopt, intrinsics_, 0.0, &message));
  const CycleOutput moved = controller.Step(Frame(bP, q0_, kDt));
  ASSERT_EQ(moved.command, CommandKind::kMove);
  // A run that ends by itself (here: FAULT) is followed by holds_after_run holds that brake
  // along the last move's path (never back to the measured joints), then nothing.
  ASSERT_TRUE(controller.Fault("test"));
  for (int k = 0; k < controller.params().holds_after_run; ++k) {
    out = controller.Step(Frame(bP, q0_, (2 + k) * kDt));
    EXPECT_EQ(out.phase, Phase::kFault);
    EXPECT_FALSE(out.moved);
    ASSERT_EQ(out.command, CommandKind::kHold);
    EXPECT_EQ(out.q_stop, moved.q_stop);
    EXPECT_GE(out.stop_after, kDt);
  }
  EXPECT_EQ(controller.Step(Frame(bP, q0_, 10 * kDt)).command, CommandKind::kNone);
  // An abort ends the commands at once: the caller takes the arm over.
  ASSERT_TRUE(controller.Start(kTargetId, std::nullopt, intrinsics_, 0.0, &message));
  ASSERT_EQ(controller.Step(Frame(bP, q0_, 11 * kDt)).command, CommandKind::kMove);
  controller.Abort("test");
  out = controller.Step(Frame(bP, q0_, 12 * kDt));
  EXPECT_EQ(out.phase, Phase::kIdle);
  EXPECT_EQ(out.command, CommandKind::kNone);
}

TEST_F(ServoControllerTest, CommandsChainFromTheLastCommandAndHonourSpeedScaling) {
  ServoParams params;
  params.joint_motion =
      JointMotionLimits{0.0, 0.0};  // no time scaling: the law's steps as they are
  auto full = Started(params, PaperLaw::kName);
  auto half = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  CycleInput slow = Frame(bP, q0_, 0.0);
  slow.speed_scaling = 0.5;
  const CycleOutput a = full->Step(Frame(bP, q0_, 0.0));
  const CycleOutput b = half->Step(slow);
  ASSERT_TRUE(a.moved && b.moved);
  // Half the clock, half the step in a period.
  EXPECT_NEAR((b.q_command - q0_).norm(), 0.5 * (a.q_command - q0_).norm(), 1e-6);
  EXPECT_NEAR((a.velocity * kDt - (a.q_command - q0_)).norm(), 0.0, 1e-12);
  // The arm lags (the measured joints stay at q0): the next step starts at the last command.
  const CycleOutput a2 = full->Step(Frame(bP, q0_, kDt));
  ASSERT_TRUE(a2.moved);
  EXPECT_NEAR((a2.q_command - a.q_command).norm(), (a.q_command - q0_).norm(),
              0.5 * (a.q_command - q0_).norm());
  // A slowed arm still gets there: near the stop, at speed scaling 0.2, steps shrink below the
  // IK's tolerance (0.1 mm), and the integrated reference must keep them adding up.
  {
    ServoParams tight = params;
    tight.stop_depth_tolerance = 2e-4;
    auto slow = Started(tight, IbvsLaw::kName);
    Vector6d q = q0_;
    const Eigen::Vector3d target = TargetAhead(0.02, -0.01, 0.4);
    CycleOutput out;
    for (int cycle = 0; cycle < 3000 && out.phase != Phase::kReached; ++cycle) {
      CycleInput input = Frame(target, q, cycle * kDt);
      input.speed_scaling = 0.2;
      out = slow->Step(input);
      if (out.moved) q = out.q_command;
    }
    EXPECT_EQ(out.phase, Phase::kReached) << out.reason;
  }
  // Paused (speed scaling 0): a hold along the planned stop, no motion.
  CycleInput paused = Frame(bP, q0_, 2 * kDt);
  paused.speed_scaling = 0.0;
  const CycleOutput held = full->Step(paused);
  EXPECT_FALSE(held.moved);
  EXPECT_EQ(held.command, CommandKind::kHold);
  EXPECT_EQ(held.q_stop, a2.q_stop);
}

TEST_F(ServoControllerTest, AMoveAfterAHoldStartsWhereTheBrakingArmIs) {
  // The arm moves fast, one frame is unseen (a hold: it brakes along the last move's path),
  // then the target is back: the next move starts from the braking arm's position and speed,
  // so the commanded velocity changes by no more than the acceleration limit allows.
  ServoParams params;
  params.paper.gain_lateral = params.paper.gain_vertical = 2e-4;  // fast: up to 1 cm a cycle
  auto controller = Started(params, PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.25, 0.15, 0.5);
  Vector6d q = q0_;
  CycleOutput out;
  for (int k = 0; k < 12; ++k) {
    out = controller->Step(Frame(bP, q, k * kDt));
    if (out.moved) q = out.q_command;
  }
  ASSERT_TRUE(out.moved);
  const Vector6d velocity = out.velocity;
  ASSERT_GT(velocity.cwiseAbs().maxCoeff(), 0.3);
  CycleInput unseen = Frame(bP, q, 12 * kDt);
  unseen.target->visible = false;
  ASSERT_EQ(controller->Step(unseen).command, CommandKind::kHold);
  const CycleOutput resumed = controller->Step(Frame(bP, q, 13 * kDt));
  ASSERT_TRUE(resumed.moved) << resumed.reason;
  // One period into the braking segment the arm still moves at velocity (1 - dt / braking):
  // the new move may change that by the acceleration limit, no more.
  const double braking =
      std::max(kDt, velocity.cwiseAbs().maxCoeff() / params.joint_motion.max_acceleration);
  const Vector6d braking_velocity = velocity * (1.0 - kDt / braking);
  EXPECT_LE((resumed.velocity - braking_velocity).cwiseAbs().maxCoeff(),
            params.joint_motion.max_acceleration * kDt + 1e-6);
}

TEST_F(ServoControllerTest, InputsStampedInTheFutureAreStale) {
  auto controller = Started(ServoParams(), PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  CycleInput input = Frame(bP, q0_, 100.0);  // points, depth and joints stamped 100 s ahead
  input.now = 0.0;
  const CycleOutput out = controller->Step(input);
  EXPECT_FALSE(out.moved);
  EXPECT_NE(out.reason.find("from now"), std::string::npos) << out.reason;
}

TEST_F(ServoControllerTest, AFaultAfterMotionHoldsAtThePlannedStop) {
  auto controller = Started(ServoParams(), PaperLaw::kName);
  const Eigen::Vector3d bP = TargetAhead(0.1, 0.0, 0.5);
  CycleOutput moved;
  for (int k = 0; k < 5; ++k) moved = controller->Step(Frame(bP, q0_, k * kDt));
  ASSERT_TRUE(moved.moved);
  // Joint states 1 s old: stale, hold; never a jump back to those joints.
  CycleInput stale = Frame(bP, q0_, 5 * kDt);
  stale.joints_stamp -= 1.0;
  const CycleOutput out = controller->Step(stale);
  EXPECT_FALSE(out.moved);
  ASSERT_EQ(out.command, CommandKind::kHold);
  EXPECT_EQ(out.q_stop, moved.q_stop);
  EXPECT_TRUE(controller->Fault("robot program stopped"));
  EXPECT_EQ(controller->phase(), Phase::kFault);
  EXPECT_EQ(controller->Step(Frame(bP, q0_, 6 * kDt)).q_stop, moved.q_stop);
}

// A law added through the registry, as a user would: it centres with a fixed lateral step
// toward the target and advances a constant 4 mm per cycle, waiting for the centring at the
// stop. The controller and the state machine run it knowing nothing of it.
class ToyLaw : public ControlLaw {
 public:
  explicit ToyLaw(double fx) : fx_(fx) {}
  std::string name() const override { return "toy"; }
  StopRule stop_rule() const override { return StopRule{true}; }
  LawOutput Compute(const LawInput& input) override {
    LawOutput out;
    if (!input.depth_valid) {
      out.hold = true;
      out.hold_reason = "toy: no depth";
      return out;
    }
    // Half the lateral offset per cycle, in metres at the target's depth.
    const double x = -0.5 * input.error_u * input.depth / fx_;
    const double y = -0.5 * input.error_v * input.depth / fx_;
    const double z = input.advance ? std::min(0.004, input.depth - input.stop_depth) : 0.0;
    out.step.cMcnext.translation() << x, y, std::max(0.0, z);
    out.step.twist.head<3>() = out.step.cMcnext.translation() / input.dt;
    return out;
  }

 private:
  double fx_;
};

TEST_F(ServoControllerTest, ALawAddedThroughTheRegistryRunsToTheStop) {
  EXPECT_FALSE(IsControlLaw("toy"));
  ASSERT_TRUE(RegisterControlLaw("toy", [](const ServoParams&, const CameraIntrinsics& k) {
    return std::make_unique<ToyLaw>(k.fx);
  }));
  EXPECT_TRUE(IsControlLaw("toy"));
  EXPECT_NE(ControlLawNameList().find("toy"), std::string::npos);
  ServoParams params;
  params.control_law = "toy";
  EXPECT_TRUE(ValidateServoParams(params).empty()) << "a registered law is a valid control_law";
  auto controller = Started(params, "toy");
  EXPECT_EQ(controller->law(), "toy");
  const Eigen::Vector3d bP = TargetAhead(0.05, 0.03, 0.5);
  Vector6d q;
  const CycleOutput out = RunToStop(controller.get(), bP, 600, &q);
  ASSERT_EQ(out.phase, Phase::kReached) << out.reason;
  const Eigen::Vector3d cP = arm_->Fk(q).inverse() * bP;
  EXPECT_NEAR(cP.z(), params.stop_depth, params.stop_depth_tolerance + 1e-4);
  EXPECT_LE(out.pixel_error, params.reach_pixel_tolerance_px) << "the toy's stop rule waits";
}

TEST_F(ServoControllerTest, AnUnknownLawIsRefusedAtStartAndByValidation) {
  ServoController controller(arm_, ServoParams());
  std::string message;
  EXPECT_FALSE(controller.Start(kTargetId, std::string("PID"), intrinsics_, 0.0, &message));
  EXPECT_NE(message.find("unknown control_law 'PID'"), std::string::npos) << message;
  EXPECT_NE(message.find("ibvs"), std::string::npos) << "the message lists the laws";
  EXPECT_EQ(controller.phase(), Phase::kIdle);
  ServoParams params;
  params.control_law = "PID";
  const std::vector<std::string> errors = ValidateServoParams(params);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].rfind("control_law: ", 0), 0u) << errors[0];
}

TEST_F(ServoControllerTest, StartNeedsCameraIntrinsics) {
  ServoController controller(arm_, ServoParams());
  std::string message;
  EXPECT_FALSE(controller.Start(kTargetId, std::nullopt, std::nullopt, 0.0, &message));
  EXPECT_NE(message.find("camera_info"), std::string::npos);
  EXPECT_FALSE(controller.Start(kTargetId, std::nullopt, CameraIntrinsics(), 0.0, &message));
  EXPECT_EQ(controller.phase(), Phase::kIdle);
}

TEST_F(ServoControllerTest, RejectsAWrongChainOrBadParameters) {
  ServoParams params;
  params.camera_frame = "tool0";
  EXPECT_THROW(ServoController(arm_, params), std::invalid_argument);
  params = ServoParams();
  params.paper.gain_lateral = -1.0;
  EXPECT_THROW(ServoController(arm_, params), std::invalid_argument);
}

}  // namespace
}  // namespace pruning_visp_servo
