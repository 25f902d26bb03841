// Simulator: default scene visibility, stepping, wind, occluder, configuration checks.
#include <cmath>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "polyline_distance.h"
#include "pruning_description/cut_plane.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/simulator.h"

namespace pruning_sim {
namespace {

std::string Urdf() { return pruning_description::ReadFile(PRUNING_URDF_PATH); }

// The pruning points of a freshly built scene, projected into its first rendered frame.
std::vector<PruningPointView> FirstFrameViews(const SimConfig& config) {
  Simulator sim(config, Urdf());
  RenderOutput out;
  sim.Render(&out, nullptr);
  return sim.ProjectPruningPoints();
}

// The default scene with a thick, still branch right in front of the camera.
SimConfig WithThickOccluderInFront() {
  SimConfig config;
  config.occluder.enabled = true;
  config.occluder.sweep = 0.0;
  config.occluder.diameter = 0.4;
  config.occluder.tilt = 0.0;
  config.occluder.x_center = 0.0;
  config.occluder.y = 0.5;
  return config;
}

TEST(SimulatorTest, DefaultStartPoseSeesSeveralPruningPoints) {
  Simulator sim(SimConfig(), Urdf());
  RenderOutput out;
  std::vector<uint16_t> depth;
  sim.Render(&out, &depth);
  int good = 0;
  const CameraIntrinsics& cam = sim.config().camera;
  for (const PruningPointView& v : sim.ProjectPruningPoints()) {
    if (!v.visible) continue;
    const double r = std::hypot(v.u - cam.cx, v.v - cam.cy);
    if (r >= 50 && r <= 350) ++good;
    // The rendered depth near a visible point is the branch surface, in front of its axis.
    const int i = static_cast<int>(std::lround(v.u)), j = static_cast<int>(std::lround(v.v));
    const double d = out.depth[j * cam.width + i];
    EXPECT_NEAR(d, v.depth, 0.5 * v.point.diameter + 0.02) << "point " << v.point.id;
  }
  EXPECT_GE(good, 3);
  EXPECT_TRUE(sim.contacts().empty());
}

TEST(SimulatorTest, StepAdvancesTimeAndFollowsTheTarget) {
  Simulator sim(SimConfig(), Urdf());
  const uint64_t k = sim.frame();
  EXPECT_EQ(k, 1u);
  Eigen::VectorXd target = sim.config().start_q;
  target[0] += 0.1;
  sim.SetJointTarget(target);
  for (int i = 0; i < 60; ++i) sim.Step();
  EXPECT_EQ(sim.frame(), k + 60);
  EXPECT_NEAR(sim.time(), (k + 60) / 30.0, 1e-12);
  EXPECT_NEAR(sim.controller().position()[0], target[0], 1e-6);
  // Reset: same seed, same world; time goes on.
  const Eigen::Vector3d p0 = sim.orchard().pruning_points[3].position;
  sim.Reset(sim.seed(), sim.config().start_q);
  EXPECT_EQ(sim.orchard().pruning_points[3].position, p0);
  EXPECT_EQ(sim.frame(), k + 60);
}

// The same trial (seed, pose, commands) run after different histories: the depth noise and
// the arm's motion depend only on the time since the reset; started at the same time, the
// trial is bit-identical.
TEST(SimulatorTest, ATrialDoesNotDependOnWhatRanBeforeIt) {
  Simulator a(SimConfig(), Urdf()), b(SimConfig(), Urdf());
  for (int k = 0; k < 5; ++k) a.Step();
  for (int k = 0; k < 11; ++k) b.Step();
  Eigen::VectorXd elsewhere = a.config().start_q;
  elsewhere[0] += 0.2;
  b.SetJointTarget(elsewhere);  // b's arm moves before its reset: it must not matter
  b.Step();
  auto run = [](Simulator* sim, double start_time, std::vector<uint16_t>* depth) {
    sim->Reset(7, sim->config().start_q, start_time);
    Eigen::VectorXd target = sim->config().start_q;
    target[1] += 0.05;
    RenderOutput out;
    for (int k = 0; k < 20; ++k) {
      sim->SetJointTarget(target);
      sim->Step();
    }
    sim->Render(&out, depth);
    return sim->controller().position();
  };
  std::vector<uint16_t> depth_a, depth_b;
  const Eigen::VectorXd qa = run(&a, 0.0, &depth_a), qb = run(&b, 0.0, &depth_b);
  EXPECT_EQ(depth_a, depth_b);  // the noise is keyed on the frame since the reset
  EXPECT_LT((qa - qb).cwiseAbs().maxCoeff(), 1e-12);
  const Eigen::VectorXd qa2 = run(&a, 100.0, &depth_a), qb2 = run(&b, 100.0, &depth_b);
  EXPECT_NEAR(a.time(), 100.0 + 20.0 / 30.0 - 1.0 / 30.0, 1e-9);
  EXPECT_EQ(qa2, qb2);  // the same numbers: bit-identical
  EXPECT_EQ(depth_a, depth_b);
  EXPECT_THROW(a.AdvanceTo(a.time() - 1.0), std::invalid_argument);
}

TEST(SimulatorTest, OccluderHidesPointsAndWindMovesThem) {
  int visible_still = 0;
  for (const PruningPointView& v : FirstFrameViews(SimConfig())) visible_still += v.visible;
  int visible_occluded = 0;
  for (const PruningPointView& v : FirstFrameViews(WithThickOccluderInFront())) {
    visible_occluded += v.visible;
  }
  EXPECT_LT(visible_occluded, visible_still);

  SimConfig config;
  RenderOutput out;
  config.wind.amplitude = 0.05;
  config.wind.frequency = 1.0;
  Simulator windy(config, Urdf());
  windy.Render(&out, nullptr);
  const std::vector<PruningPointView> a = windy.ProjectPruningPoints();
  for (int i = 0; i < 7; ++i) windy.Step();  // about a quarter period
  windy.Render(&out, nullptr);
  const std::vector<PruningPointView> b = windy.ProjectPruningPoints();
  double moved = 0;
  for (size_t i = 0; i < a.size(); ++i)
    moved = std::max(moved, (a[i].position - b[i].position).norm());
  EXPECT_GT(moved, 1e-5);
  EXPECT_LT(moved, 0.05);
}

// Crossing mode: out of the scene until placed; then across the line of sight to the named
// point once, at the drawn time, hiding it for the few frames its diameter takes to pass.
TEST(SimulatorTest, TheCrossingOccluderHidesTheTargetOnceAroundItsTime) {
  SimConfig config;
  config.occluder.enabled = true;
  config.occluder.mode = "crossing";
  config.occluder.length = 0.6;
  config.occluder.crossing_time_min = 0.8;
  config.occluder.crossing_time_max = 1.2;
  Simulator sim(config, Urdf());
  RenderOutput out;
  sim.Render(&out, nullptr);
  const CameraIntrinsics& cam = sim.config().camera;
  int target = -1;  // a visible point near the middle of the image
  for (const PruningPointView& v : sim.ProjectPruningPoints()) {
    if (v.visible && std::hypot(v.u - cam.cx, v.v - cam.cy) < 200) target = v.point.id;
  }
  ASSERT_GE(target, 0);
  std::string message;
  EXPECT_FALSE(sim.PlaceOccluderCrossing(999999, &message));
  EXPECT_NE(message.find("no pruning point 999999"), std::string::npos) << message;
  EXPECT_EQ(sim.occluded_point_id(), -1);
  Simulator sweeping(SimConfig(), Urdf());
  EXPECT_FALSE(sweeping.PlaceOccluderCrossing(target, &message));
  EXPECT_NE(message.find("not in crossing mode"), std::string::npos) << message;

  ASSERT_TRUE(sim.PlaceOccluderCrossing(target, &message)) << message;
  EXPECT_EQ(sim.occluded_point_id(), target);
  const double crossing = sim.occluder_crossing_time();
  EXPECT_GE(crossing, 0.8);
  EXPECT_LE(crossing, 1.2);
  std::vector<double> hidden_at;  // trial times of the frames in which the target is hidden
  int frames = 0;
  for (; sim.trial_time() < 2.5; ++frames) {
    sim.Step();
    sim.Render(&out, nullptr);
    if (!sim.PointVisible(sim.last_capture(), target)) hidden_at.push_back(sim.trial_time());
    EXPECT_TRUE(sim.contacts().empty()) << "the arm at rest touched the occluder";
  }
  // 3 cm at 0.15 m/s: the line of sight is cut for about 0.2 s (6 frames), at the crossing.
  ASSERT_GE(hidden_at.size(), 3u) << "never hidden in " << frames << " frames";
  EXPECT_LE(hidden_at.size(), 12u);
  for (double t : hidden_at) EXPECT_NEAR(t, crossing, 0.3);
  // The same world and target: the same crossing.
  Simulator again(config, Urdf());
  ASSERT_TRUE(again.PlaceOccluderCrossing(target, &message)) << message;
  EXPECT_EQ(again.occluder_crossing_time(), crossing);
}

TEST(SimulatorTest, WithWindEveryPruningPointMovesWithItsBranch) {
  SimConfig config;
  config.wind.amplitude = 0.5;
  config.wind.frequency = 0.7;
  Simulator windy(config, Urdf());
  RenderOutput out;
  int moved = 0;
  for (int frame = 0; frame < 12; ++frame) {
    windy.Render(&out, nullptr);
    const CaptureState& capture = windy.last_capture();
    const std::vector<PruningPointGt>& points = windy.orchard().pruning_points;
    const auto moving = windy.MovingPruningPoints(capture.trial_time);
    ASSERT_EQ(moving.size(), points.size());
    for (size_t k = 0; k < points.size(); ++k) {
      const PruningPointGt& p = points[k];
      ASSERT_EQ(moving[k].first, p.id);
      const Eigen::Vector3d position = moving[k].second;
      EXPECT_EQ(position, windy.PruningPointPosition(p, capture.trial_time));
      // The branch's polyline as the renderer and the collision world sway it at this time.
      const Branch* branch = nullptr;
      for (const Branch& b : windy.orchard().branches) {
        if (b.id == p.branch_id) branch = &b;
      }
      ASSERT_NE(branch, nullptr);
      std::vector<Eigen::Vector3d> swayed;
      for (size_t i = 0; i < branch->points.size(); ++i) {
        swayed.push_back(branch->points[i] + SwayOffset(branch->sway[i].first,
                                                        branch->sway[i].second,
                                                        config.wind.amplitude,
                                                        config.wind.frequency, capture.trial_time));
      }
      // The cut's axis point, carried as the point is, lies on the swayed axis.
      const Eigen::Vector3d axis_point = position - (p.position - p.axis_point);
      EXPECT_LT(DistanceToPolyline(axis_point, swayed), 1e-9) << "point " << p.id;
      moved += DistanceToPolyline(p.axis_point, swayed) > 1e-4;
    }
    for (int i = 0; i < 5; ++i) windy.Step();
  }
  EXPECT_GT(moved, 12) << "the test's wind must move the points off their rest positions";

  Simulator still(SimConfig(), Urdf());
  still.Render(&out, nullptr);
  EXPECT_TRUE(still.MovingPruningPoints(still.last_capture().trial_time).empty());
}

TEST(SimulatorTest, SweepClearSeesAWorldCylinderInTheCorridor) {
  CollisionScene scene;
  scene.SetWorld(Orchard());  // the ground plane only
  CollisionCylinder branch;
  branch.name = "test/branch";
  branch.p0 = Eigen::Vector3d(-0.5, 0.5, 1.2);
  branch.p1 = Eigen::Vector3d(0.5, 0.5, 1.2);
  branch.radius = 0.01;
  scene.AddWorldCylinder(branch);
  // Along +y at the branch's height it is crossed; 5 cm above it is free.
  EXPECT_FALSE(scene.SweepClear({0.0, 0.2, 1.2}, {0.0, 0.9, 1.2}, 0.01));
  EXPECT_TRUE(scene.SweepClear({0.0, 0.2, 1.25}, {0.0, 0.9, 1.25}, 0.01));
  EXPECT_FALSE(scene.SweepClear({0.0, 0.2, 1.225}, {0.0, 0.9, 1.225}, 0.02)) << "the radius counts";
}

TEST(SimulatorTest, ANearerBranchInFrontBlocksTheApproach) {
  int clear_still = 0;
  for (const PruningPointView& v : FirstFrameViews(SimConfig())) {
    clear_still += v.approach_clear;
    if (v.approach_clear) EXPECT_TRUE(v.in_view);
  }
  EXPECT_GE(clear_still, 3);
  int clear_blocked = 0;
  for (const PruningPointView& v : FirstFrameViews(WithThickOccluderInFront())) {
    clear_blocked += v.approach_clear;
  }
  EXPECT_LT(clear_blocked, clear_still);
}

TEST(SimulatorTest, TheArmCheckAllowsOnlyTheShearOnTheTargetBranch) {
  int approach_clear = 0, arm_clear = 0;
  for (const PruningPointView& v : FirstFrameViews(SimConfig())) {
    approach_clear += v.approach_clear;
    arm_clear += v.arm_clear;
    if (v.arm_clear) EXPECT_TRUE(v.approach_clear);
  }
  EXPECT_GE(arm_clear, 3);
  // Advancing until the camera is 1 cm from the point drives the camera into its branch.
  SimConfig too_close;
  too_close.approach.stop_depth = 0.01;
  int clear_too_close = 0;
  for (const PruningPointView& v : FirstFrameViews(too_close)) clear_too_close += v.arm_clear;
  EXPECT_EQ(clear_too_close, 0);
  // With no link allowed on the target's branch, approaches that end with the shear on it fail.
  SimConfig no_shear;
  no_shear.approach.shear_links.clear();
  no_shear.approach.stop_depth = 0.17;  // the shear 3 cm into the branch
  int clear_no_shear = 0;
  for (const PruningPointView& v : FirstFrameViews(no_shear)) clear_no_shear += v.arm_clear;
  EXPECT_LT(clear_no_shear, arm_clear);
}

TEST(SimulatorTest, GrownPartsTouchWhatComesWithinTheClearance) {
  // A horizontal branch (radius 1 cm) along x at z = 1.2 m, and one part of each shape whose
  // nearest face is 4 mm from its surface: apart as they are, touching grown by 5 mm, not by 3.
  CollisionCylinder branch;
  branch.name = "test/branch";
  branch.p0 = Eigen::Vector3d(-0.5, 0.5, 1.2);
  branch.p1 = Eigen::Vector3d(0.5, 0.5, 1.2);
  branch.radius = 0.01;
  std::vector<CollisionPart> parts(3);
  parts[0].shape = CollisionPart::Shape::kBox;
  parts[0].size = Eigen::Vector3d(0.04, 0.04, 0.04);
  parts[0].lMp.translation() = Eigen::Vector3d(-0.2, 0.5, 1.2 + 0.01 + 0.004 + 0.02);
  parts[1].shape = CollisionPart::Shape::kCylinder;  // axis along z, end face below
  parts[1].size = Eigen::Vector3d(0.02, 0.02, 0.06);
  parts[1].lMp.translation() = Eigen::Vector3d(0.0, 0.5, 1.2 - 0.01 - 0.004 - 0.03);
  parts[2].shape = CollisionPart::Shape::kSphere;
  parts[2].size = Eigen::Vector3d::Constant(0.03);
  parts[2].lMp.translation() = Eigen::Vector3d(0.2, 0.5 + 0.01 + 0.004 + 0.03, 1.2);
  for (size_t i = 0; i < parts.size(); ++i) parts[i].link = "part" + std::to_string(i);
  std::map<std::string, Eigen::Isometry3d> at_origin;
  for (const CollisionPart& p : parts) at_origin[p.link] = Eigen::Isometry3d::Identity();
  const auto touching = [&](double clearance) {
    CollisionScene scene;
    Orchard ground_far;
    ground_far.ground_z = -10.0;
    scene.SetWorld(ground_far);
    scene.AddWorldCylinder(branch);
    scene.SetRobot(GrownParts(parts, clearance));
    scene.UpdateRobot(at_origin);
    std::set<std::string> links;
    for (const ContactInfo& c : scene.Query()) links.insert(c.robot_link);
    return links;
  };
  EXPECT_TRUE(touching(0.0).empty());
  EXPECT_TRUE(touching(0.003).empty());
  EXPECT_EQ(touching(0.005), (std::set<std::string>{"part0", "part1", "part2"}));
  EXPECT_THROW(GrownParts(parts, -0.001), std::invalid_argument);
}

TEST(SimulatorTest, TheArmClearanceRefusesApproachesThatPassTooNear) {
  // A clearance never clears an approach that touching alone refuses, and 3 cm refuses some of
  // the start view's that it clears (2 cm none there, 4 cm all).
  SimConfig only_touching, near;
  only_touching.approach.arm_clearance = 0.0;
  near.approach.arm_clearance = 0.03;
  const std::vector<PruningPointView> touching = FirstFrameViews(only_touching);
  const std::vector<PruningPointView> clearance = FirstFrameViews(near);
  ASSERT_EQ(touching.size(), clearance.size());
  int clear_touching = 0, clear_clearance = 0;
  for (size_t i = 0; i < touching.size(); ++i) {
    clear_touching += touching[i].arm_clear;
    clear_clearance += clearance[i].arm_clear;
    if (clearance[i].arm_clear) EXPECT_TRUE(touching[i].arm_clear) << "point " << i;
    EXPECT_EQ(clearance[i].approach_clear, touching[i].approach_clear) << "point " << i;
  }
  EXPECT_GE(clear_clearance, 1);
  EXPECT_LT(clear_clearance, clear_touching);
  // The run's contacts are the real parts' (the grown ones only serve the check).
  Simulator sim(near, Urdf());
  RenderOutput out;
  sim.Render(&out, nullptr);
  sim.ProjectPruningPoints();
  EXPECT_TRUE(sim.contacts().empty());
}

TEST(SimulatorTest, TheTurnedApproachEndsWithTheBladeOnTheCutPlaneAndThePointOnTheTcp) {
  Simulator sim(SimConfig(), Urdf());
  RenderOutput out;
  sim.Render(&out, nullptr);
  const ApproachCheckParams& a = sim.config().approach;
  const Eigen::VectorXd q = sim.controller().position();
  const Eigen::Vector3d blade_in_camera =
      (sim.arm().LinkPose("camera_color_optical_frame", q).inverse() *
       sim.arm().LinkPose("shear_blade", q))
          .linear()
          .col(2);
  ApproachOrientation held, turned, tilted;
  turned.turn_blade = tilted.turn_blade = true;
  tilted.cut_angle = 0.35;
  int checked = 0;
  for (const PruningPointView& v : sim.ProjectPruningPoints(sim.last_capture(), turned)) {
    if (!v.in_view || v.depth < 0.3) continue;
    const Eigen::Isometry3d& wMc0 = sim.last_capture().wMc;
    const std::vector<Eigen::Isometry3d> plain = sim.ApproachPoses(wMc0, v, held);
    ASSERT_EQ(plain.size(), static_cast<size_t>(a.centring_samples + 1 + a.advance_samples));
    for (const ApproachOrientation& o : {turned, tilted}) {
      const std::vector<Eigen::Isometry3d> poses = sim.ApproachPoses(wMc0, v, o);
      ASSERT_EQ(poses.size(), static_cast<size_t>(a.centring_samples + 1 + a.turn_samples));
      for (int k = 0; k <= a.centring_samples; ++k) {  // centring: orientation held
        EXPECT_TRUE(poses[k].isApprox(plain[k], 1e-12));
      }
      const Eigen::Isometry3d& last = poses.back();
      const Eigen::Vector3d point_in_camera = last.inverse() * v.position;
      EXPECT_LT((point_in_camera - Eigen::Vector3d(0, 0, a.stop_depth)).norm(), 1e-9);
      const Eigen::Vector3d cut =
          pruning_description::CutPlaneNormal(v.point.axis, Eigen::Vector3d::UnitZ(), o.cut_angle);
      EXPECT_LT(pruning_description::PlaneAngle(last.linear() * blade_in_camera, cut), 1e-9);
      EXPECT_TRUE(plain.back().linear().isApprox(wMc0.linear(), 1e-12));  // held: no turn
    }
    ++checked;
  }
  EXPECT_GE(checked, 3);
  // Some approaches stay clear when the blade turns (the campaign still has targets).
  int arm_clear = 0;
  for (const PruningPointView& v : sim.ProjectPruningPoints(sim.last_capture(), turned)) {
    arm_clear += v.arm_clear;
  }
  EXPECT_GE(arm_clear, 1);
}

TEST(SimulatorTest, WithWindTheArmCheckAllowsForTheSway) {
  // A storm (laterals' tips 20 cm, leaders' tops 50 cm): approaches clear of the trees as they
  // are meet a branch later in the period; the check at sway_phases phases refuses those, and
  // never clears one more.
  SimConfig windy;
  windy.wind.amplitude = 0.2;
  windy.orchard.leader_sway = 2.5;
  SimConfig as_they_are = windy;
  as_they_are.approach.sway_phases = 0;
  int clear_now = 0, clear_all_phases = 0;
  const std::vector<PruningPointView> now = FirstFrameViews(as_they_are);
  const std::vector<PruningPointView> phases = FirstFrameViews(windy);
  ASSERT_EQ(now.size(), phases.size());
  for (size_t i = 0; i < now.size(); ++i) {
    clear_now += now[i].arm_clear;
    clear_all_phases += phases[i].arm_clear;
    if (phases[i].arm_clear) EXPECT_TRUE(now[i].arm_clear) << "point " << now[i].point.id;
  }
  EXPECT_GE(clear_all_phases, 1);
  EXPECT_LT(clear_all_phases, clear_now);
}

TEST(SimulatorTest, ShearDrivenIntoABranchReportsTheContact) {
  Simulator sim(SimConfig(), Urdf());
  RenderOutput out;
  sim.Render(&out, nullptr);
  // The visible pruning point nearest the image centre.
  const CameraIntrinsics& cam = sim.config().camera;
  const PruningPointView* best = nullptr;
  const std::vector<PruningPointView> views = sim.ProjectPruningPoints();
  for (const PruningPointView& v : views) {
    if (v.visible && (!best || std::hypot(v.u - cam.cx, v.v - cam.cy) <
                                   std::hypot(best->u - cam.cx, best->v - cam.cy)))
      best = &v;
  }
  ASSERT_NE(best, nullptr);
  // Put the shear's cutting point 2 cm beyond the branch axis (through the branch).
  const Eigen::Vector3d goal = best->position + Eigen::Vector3d(0, 0.02, 0);
  Eigen::Isometry3d wMt = sim.arm().LinkPose("pruner_tcp", sim.controller().position());
  wMt.translation() = goal;  // orientation held
  Eigen::VectorXd q;
  ASSERT_TRUE(sim.arm().SolvePose("pruner_tcp", wMt, sim.controller().position(), &q));
  ASSERT_LT((sim.arm().LinkPose("pruner_tcp", q).translation() - goal).norm(), 1e-4);
  sim.SetJointTarget(q);
  const std::string& branch = best->point.branch_name;
  EXPECT_EQ(branch, "tree_" + std::to_string(best->point.tree_id) + "/branch_" +
                        std::to_string(best->point.branch_id));
  bool touched = false;
  for (int k = 0; k < 300 && !touched; ++k) {
    sim.Step();
    for (const ContactInfo& c : sim.contacts()) {
      if (c.robot_link == "shear_link" && c.world_object == branch) touched = true;
    }
  }
  EXPECT_TRUE(touched) << "no shear_link contact with " << branch;
}

TEST(SimulatorTest, EachTrialDrawsItsSunFromItsSeedAndTheExposureHunts) {
  SimConfig config;
  config.light.per_trial = true;
  config.light.sun_elevation_min = 0.1;
  config.light.sun_elevation_max = 0.3;
  config.light.sun_strength_min = 1.2;
  config.light.sun_strength_max = 1.8;
  config.light.exposure_min = 0.7;
  config.light.exposure_max = 1.3;
  config.light.exposure_variation = 0.2;
  config.light.exposure_period = 2.0;
  Simulator sim(config, Urdf());
  const auto light_of = [&](uint32_t seed) {
    sim.Reset(seed, config.start_q);
    return sim.light();
  };
  const Light a = light_of(5), b = light_of(6), a_again = light_of(5);
  EXPECT_EQ(a.sun_direction, a_again.sun_direction);  // keyed on the seed alone
  EXPECT_EQ(a.exposure, a_again.exposure);
  EXPECT_NE(a.sun_direction, b.sun_direction);
  std::vector<float> exposures;
  for (uint32_t seed = 1; seed <= 20; ++seed) {
    const Light l = light_of(seed);
    const double elevation = std::asin(l.sun_direction.normalized().z());
    EXPECT_GE(elevation, 0.1 - 1e-6);
    EXPECT_LE(elevation, 0.3 + 1e-6);
    EXPECT_GE(l.sun_strength, 1.2f);
    EXPECT_LE(l.sun_strength, 1.8f);
    EXPECT_GE(l.exposure, 0.7f * 0.8f - 1e-6f);
    EXPECT_LE(l.exposure, 1.3f * 1.2f + 1e-6f);
    // Over a period the gain hunts by +-20 %, around the trial's own.
    float lo = l.exposure, hi = l.exposure;
    for (int k = 0; k < 60; ++k) {
      sim.Step();
      lo = std::min(lo, sim.light().exposure);
      hi = std::max(hi, sim.light().exposure);
    }
    EXPECT_NEAR(hi / lo, 1.2 / 0.8, 0.02) << "seed " << seed;
    EXPECT_EQ(sim.light().sun_direction, l.sun_direction);  // the sun stands still in a trial
    exposures.push_back(l.exposure);
  }
  EXPECT_NE(exposures.front(), exposures.back());
  // Without per_trial: the configured sun, whatever the seed.
  Simulator flat(SimConfig(), Urdf());
  flat.Reset(5, flat.config().start_q);
  EXPECT_EQ(flat.light().sun_direction, Eigen::Vector3f(0.4f, -0.5f, 0.77f));
  EXPECT_EQ(flat.light().exposure, 1.0f);
  EXPECT_EQ(DescribeLight(flat.light()),
            "sun 50.3 deg up, azimuth -51.3 deg, strength 1.00, exposure 1.00");
}

// A cut takes the lateral beyond it out of the render and the collision world: where the cut
// part was in front of the camera the depth image now sees past it, and the point is gone
// from the ground truth.
TEST(SimulatorTest, ACutBranchLeavesTheImageAndTheGroundTruth) {
  Simulator sim(SimConfig(), Urdf());
  RenderOutput before;
  sim.Render(&before, nullptr);
  const CameraIntrinsics& cam = sim.config().camera;
  // A visible point whose lateral, beyond the cut, covers some pixels in front of the row.
  const Eigen::Isometry3d cMw = sim.last_capture().wMc.inverse();
  for (const PruningPointView& v : sim.ProjectPruningPoints()) {
    if (!v.visible) continue;
    // A pixel where the lateral, 5-15 cm beyond the cut, is the nearest thing.
    const Branch* lateral = nullptr;
    for (const Branch& b : sim.orchard().branches)
      if (b.id == v.point.branch_id) lateral = &b;
    ASSERT_NE(lateral, nullptr);
    int i = -1, j = -1;
    float depth_before = 0.0f;
    for (const Eigen::Vector3d& p : lateral->points) {
      const double from_cut = (p - v.point.axis_point).norm();
      const Eigen::Vector3d c = cMw * p;
      if (from_cut < 0.05 || from_cut > 0.15 || c.z() <= 0.1) continue;
      const int pi = static_cast<int>(std::lround(cam.fx * c.x() / c.z() + cam.cx));
      const int pj = static_cast<int>(std::lround(cam.fy * c.y() / c.z() + cam.cy));
      if (pi < 0 || pj < 0 || pi >= cam.width || pj >= cam.height) continue;
      const float d = before.depth[pj * cam.width + pi];
      if (std::abs(d - c.z()) > 0.03) continue;  // something else in front
      i = pi;
      j = pj;
      depth_before = d;
      break;
    }
    if (i < 0) continue;
    CutResult result;
    std::string message;
    ASSERT_TRUE(sim.CutAtPruningPoint(v.point.id, &result, &message)) << message;
    sim.Step();
    RenderOutput after;
    sim.Render(&after, nullptr);
    EXPECT_GT(after.depth[j * cam.width + i], depth_before + 0.05)
        << "the cut part still renders at pixel (" << i << ", " << j << ")";
    for (const PruningPointView& w : sim.ProjectPruningPoints())
      EXPECT_NE(w.point.id, v.point.id) << "the cut point is still in the ground truth";
    EXPECT_FALSE(sim.CutAtPruningPoint(v.point.id, &result, &message));
    // A reset that keeps the world keeps the cut; a plain one grows the tree anew.
    const auto listed = [&sim](uint32_t id) {
      for (const PruningPointGt& p : sim.orchard().pruning_points)
        if (p.id == id) return true;
      return false;
    };
    sim.Reset(sim.seed(), sim.config().start_q, 0.0, /*keep_world=*/true);
    EXPECT_FALSE(listed(v.point.id));
    sim.Reset(sim.seed(), sim.config().start_q);
    EXPECT_TRUE(listed(v.point.id));
    return;
  }
  FAIL() << "no visible lateral in front of the row in the default view";
}

// ValidateSimConfig refuses `config` with a message that names `key`.
void ExpectRefusalNaming(const SimConfig& config, const std::string& key) {
  try {
    ValidateSimConfig(config);
    ADD_FAILURE() << "a bad " << key << " was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}

TEST(SimulatorTest, BadConfigurationNamesTheKey) {
  SimConfig config;
  config.velocity_scale = -1;
  ExpectRefusalNaming(config, "controller/velocity_scale");
  config = SimConfig();
  config.occluder.mode = "swing";
  ExpectRefusalNaming(config, "occluder/mode");
  config = SimConfig();
  config.renderer.egl_device = "glx";
  EXPECT_THROW(ValidateSimConfig(config), std::invalid_argument);
  config = SimConfig();
  config.light.sun_elevation_max = 2.0;  // beyond the zenith
  ExpectRefusalNaming(config, "light/sun_elevation_min,sun_elevation_max");
  config = SimConfig();
  config.approach.arm_clearance = -0.005;
  ExpectRefusalNaming(config, "approach/arm_clearance");
  config = SimConfig();
  config.renderer.shadow_map_size = 16;
  EXPECT_THROW(ValidateSimConfig(config), std::invalid_argument);
  config = SimConfig();
  config.orchard.num_trees = 0;
  EXPECT_THROW(Simulator(config, Urdf()), std::invalid_argument);
  config = SimConfig();
  config.start_q[2] = 7.0;  // beyond 2 pi (SimConfig's default limits; the YAML's elbow: pi)
  try {
    Simulator simulator(config, Urdf());
    FAIL() << "a start pose beyond the elbow's limit accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("~start_joint_positions (pruning_sim.yaml): elbow_joint "
                                         "at 7 rad is outside its limits"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace pruning_sim
