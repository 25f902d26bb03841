// IK library against the committed URDF: the paper's solver, the Jacobians, the closed form
// and the fast solver.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pruning_visp_servo/fast_ik_solver.h"
#include "pruning_visp_servo/ik_types.h"
#include "pruning_visp_servo/paper_ik_solver.h"
#include "pruning_visp_servo/ur_analytic_ik.h"

namespace pruning_visp_servo {
namespace {

class IkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    arm_ =
        ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link", "camera_color_optical_frame");
  }

  // A random configuration away from the joint limits and from the wrist / elbow singularities.
  Vector6d RandomConfiguration() {
    std::uniform_real_distribution<double> angle(-2.5, 2.5);
    Vector6d q;
    for (int i = 0; i < kNumArmJoints; ++i) q[i] = angle(rng_);
    if (std::abs(std::sin(q[4])) < 0.2) q[4] = 1.2;   // wrist singularity
    if (std::abs(std::sin(q[2])) < 0.2) q[2] = -1.5;  // elbow stretched (workspace boundary)
    return q;
  }

  Vector6d Perturbation(double magnitude) {
    std::uniform_real_distribution<double> delta(-magnitude, magnitude);
    Vector6d dq;
    for (int i = 0; i < kNumArmJoints; ++i) dq[i] = delta(rng_);
    return dq;
  }

  std::shared_ptr<const ArmKinematics> arm_;
  std::mt19937 rng_{42};
};

TEST_F(IkTest, ModelHasTheUrJointsAndLimits) {
  ASSERT_EQ(arm_->joint_names().size(), 6u);
  EXPECT_EQ(arm_->joint_names()[0], "shoulder_pan_joint");
  EXPECT_EQ(arm_->joint_names()[5], "wrist_3_joint");
  EXPECT_NEAR(arm_->lower_limits()[2], -M_PI, 1e-9);
  EXPECT_NEAR(arm_->upper_limits()[0], 2 * M_PI, 1e-9);
  EXPECT_FALSE(arm_->is_wrist()[2]);
  EXPECT_TRUE(arm_->is_wrist()[3]);
}

TEST_F(IkTest, UnknownLinkThrows) {
  EXPECT_THROW(ArmKinematics::FromUrdfFile(PRUNING_URDF_PATH, "base_link", "no_such_link"),
               std::runtime_error);
}

TEST_F(IkTest, FiniteDifferenceAndAnalyticJacobiansAgree) {
  PaperIkSolver solver(arm_, PaperIkOptions());
  for (int trial = 0; trial < 50; ++trial) {
    const Vector6d q = RandomConfiguration();
    const Matrix6d numeric = solver.FiniteDifferenceJacobian(q);
    const Matrix6d analytic = solver.AnalyticJacobian(q);
    EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-5)
        << "q = " << q.transpose() << "\nnumeric\n"
        << numeric << "\nanalytic\n"
        << analytic;
  }
}

TEST_F(IkTest, PaperSolverConvergesFromNearbySeeds) {
  for (JacobianType type : {JacobianType::kFiniteDifference, JacobianType::kAnalytic}) {
    PaperIkOptions options;
    options.jacobian = type;
    PaperIkSolver solver(arm_, options);
    for (int trial = 0; trial < 30; ++trial) {
      const Vector6d q_true = RandomConfiguration();
      const Eigen::Isometry3d target = arm_->Fk(q_true);
      // The paper's step (alpha <= 0.05 of a Newton step) converges linearly: "nearby" means
      // a few centimetres, i.e. what one control cycle asks.
      const Vector6d seed = q_true + Perturbation(0.02);
      const IkResult result = solver.Solve(target, seed);
      ASSERT_TRUE(result.ok()) << "status " << ToString(result.status) << " after "
                               << result.iterations << " iterations, residuals "
                               << result.position_residual << " m " << result.rotation_residual
                               << " rad";
      EXPECT_LT(result.position_residual, 1e-4);
      EXPECT_LT(result.rotation_residual, 1e-3);
      EXPECT_LE(result.iterations, 1000);
      const Vector6d error = PoseError(target, arm_->Fk(result.q));
      EXPECT_LT(error.head<3>().norm(), 1e-4);
      EXPECT_TRUE(arm_->WithinLimits(result.q));
    }
  }
}

TEST_F(IkTest, PaperSolverStepsRespectThePerIterationClamp) {
  for (bool predictor : {false, true}) {  // the predictor's full step is clamped alike
    PaperIkOptions options;
    options.max_iterations = 1;
    options.predictor_step = predictor;
    PaperIkSolver solver(arm_, options);
    const Vector6d seed = RandomConfiguration();
    Vector6d q_far = seed;
    q_far[0] += 1.0;
    q_far[3] += 1.0;
    const IkResult result = solver.Solve(arm_->Fk(q_far), seed);
    EXPECT_EQ(result.iterations, 1);
    const Vector6d step = result.q - seed;
    for (int i = 0; i < kNumArmJoints; ++i) {
      EXPECT_LE(std::abs(step[i]), arm_->is_wrist()[i] ? options.max_wrist_step + 1e-12
                                                       : options.max_joint_step + 1e-12)
          << "predictor " << predictor << " joint " << i;
    }
  }
}

TEST_F(IkTest, PredictorStepSolvesAServoStepInAFewIterations) {
  PaperIkOptions paper;
  paper.jacobian = JacobianType::kAnalytic;
  PaperIkOptions predicted = paper;
  predicted.predictor_step = true;
  PaperIkSolver paper_solver(arm_, paper);
  PaperIkSolver predicted_solver(arm_, predicted);
  Eigen::Isometry3d cMcnext = Eigen::Isometry3d::Identity();
  cMcnext.translation() << 0.003, -0.002, 0.003;  // one control cycle of the approach
  const UrDhParameters dh;
  std::vector<int> iterations_with;
  long total_with = 0, total_without = 0;
  while (iterations_with.size() < 40) {
    const Vector6d q = RandomConfiguration();
    // Away from the shoulder singularity too (wrist centre off the cylinder of radius d4 about
    // the base axis), where a 3 mm step needs more than the 0.1 rad clamp allows.
    const Eigen::Isometry3d baseMtool = UrDhFk(dh, q);
    const Eigen::Vector3d wrist_centre =
        baseMtool.translation() - dh.d6 * baseMtool.linear().col(2);
    if (std::hypot(wrist_centre.x(), wrist_centre.y()) < dh.d4 + 0.05) continue;
    const Eigen::Isometry3d target = arm_->Fk(q) * cMcnext;
    const IkResult with = predicted_solver.Solve(target, q);
    const IkResult without = paper_solver.Solve(target, q);
    ASSERT_TRUE(with.ok()) << ToString(with.status) << " q = " << q.transpose();
    ASSERT_TRUE(without.ok()) << ToString(without.status) << " q = " << q.transpose();
    // Same solution branch (they differ within the 1e-3 rad rotation tolerance).
    EXPECT_LT((with.q - without.q).cwiseAbs().maxCoeff(), 5e-3) << "q = " << q.transpose();
    iterations_with.push_back(with.iterations);
    total_with += with.iterations;
    total_without += without.iterations;
  }
  // Near the wrist singularity the clamps shorten the predictor; elsewhere it does the work
  // that takes the paper's alpha ~ 0.01 hundreds of iterations.
  std::nth_element(iterations_with.begin(), iterations_with.begin() + 20, iterations_with.end());
  EXPECT_LE(iterations_with[20], 2);
  EXPECT_LT(total_with * 10, total_without);
}

TEST_F(IkTest, PaperSolverRespectsJointLimits) {
  // A target beyond the elbow limit from a seed at the limit: q must stay inside.
  PaperIkSolver solver(arm_, PaperIkOptions());
  Vector6d seed;
  seed << 0.3, -1.2, 3.0, -1.0, 1.4, 0.2;
  Vector6d q_beyond = seed;
  q_beyond[2] = 3.6;  // beyond +pi
  const IkResult result = solver.Solve(arm_->Fk(q_beyond), seed);
  EXPECT_TRUE(arm_->WithinLimits(result.q)) << result.q.transpose();
  EXPECT_LE(result.q[2], M_PI + 1e-12);
}

TEST_F(IkTest, SolversStayInsideNarrowedLimits) {
  // The same URDF with shoulder_pan limited to [-0.5, 0.5]; the target needs pan = 0.8.
  std::ifstream file(PRUNING_URDF_PATH);
  std::stringstream buffer;
  buffer << file.rdbuf();
  std::string urdf = buffer.str();
  const std::string pan_limit = "<limit lower=\"-6.283185307179586\" upper=\"6.283185307179586\"";
  const size_t at = urdf.find(pan_limit, urdf.find("name=\"shoulder_pan_joint\""));
  ASSERT_NE(at, std::string::npos);
  urdf.replace(at, pan_limit.size(), "<limit lower=\"-0.5\" upper=\"0.5\"");
  const auto narrow =
      ArmKinematics::FromUrdfString(urdf, "base_link", "camera_color_optical_frame");
  ASSERT_NEAR(narrow->upper_limits()[0], 0.5, 1e-12);
  Vector6d seed;
  seed << 0.3, -1.2, 1.5, -1.9, -1.57, 0.0;
  Vector6d q_target = seed;
  q_target[0] = 0.8;
  const Eigen::Isometry3d target = narrow->Fk(q_target);
  PaperIkSolver paper(narrow, PaperIkOptions());
  const IkResult paper_result = paper.Solve(target, seed);
  EXPECT_FALSE(paper_result.ok());
  EXPECT_TRUE(narrow->WithinLimits(paper_result.q)) << paper_result.q.transpose();
  EXPECT_NEAR(paper_result.q[0], 0.5, 1e-9) << "pushed against the limit, not past it";
  FastIkSolver fast(narrow, FastIkOptions());
  const IkResult fast_result = fast.Solve(target, seed);
  EXPECT_FALSE(fast_result.ok());
  EXPECT_TRUE(narrow->WithinLimits(fast_result.q)) << fast_result.q.transpose();
  // Inside the limits both solve it.
  q_target[0] = 0.45;
  EXPECT_TRUE(paper.Solve(narrow->Fk(q_target), seed).ok());
  EXPECT_TRUE(fast.Solve(narrow->Fk(q_target), seed).ok());
}

TEST_F(IkTest, PaperSolverReportsFailureOnUnreachableTarget) {
  PaperIkSolver solver(arm_, PaperIkOptions());
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() << 2.0, 0.5, 0.3;  // the UR5e reaches about 0.85 m (+ camera)
  const IkResult result = solver.Solve(target, arm_->MidLimits());
  EXPECT_FALSE(result.ok());
  EXPECT_EQ(result.status, IkStatus::kMaxIterations);
  EXPECT_EQ(result.iterations, 1000);
  EXPECT_GT(result.position_residual, 0.5);
  EXPECT_TRUE(arm_->WithinLimits(result.q));
}

TEST_F(IkTest, SolversRejectNanTargets) {
  PaperIkSolver paper(arm_, PaperIkOptions());
  FastIkSolver fast(arm_, FastIkOptions());
  Eigen::Isometry3d target = arm_->Fk(RandomConfiguration());
  target.translation().x() = NAN;
  EXPECT_EQ(paper.Solve(target, Vector6d::Zero()).status, IkStatus::kInvalidInput);
  EXPECT_EQ(fast.Solve(target, Vector6d::Zero()).status, IkStatus::kInvalidInput);
}

TEST_F(IkTest, AnalyticIkReturnsOnlyExactSolutions) {
  const UrDhParameters dh;
  for (int trial = 0; trial < 200; ++trial) {
    const Vector6d q_true = RandomConfiguration();
    const Eigen::Isometry3d baseMtool = UrDhFk(dh, q_true);
    std::array<Vector6d, 8> solutions;
    const int count = UrAnalyticIk(dh, baseMtool, 0.0, &solutions);
    // Up to 8: some branches (shoulder left/right, wrist flip) can be out of reach.
    ASSERT_GE(count, 1);
    ASSERT_LE(count, 8);
    EXPECT_EQ(count % 2, 0);
    bool found_true = false;
    for (int s = 0; s < count; ++s) {
      const Vector6d error = PoseError(baseMtool, UrDhFk(dh, solutions[s]));
      EXPECT_LT(error.norm(), 1e-9) << "solution " << s << ": " << solutions[s].transpose();
      Vector6d diff = solutions[s] - q_true;
      for (int i = 0; i < 6; ++i) diff[i] = std::remainder(diff[i], 2 * M_PI);
      if (diff.norm() < 1e-7) found_true = true;
    }
    EXPECT_TRUE(found_true) << "q_true " << q_true.transpose() << " not among the solutions";
  }
}

TEST_F(IkTest, FastSolverSolvesRandomPosesFromMidLimits) {
  FastIkSolver solver(arm_, FastIkOptions());
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int solved = 0;
  constexpr int kTrials = 500;
  for (int trial = 0; trial < kTrials; ++trial) {
    Vector6d q_true;
    for (int i = 0; i < kNumArmJoints; ++i) {
      q_true[i] = arm_->lower_limits()[i] +
                  unit(rng_) * (arm_->upper_limits()[i] - arm_->lower_limits()[i]);
    }
    const Eigen::Isometry3d target = arm_->Fk(q_true);
    const IkResult result = solver.Solve(target, arm_->MidLimits());
    if (!result.ok()) continue;
    ++solved;
    const Vector6d error = PoseError(target, arm_->Fk(result.q));
    EXPECT_LT(error.head<3>().norm(), 1e-5);
    EXPECT_LT(error.tail<3>().norm(), 1e-5);
    EXPECT_TRUE(arm_->WithinLimits(result.q));
  }
  EXPECT_GE(solved, kTrials - 1);
}

TEST_F(IkTest, FastSolverPicksTheSolutionNearestTheSeed) {
  FastIkSolver solver(arm_, FastIkOptions());
  for (int trial = 0; trial < 50; ++trial) {
    const Vector6d q_true = RandomConfiguration();
    const Vector6d seed = q_true + Perturbation(0.05);
    const IkResult result = solver.Solve(arm_->Fk(q_true), seed);
    ASSERT_TRUE(result.ok());
    EXPECT_LT((result.q - q_true).cwiseAbs().maxCoeff(), 1e-4) << result.q.transpose();
  }
}

TEST_F(IkTest, FastSolverReportsFailureOnUnreachableTarget) {
  FastIkSolver solver(arm_, FastIkOptions());
  Eigen::Isometry3d target = Eigen::Isometry3d::Identity();
  target.translation() << 2.0, 0.5, 0.3;
  const IkResult result = solver.Solve(target, arm_->MidLimits());
  EXPECT_FALSE(result.ok());
  EXPECT_GT(result.position_residual, 0.5);
}

TEST_F(IkTest, FastSolverRejectsAChainThatIsNotTheDhChain) {
  FastIkOptions options;
  options.dh.a2 = -0.5;  // not a UR5e
  EXPECT_THROW(FastIkSolver(arm_, options), std::runtime_error);
}

}  // namespace
}  // namespace pruning_visp_servo
