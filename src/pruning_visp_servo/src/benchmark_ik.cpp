// IK benchmark: the trac_ik protocol on the UR5e and the per-control-cycle cost.
// Prints figures; not a test. Usage: benchmark_ik URDF [samples] [cycle_samples]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_nr_jl.hpp>
#include <kdl/chainiksolvervel_pinv.hpp>

#include "pruning_visp_servo/fast_ik_solver.h"
#include "pruning_visp_servo/ik_types.h"
#include "pruning_visp_servo/paper_ik_solver.h"
#include "pruning_visp_servo/ur_analytic_ik.h"

namespace pruning_visp_servo {
namespace {

constexpr double kTolerance = 1e-5;  // trac_ik protocol [m] and [rad]
constexpr double kTimeoutS = 0.005;  // trac_ik protocol

using Clock = std::chrono::steady_clock;
// A solver under test: target, seed -> (solved, q).
using SolveFunction = std::function<bool(const Eigen::Isometry3d&, const Vector6d&, Vector6d*)>;

bool WithinTolerance(const ArmKinematics& arm, const Eigen::Isometry3d& target, const Vector6d& q,
                     double tolerance) {
  const Vector6d error = PoseError(target, arm.Fk(q));
  return error.head<3>().norm() < tolerance && error.tail<3>().norm() < tolerance &&
         arm.WithinLimits(q);
}

void Run(const std::string& name, const ArmKinematics& arm,
         const std::vector<Eigen::Isometry3d>& targets, const std::vector<Vector6d>& seeds,
         double check_tolerance, const SolveFunction& solve) {
  int solved = 0;
  double total_s = 0.0, worst_s = 0.0;
  for (size_t k = 0; k < targets.size(); ++k) {
    Vector6d q;
    const auto start = Clock::now();
    const bool ok = solve(targets[k], seeds[k], &q);
    const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
    total_s += elapsed;
    worst_s = std::max(worst_s, elapsed);
    if (ok && WithinTolerance(arm, targets[k], q, check_tolerance)) ++solved;
  }
  std::printf("  %-52s solved %6.2f %%  mean %8.4f ms  max %7.3f ms\n", name.c_str(),
              100.0 * solved / targets.size(), 1e3 * total_s / targets.size(), 1e3 * worst_s);
}

int Main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s URDF [samples=10000] [cycle_samples=2000]\n", argv[0]);
    return 2;
  }
  const int samples = argc > 2 ? std::max(1, std::atoi(argv[2])) : 10000;
  const int cycle_samples = argc > 3 ? std::max(1, std::atoi(argv[3])) : 2000;
  const auto arm = ArmKinematics::FromUrdfFile(argv[1], "base_link", "camera_color_optical_frame");
  std::mt19937 rng(2025);
  std::uniform_real_distribution<double> unit(0.0, 1.0);

  // --- trac_ik protocol: random configurations within limits -> FK -> solve from mid-limits.
  std::vector<Eigen::Isometry3d> targets;
  std::vector<Vector6d> seeds(samples, arm->MidLimits());
  for (int k = 0; k < samples; ++k) {
    Vector6d q;
    for (int i = 0; i < kNumArmJoints; ++i) {
      q[i] = arm->lower_limits()[i] + unit(rng) * (arm->upper_limits()[i] - arm->lower_limits()[i]);
    }
    targets.push_back(arm->Fk(q));
  }
  std::printf(
      "trac_ik protocol on the UR5e (chain base_link -> camera_color_optical_frame): "
      "%d random reachable poses, seed = mid-limits, tolerance %.0e m / rad, "
      "timeout %.0f ms\n",
      samples, kTolerance, 1e3 * kTimeoutS);

  KDL::ChainFkSolverPos_recursive kdl_fk(arm->chain());
  KDL::ChainIkSolverVel_pinv kdl_vel(arm->chain());
  KDL::JntArray kdl_min(kNumArmJoints), kdl_max(kNumArmJoints);
  kdl_min.data = arm->lower_limits();
  kdl_max.data = arm->upper_limits();
  KDL::ChainIkSolverPos_NR_JL kdl_ik(arm->chain(), kdl_min, kdl_max, kdl_fk, kdl_vel, 100,
                                     kTolerance);
  Run("KDL ChainIkSolverPos_NR_JL (100 iterations)", *arm, targets, seeds, kTolerance,
      [&](const Eigen::Isometry3d& target, const Vector6d& seed, Vector6d* q) {
        KDL::JntArray in(kNumArmJoints), out(kNumArmJoints);
        in.data = seed;
        const int rc = kdl_ik.CartToJnt(in, ToKdl(target), out);
        *q = out.data;
        return rc >= 0;
      });
  std::mt19937 restart_rng(11);
  Run("KDL NR_JL + random restarts until 5 ms", *arm, targets, seeds, kTolerance,
      [&](const Eigen::Isometry3d& target, const Vector6d& seed, Vector6d* q) {
        const auto start = Clock::now();
        KDL::JntArray in(kNumArmJoints), out(kNumArmJoints);
        in.data = seed;
        while (true) {
          if (kdl_ik.CartToJnt(in, ToKdl(target), out) >= 0) {
            *q = out.data;
            return true;
          }
          if (std::chrono::duration<double>(Clock::now() - start).count() > kTimeoutS) break;
          for (int i = 0; i < kNumArmJoints; ++i) {
            in(i) = kdl_min(i) + unit(restart_rng) * (kdl_max(i) - kdl_min(i));
          }
        }
        *q = out.data;
        return false;
      });
  for (JacobianType type : {JacobianType::kFiniteDifference, JacobianType::kAnalytic}) {
    for (double tolerance : {kTolerance, -1.0}) {
      PaperIkOptions options;
      options.jacobian = type;
      options.timeout_s = kTimeoutS;
      std::string name = std::string("paper solver, ") +
                         (type == JacobianType::kAnalytic ? "analytic J" : "finite-diff J");
      double check = kTolerance;
      if (tolerance > 0.0) {
        options.position_tolerance = tolerance;
        options.rotation_tolerance = tolerance;
        name += ", tol 1e-5";
      } else {
        check = 1e-3;  // its own criteria: 1e-4 m, 1e-3 rad (checked against the looser)
        name += ", own tol 1e-4 m/1e-3 rad";
      }
      PaperIkSolver solver(arm, options);
      Run(name, *arm, targets, seeds, check,
          [&](const Eigen::Isometry3d& target, const Vector6d& seed, Vector6d* q) {
            const IkResult result = solver.Solve(target, seed);
            *q = result.q;
            return result.ok();
          });
    }
  }
  FastIkSolver fast(arm, FastIkOptions());
  Run("fast solver (closed-form UR seeds + Newton)", *arm, targets, seeds, kTolerance,
      [&](const Eigen::Isometry3d& target, const Vector6d& seed, Vector6d* q) {
        const IkResult result = fast.Solve(target, seed);
        *q = result.q;
        return result.ok();
      });

  // --- Per control cycle: a small camera step from the current configuration.
  std::printf(
      "\nper-control-cycle IK: %d random configurations "
      "(|sin q3|, |sin q5| > 0.2, wrist centre > d4 + 5 cm from the base axis), "
      "camera step (3 mm, -2 mm, 3 mm) in the optical frame, orientation held, "
      "seed = current q\n",
      cycle_samples);
  std::vector<Eigen::Isometry3d> cycle_targets;
  std::vector<Vector6d> cycle_seeds;
  std::uniform_real_distribution<double> angle(-2.5, 2.5);
  const UrDhParameters dh;
  while (static_cast<int>(cycle_seeds.size()) < cycle_samples) {
    Vector6d q;
    for (int i = 0; i < kNumArmJoints; ++i) q[i] = angle(rng);
    if (std::abs(std::sin(q[4])) < 0.2) continue;  // wrist singularity
    if (std::abs(std::sin(q[2])) < 0.2) continue;  // elbow stretched
    // Shoulder singularity: the wrist centre on the cylinder of radius d4 about the base axis.
    const Eigen::Isometry3d baseMtool = UrDhFk(dh, q);
    const Eigen::Vector3d p05 = baseMtool.translation() - dh.d6 * baseMtool.linear().col(2);
    if (std::hypot(p05.x(), p05.y()) < dh.d4 + 0.05) continue;
    Eigen::Isometry3d cMcnext = Eigen::Isometry3d::Identity();
    cMcnext.translation() << 0.003, -0.002, 0.003;
    cycle_targets.push_back(arm->Fk(q) * cMcnext);
    cycle_seeds.push_back(q);
  }
  for (int variant = 0; variant < 5; ++variant) {
    const JacobianType type =
        variant == 0 || variant == 3 ? JacobianType::kFiniteDifference : JacobianType::kAnalytic;
    PaperIkOptions options;
    options.jacobian = type;
    options.predictor_step = variant >= 3;
    if (variant == 2) {  // the same loop with full steps: where the paper's time goes
      options.alpha_min = options.alpha_max = 1.0;
    }
    PaperIkSolver solver(arm, options);
    long iterations = 0;
    int solved = 0;
    double total_s = 0.0;
    std::vector<double> times;
    for (int k = 0; k < cycle_samples; ++k) {
      const auto start = Clock::now();
      const IkResult result = solver.Solve(cycle_targets[k], cycle_seeds[k]);
      times.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      total_s += times.back();
      iterations += result.iterations;
      solved += result.ok();
    }
    std::sort(times.begin(), times.end());
    const double p99 = times[std::min(times.size() - 1, static_cast<size_t>(0.99 * times.size()))];
    std::printf(
        "  paper solver, %-26s  solved %6.2f %%  mean %8.1f us  p99 %8.1f us  mean iterations "
        "%.1f\n",
        variant == 0   ? "finite-diff J"
        : variant == 1 ? "analytic J"
        : variant == 2 ? "analytic J, alpha = 1 (!)"
        : variant == 3 ? "finite-diff J, predictor"
                       : "analytic J, predictor",
        100.0 * solved / cycle_samples, 1e6 * total_s / cycle_samples, 1e6 * p99,
        static_cast<double>(iterations) / cycle_samples);
  }
  {
    // Every configuration, singular ones included, with the servo's settings (finite-difference
    // J, full steps first) and, as the servo does, the closed form where the iteration fails.
    std::vector<Eigen::Isometry3d> any_targets;
    std::vector<Vector6d> any_seeds;
    for (int k = 0; k < cycle_samples; ++k) {
      Vector6d q;
      for (int i = 0; i < kNumArmJoints; ++i) q[i] = angle(rng);
      Eigen::Isometry3d cMcnext = Eigen::Isometry3d::Identity();
      cMcnext.translation() << 0.003, -0.002, 0.003;
      any_targets.push_back(arm->Fk(q) * cMcnext);
      any_seeds.push_back(q);
    }
    PaperIkOptions options;
    options.predictor_step = true;
    PaperIkSolver paper(arm, options);
    int paper_solved = 0, with_fallback = 0, needs_big_jump = 0;
    std::vector<double> times;
    for (int k = 0; k < cycle_samples; ++k) {
      const auto start = Clock::now();
      IkResult result = paper.Solve(any_targets[k], any_seeds[k]);
      // Solved = converged on the branch the servo continues (safety/max_joint_step 0.15 rad).
      paper_solved += result.ok() && (result.q - any_seeds[k]).cwiseAbs().maxCoeff() <= 0.15;
      if (!result.ok()) result = fast.Solve(any_targets[k], any_seeds[k]);
      times.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      const bool small = (result.q - any_seeds[k]).cwiseAbs().maxCoeff() <= 0.15;
      with_fallback += result.ok() && small;
      needs_big_jump += result.ok() && !small;  // exact, but only with > 0.15 rad of a joint
    }
    std::sort(times.begin(), times.end());
    std::printf(
        "  every configuration (singular ones too): paper solver %6.2f %%, with the closed-form "
        "fallback %6.2f %% (%.2f %% exact only beyond 0.15 rad a cycle)  p99 %8.1f us  max %8.1f "
        "us\n",
        100.0 * paper_solved / cycle_samples, 100.0 * with_fallback / cycle_samples,
        100.0 * needs_big_jump / cycle_samples,
        1e6 * times[static_cast<size_t>(0.99 * (times.size() - 1))], 1e6 * times.back());
  }
  {
    long iterations = 0;
    int solved = 0;
    double total_s = 0.0, total_refine_s = 0.0;
    for (int k = 0; k < cycle_samples; ++k) {
      auto start = Clock::now();
      IkResult result = fast.Solve(cycle_targets[k], cycle_seeds[k]);
      total_s += std::chrono::duration<double>(Clock::now() - start).count();
      iterations += result.iterations;
      // Solved = converged on the branch the servo continues (joint change within the node's
      // default safety/max_joint_step of 0.15 rad).
      solved += result.ok() && (result.q - cycle_seeds[k]).cwiseAbs().maxCoeff() <= 0.15;
      start = Clock::now();
      result = fast.Refine(cycle_targets[k], cycle_seeds[k]);
      total_refine_s += std::chrono::duration<double>(Clock::now() - start).count();
    }
    std::printf(
        "  fast solver (closed form + Newton)         solved %6.2f %%  mean %8.1f us  "
        "(Newton alone from q: %.1f us)\n",
        100.0 * solved / cycle_samples, 1e6 * total_s / cycle_samples,
        1e6 * total_refine_s / cycle_samples);
  }
  return 0;
}

}  // namespace
}  // namespace pruning_visp_servo

int main(int argc, char** argv) { return pruning_visp_servo::Main(argc, argv); }
