#include "pruning_sim/simulator.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

#include "pruning_description/cut_plane.h"
#include "pruning_description/param_reader.h"
#include "pruning_sim/seeded_rng.h"

namespace pruning_sim {
Eigen::VectorXd DefaultStartPose() {
  Eigen::VectorXd q(6);
  q << 0.451293, -2.382420, 2.498280, -0.115853, 0.451293, -1.570796;
  return q;
}

std::vector<std::string> SimConfigErrors(const SimConfig& c) {
  pruning_description::ParamChecks checks;
  checks.Check(c.dt > 0 && c.dt <= 1.0, "dt", "must be in (0, 1] s", c.dt);
  checks.Check(c.start_q.size() == 6, "start_joint_positions", "needs 6 values", c.start_q.size());
  for (int i = 0; i < c.start_q.size(); ++i) {
    checks.Check(std::isfinite(c.start_q[i]), "start_joint_positions", "must be finite",
                 c.start_q[i]);
  }
  checks.Add(OrchardParamErrors(c.orchard));
  checks.Check(c.camera.width > 0 && c.camera.height > 0, "camera/image_width,image_height",
               "must be > 0", c.camera.width);
  checks.Check(c.camera.fx > 0 && c.camera.fy > 0, "camera/fx,fy", "must be > 0", c.camera.fx);
  checks.Check(c.depth.min_z > 0 && c.depth.max_z > c.depth.min_z, "camera/depth/min_z,max_z",
               "need 0 < min_z < max_z", c.depth.min_z);
  checks.Check(c.depth.baseline > 0, "camera/depth/baseline", "must be > 0", c.depth.baseline);
  checks.Check(c.depth.subpixel >= 0, "camera/depth/subpixel", "must be >= 0", c.depth.subpixel);
  checks.Check(c.depth.noise_factor >= 0, "camera/depth/noise_factor", "must be >= 0",
               c.depth.noise_factor);
  checks.Check(c.depth.depth_unit > 0, "camera/depth/depth_unit", "must be > 0",
               c.depth.depth_unit);
  checks.Check(c.depth.max_z / c.depth.depth_unit <= 65535.0, "camera/depth/max_z",
               "must fit 16 bits of depth_unit", c.depth.max_z);
  checks.Check(c.joint_limits.size() == 6, "joint_limits", "needs the 6 UR joints",
               c.joint_limits.size());
  for (const JointLimit& l : c.joint_limits) {
    checks.Check(l.max_position > l.min_position, "joint_limits/*/max_position",
                 "must be > min_position", l.max_position);
    checks.Check(l.max_velocity > 0, "joint_limits/*/max_velocity", "must be > 0", l.max_velocity);
    checks.Check(l.max_acceleration > 0, "joint_limits/*/max_acceleration", "must be > 0",
                 l.max_acceleration);
  }
  checks.Check(c.velocity_scale > 0 && c.velocity_scale <= 1.0, "controller/velocity_scale",
               "must be in (0, 1]", c.velocity_scale);
  checks.Check(c.acceleration_scale > 0 && c.acceleration_scale <= 1.0,
               "controller/acceleration_scale", "must be in (0, 1]", c.acceleration_scale);
  checks.Check(c.joint_servo.lookahead_time >= 0.03 && c.joint_servo.lookahead_time <= 0.2,
               "controller/servoj_lookahead_time",
               "must be in [0.03, 0.2] s (ur_robot_driver's range)", c.joint_servo.lookahead_time);
  checks.Check(c.joint_servo.gain >= 100 && c.joint_servo.gain <= 2000, "controller/servoj_gain",
               "must be in [100, 2000] (ur_robot_driver's range)", c.joint_servo.gain);
  checks.Check(c.speed_scaling >= 0 && c.speed_scaling <= 1, "controller/speed_scaling",
               "must be in [0, 1]", c.speed_scaling);
  checks.Check(c.wind.amplitude >= 0 && c.wind.amplitude <= 0.5, "wind/amplitude",
               "must be in [0, 0.5] m", c.wind.amplitude);
  checks.Check(c.wind.frequency >= 0 && c.wind.frequency <= 10, "wind/frequency",
               "must be in [0, 10] Hz", c.wind.frequency);
  const OccluderParams& o = c.occluder;
  checks.Check(o.length > 0, "occluder/length", "must be > 0", o.length);
  checks.Check(o.diameter > 0, "occluder/diameter", "must be > 0", o.diameter);
  checks.Check(o.sweep >= 0, "occluder/sweep", "must be >= 0", o.sweep);
  checks.Check(o.period > 0, "occluder/period", "must be > 0", o.period);
  checks.Check(o.mode == "sweep" || o.mode == "crossing", "occluder/mode",
               "must be sweep or crossing", o.mode);
  checks.Check(o.crossing_gap_min > 0 && o.crossing_gap_max >= o.crossing_gap_min,
               "occluder/crossing_gap_min,crossing_gap_max", "must be 0 < min <= max",
               o.crossing_gap_min);
  checks.Check(o.crossing_time_min >= 0 && o.crossing_time_max >= o.crossing_time_min,
               "occluder/crossing_time_min,crossing_time_max", "must be 0 <= min <= max",
               o.crossing_time_min);
  checks.Check(o.crossing_tilt_max >= 0 && o.crossing_tilt_max < 0.5 * M_PI,
               "occluder/crossing_tilt_max", "must be in [0, pi/2)", o.crossing_tilt_max);
  checks.Check(o.crossing_speed > 0, "occluder/crossing_speed", "must be > 0", o.crossing_speed);
  checks.Check(c.calibration_board.inner_columns >= 1 && c.calibration_board.inner_rows >= 1,
               "calibration_board/inner_columns,inner_rows", "must be >= 1",
               c.calibration_board.inner_columns);
  checks.Check(c.calibration_board.square > 0 && c.calibration_board.square < 0.5,
               "calibration_board/square", "must be in (0, 0.5) m", c.calibration_board.square);
  checks.Check(c.approach.corridor_radius > 0 && c.approach.corridor_radius <= 0.1,
               "approach/corridor_radius", "must be in (0, 0.1]", c.approach.corridor_radius);
  checks.Check(c.approach.centring_samples >= 1 && c.approach.centring_samples <= 100,
               "approach/centring_samples", "must be in [1, 100]", c.approach.centring_samples);
  checks.Check(c.approach.end_margin > c.approach.corridor_radius && c.approach.end_margin <= 0.5,
               "approach/end_margin", "must be > approach/corridor_radius and <= 0.5",
               c.approach.end_margin);
  checks.Check(c.approach.stop_depth > 0.0 && c.approach.stop_depth <= 1.0, "approach/stop_depth",
               "must be in (0, 1]", c.approach.stop_depth);
  checks.Check(c.approach.advance_samples >= 1 && c.approach.advance_samples <= 100,
               "approach/advance_samples", "must be in [1, 100]", c.approach.advance_samples);
  checks.Check(c.approach.turn_samples >= 1 && c.approach.turn_samples <= 200,
               "approach/turn_samples", "must be in [1, 200]", c.approach.turn_samples);
  checks.Check(c.approach.arm_clearance >= 0.0 && c.approach.arm_clearance <= 0.1,
               "approach/arm_clearance", "must be in [0, 0.1]", c.approach.arm_clearance);
  checks.Check(c.approach.sway_phases >= 0 && c.approach.sway_phases <= 32, "approach/sway_phases",
               "must be in [0, 32]", c.approach.sway_phases);
  checks.Check(c.renderer.near_clip > 0 && c.renderer.far_clip > c.renderer.near_clip,
               "renderer/near_clip,far_clip", "need 0 < near_clip < far_clip",
               c.renderer.near_clip);
  checks.Check(c.renderer.near_clip < c.depth.min_z, "renderer/near_clip",
               "must be < camera/depth/min_z", c.renderer.near_clip);
  const LightParams& l = c.light;
  checks.Check(l.sun_direction.allFinite() && l.sun_direction.norm() > 1e-6, "light/sun_direction",
               "must be a finite, non-zero vector", l.sun_direction.norm());
  checks.Check(l.sun_elevation_min >= 0 && l.sun_elevation_max >= l.sun_elevation_min &&
                   l.sun_elevation_max <= 0.5 * M_PI,
               "light/sun_elevation_min,sun_elevation_max", "must be 0 <= min <= max <= pi/2",
               l.sun_elevation_min);
  checks.Check(l.sun_azimuth_max >= l.sun_azimuth_min && l.sun_azimuth_min >= -2 * M_PI &&
                   l.sun_azimuth_max <= 2 * M_PI,
               "light/sun_azimuth_min,sun_azimuth_max", "must be -2 pi <= min <= max <= 2 pi",
               l.sun_azimuth_min);
  checks.Check(l.sun_strength_min >= 0 && l.sun_strength_max >= l.sun_strength_min &&
                   l.sun_strength_max <= 10,
               "light/sun_strength_min,sun_strength_max", "must be 0 <= min <= max <= 10",
               l.sun_strength_min);
  checks.Check(l.exposure_min > 0 && l.exposure_max >= l.exposure_min && l.exposure_max <= 10,
               "light/exposure_min,exposure_max", "must be 0 < min <= max <= 10", l.exposure_min);
  checks.Check(l.exposure_variation >= 0 && l.exposure_variation < 1, "light/exposure_variation",
               "must be in [0, 1)", l.exposure_variation);
  checks.Check(l.exposure_period > 0, "light/exposure_period", "must be > 0 s", l.exposure_period);
  const RendererOptions& ro = c.renderer;
  checks.Check(ro.shadow_map_size >= 64 && ro.shadow_map_size <= 8192, "renderer/shadow_map_size",
               "must be in [64, 8192]", ro.shadow_map_size);
  checks.Check(ro.shadow_extent > 0 && ro.shadow_extent <= 50, "renderer/shadow_extent",
               "must be in (0, 50] m", ro.shadow_extent);
  checks.Check(ro.shadow_look_ahead >= 0 && ro.shadow_look_ahead <= 50,
               "renderer/shadow_look_ahead", "must be in [0, 50] m", ro.shadow_look_ahead);
  const std::string& d = c.renderer.egl_device;
  checks.Check(d == "auto" || d == "device" || d == "surfaceless", "renderer/egl_device",
               "must be auto | device | surfaceless", d);
  return checks.errors();
}

void ValidateSimConfig(const SimConfig& config) {
  const std::vector<std::string> errors = SimConfigErrors(config);
  if (errors.empty()) return;
  std::string message;
  for (const std::string& error : errors) message += (message.empty() ? "" : "; ") + error;
  throw std::invalid_argument(message + " (pruning_sim.yaml)");
}

Simulator::Simulator(const SimConfig& config, const std::string& urdf_xml) : config_(config) {
  ValidateSimConfig(config_);
  config_.renderer.camera = config_.camera;
  arm_.reset(new ArmModel(urdf_xml));
  try {  // the blade plane's normal as the camera sees it, for the turn_blade check
    blade_in_camera_ =
        arm_->FixedTransform("camera_color_optical_frame", config_.approach.blade_frame)
            .linear()
            .col(2);
  } catch (const std::exception& error) {
    throw std::invalid_argument(
        "approach/blade_frame (pruning_sim.yaml): " + std::string(error.what()) + " in the URDF");
  }
  std::vector<JointLimit> limits = config_.joint_limits;
  for (JointLimit& l : limits) {
    l.max_velocity *= config_.velocity_scale;
    l.max_acceleration *= config_.acceleration_scale;
  }
  // The servo tick nearest the UR's 2 ms that divides the camera period (1/30 s: 17 ticks of
  // 1.96 ms): every frame, and every trial whenever it starts, sees the same tick phase.
  const double ticks_per_frame = std::max(1.0, std::round(config_.dt / TrajectoryExecutor::kTick));
  executor_.reset(
      new TrajectoryExecutor(limits, config_.joint_servo, config_.dt / ticks_per_frame));
  executor_->SetSpeedScaling(config_.speed_scaling);
  const std::string outside = executor_->CheckPositionLimits(config_.start_q);
  if (!outside.empty()) {
    throw std::invalid_argument("~start_joint_positions (pruning_sim.yaml): " + outside);
  }
  time_ = capture_time(frame_);
  renderer_.reset(new Renderer(config_.renderer));
  const std::vector<CollisionPart> parts = arm_->CollisionParts(config_.contact_excluded_links);
  collision_.reset(new CollisionScene);
  collision_->SetRobot(parts);
  if (config_.approach.arm_clearance > 0) {
    clearance_collision_.reset(new CollisionScene);
    clearance_collision_->SetRobot(GrownParts(parts, config_.approach.arm_clearance));
  }
  Reset(config_.seed, config_.start_q);
}

Simulator::~Simulator() = default;

void Simulator::Reset(uint32_t seed, const Eigen::VectorXd& q, double start_time, bool keep_world) {
  if (start_time > time_) {
    // The first frame of the new world is captured at start_time (rounded up to a frame).
    frame_ = static_cast<uint64_t>(std::ceil(start_time / config_.dt - 1e-9)) - 1;
    time_ = capture_time(frame_);
    executor_->JumpTo(time_);
  }
  seed_ = seed;
  reset_frame_ = frame_;
  if (!keep_world) orchard_ = GenerateOrchard(config_.orchard, seed);
  noiser_.reset(new DepthNoiser(config_.depth, config_.camera.fx, seed));
  crossing_ = OccluderCrossing();
  BuildScene();
  DrawLight();
  executor_->Reset(q);
  last_capture_ = CaptureState();
  UpdateDynamic();
}

// The orchard's render meshes and collision world, with the occluder and the calibration board
// where they are enabled (at Reset, and again after a cut changed the orchard).
void Simulator::BuildScene() {
  renderer_->ClearMeshes();
  for (const Mesh& mesh : orchard_.BuildMeshes()) renderer_->AddMesh(mesh);
  collision_->SetWorld(orchard_);
  if (clearance_collision_) clearance_collision_->SetWorld(orchard_);
  occluder_mesh_ = occluder_object_ = -1;
  if (config_.occluder.enabled) {
    // Modelled in its own frame (centre at the origin), moved by OccluderPose().
    const OccluderParams& o = config_.occluder;
    const Eigen::Vector3d half(0.0, 0.0, 0.5 * o.length);
    Mesh mesh;
    Appearance bark;
    bark.color = Eigen::Vector3f(0.55f, 0.45f, 0.37f);
    const SwayMode none;
    AppendTube({-half, Eigen::Vector3d(0.01, 0, 0), half},
               {0.5 * o.diameter, 0.45 * o.diameter, 0.35 * o.diameter},
               {{none, none}, {none, none}, {none, none}}, config_.orchard.tube_sides, bark, &mesh);
    occluder_mesh_ = renderer_->AddMesh(mesh);
    CollisionCylinder c;
    c.name = "occluder";
    c.p0 = -half;
    c.p1 = half;
    c.radius = 0.5 * o.diameter;
    // Both worlds hold the same objects in the same order: one handle names it in each.
    occluder_object_ = collision_->AddWorldCylinder(c);
    if (clearance_collision_) clearance_collision_->AddWorldCylinder(c);
  }
  if (config_.calibration_board.enabled) {
    const CalibrationBoardParams& b = config_.calibration_board;
    Mesh board;
    AppendChessboard(b.inner_columns, b.inner_rows, b.square, &board);
    Eigen::Isometry3d wMo = Eigen::Isometry3d::Identity();
    wMo.linear() = (Eigen::AngleAxisd(b.rpy.z(), Eigen::Vector3d::UnitZ()) *
                    Eigen::AngleAxisd(b.rpy.y(), Eigen::Vector3d::UnitY()) *
                    Eigen::AngleAxisd(b.rpy.x(), Eigen::Vector3d::UnitX()))
                       .toRotationMatrix();
    wMo.translation() = b.xyz;
    renderer_->SetModelPose(renderer_->AddMesh(board), wMo);
  }
}

bool Simulator::CutAtPruningPoint(uint32_t point_id, CutResult* result, std::string* message) {
  if (!pruning_sim::CutAtPruningPoint(point_id, &orchard_, result, message)) return false;
  if (crossing_.point_id == static_cast<int64_t>(point_id)) crossing_ = OccluderCrossing();
  BuildScene();
  // The occluder (a moving part) stands where it stood: its pose of now again.
  UpdateDynamic();
  return true;
}

Eigen::Vector3d SunDirection(double elevation, double azimuth) {
  return Eigen::Vector3d(std::cos(elevation) * std::cos(azimuth),
                         std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
}

std::string DescribeLight(const Light& light) {
  const Eigen::Vector3d d = light.sun_direction.cast<double>().normalized();
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(1);
  os << "sun " << std::asin(d.z()) * 180.0 / M_PI << " deg up, azimuth "
     << std::atan2(d.y(), d.x()) * 180.0 / M_PI << " deg, strength ";
  os.precision(2);
  os << light.sun_strength << ", exposure " << light.exposure;
  return os.str();
}

void Simulator::DrawLight() {
  const LightParams& l = config_.light;
  trial_light_ = Light();
  // Normalised by the renderer, in float, as the flat light always was: the same images.
  trial_light_.sun_direction = l.sun_direction.cast<float>();
  trial_light_.sun_strength = static_cast<float>(l.sun_strength_min);
  trial_light_.exposure = static_cast<float>(l.exposure_min);
  exposure_phase_ = 0.0;
  if (!l.per_trial) return;
  // Its own stream: the world and every other draw stay what they are without it.
  SeededRng rng(seed_ ^ 0x68e31da4u);
  const double elevation = rng.Uniform(l.sun_elevation_min, l.sun_elevation_max);
  const double azimuth = rng.Uniform(l.sun_azimuth_min, l.sun_azimuth_max);
  trial_light_.sun_direction = SunDirection(elevation, azimuth).cast<float>();
  trial_light_.sun_strength =
      static_cast<float>(rng.Uniform(l.sun_strength_min, l.sun_strength_max));
  trial_light_.exposure = static_cast<float>(rng.Uniform(l.exposure_min, l.exposure_max));
  exposure_phase_ = rng.Uniform(0.0, 2.0 * M_PI);
}

CommandVerdict Simulator::ReceiveTrajectory(const TrajectoryCommand& command,
                                            std::string* message) {
  return executor_->Receive(command, time_, message);
}

void Simulator::SetJointTarget(const Eigen::VectorXd& q) {
  TrajectoryCommand command;
  command.points.resize(1);
  command.points[0].time_from_start = config_.dt;
  command.points[0].positions = q;
  std::string message;
  if (executor_->Receive(command, time_, &message) != CommandVerdict::kAccepted) {
    throw std::invalid_argument("SetJointTarget: " + message);
  }
}

bool Simulator::PlaceOccluderCrossing(uint32_t target_id, std::string* message) {
  const OccluderParams& o = config_.occluder;
  if (!o.enabled || o.mode != "crossing") {
    *message = "the occluder is not in crossing mode (occluder/enabled true, mode crossing)";
    return false;
  }
  const auto point = std::find_if(orchard_.pruning_points.begin(), orchard_.pruning_points.end(),
                                  [&](const PruningPointGt& p) { return p.id == target_id; });
  if (point == orchard_.pruning_points.end()) {
    *message = "no pruning point " + std::to_string(target_id) + " in this world";
    return false;
  }
  const Eigen::Vector3d target = PruningPointPosition(*point, trial_time());
  const Eigen::Vector3d sight = (target - CameraPose().translation()).normalized();
  Eigen::Vector3d across = sight.cross(Eigen::Vector3d::UnitZ());
  across = across.norm() > 1e-6 ? across.normalized() : Eigen::Vector3d::UnitX();
  // Its own stream (the orchard's draws stay as they are), keyed on the seed and the target.
  SeededRng rng(seed_ ^ 0x27d4eb2fu ^ (target_id * 0x9e3779b9u));
  const double gap = rng.Uniform(o.crossing_gap_min, o.crossing_gap_max);
  crossing_.time = rng.Uniform(o.crossing_time_min, o.crossing_time_max);
  const double tilt = rng.Uniform(-o.crossing_tilt_max, o.crossing_tilt_max);
  const double side = rng.Uniform(0.0, 1.0) < 0.5 ? -1.0 : 1.0;
  crossing_.centre = target - gap * sight;
  crossing_.velocity = side * o.crossing_speed * across;
  crossing_.orientation =
      Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                         Eigen::AngleAxisd(tilt, sight) * Eigen::Vector3d::UnitZ())
          .toRotationMatrix();
  crossing_.point_id = target_id;
  UpdateDynamic();
  return true;
}

Eigen::Isometry3d Simulator::OccluderPose() const {
  const OccluderParams& o = config_.occluder;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  if (o.mode == "crossing") {
    if (crossing_.point_id < 0) {
      t.translation() = Eigen::Vector3d(0.0, 0.0, -100.0);  // out of every view and contact
    } else {
      t.linear() = crossing_.orientation;
      t.translation() = crossing_.centre + (trial_time() - crossing_.time) * crossing_.velocity;
    }
    return t;
  }
  t.linear() = Eigen::AngleAxisd(o.tilt, Eigen::Vector3d::UnitY()).toRotationMatrix();
  t.translation() = Eigen::Vector3d(
      o.x_center + o.sweep * std::sin(2.0 * M_PI * trial_time() / o.period), o.y, o.z_center);
  return t;
}

void Simulator::UpdateDynamic() {
  renderer_->SetWind(config_.wind.amplitude, config_.wind.frequency, trial_time());
  Light light = trial_light_;
  if (config_.light.exposure_variation > 0) {
    light.exposure *= static_cast<float>(
        1.0 +
        config_.light.exposure_variation *
            std::sin(2.0 * M_PI * trial_time() / config_.light.exposure_period + exposure_phase_));
  }
  renderer_->SetLight(light);
  if (config_.wind.amplitude > 0)
    collision_->ApplyWind(config_.wind.amplitude, config_.wind.frequency, trial_time());
  if (occluder_mesh_ >= 0) {
    const Eigen::Isometry3d pose = OccluderPose();
    renderer_->SetModelPose(occluder_mesh_, pose);
    collision_->SetWorldCylinderPose(occluder_object_, pose);
  }
  collision_->UpdateRobot(arm_->LinkPoses(executor_->position()));
  contacts_ = collision_->Query();
}

void Simulator::Step() {
  ++frame_;
  AdvanceTo(capture_time(frame_));
}

void Simulator::AdvanceTo(double t) {
  if (t < time_ - 1e-9) throw std::invalid_argument("Simulator::AdvanceTo: time runs forward only");
  if (t <= time_ + 1e-12) return;  // nothing moved since the last update
  executor_->AdvanceTo(t);
  time_ = std::max(time_, t);
  UpdateDynamic();
}

void Simulator::Render(RenderOutput* out, std::vector<uint16_t>* depth_counts) {
  last_capture_.wMc = CameraPose();
  last_capture_.wMt = LinkPose("pruner_tcp");
  last_capture_.max_joint_speed = executor_->velocity().cwiseAbs().maxCoeff();
  last_capture_.trial_time = trial_time();
  renderer_->Render(last_capture_.wMc, out);
  last_capture_.depth = out->depth;
  // Noise keyed on the seed and the frame counted from the reset: reruns are identical.
  if (depth_counts) noiser_->Apply(out->depth, frame_ - reset_frame_, depth_counts);
}

Eigen::Vector3d Simulator::PruningPointPosition(const PruningPointGt& p, double trial_time) const {
  return p.position + SwayOffset(p.sway.first, p.sway.second, config_.wind.amplitude,
                                 config_.wind.frequency, trial_time);
}

std::vector<std::pair<uint32_t, Eigen::Vector3d>> Simulator::MovingPruningPoints(
    double trial_time) const {
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> out;
  if (config_.wind.amplitude <= 0) return out;
  for (const PruningPointGt& p : orchard_.pruning_points)
    out.emplace_back(p.id, PruningPointPosition(p, trial_time));
  return out;
}

std::vector<PruningPointView> Simulator::ProjectPruningPoints(
    const CaptureState& capture, const ApproachOrientation& orientation) const {
  std::vector<PruningPointView> out;
  bool moved_robot = false;
  for (const PruningPointGt& p : orchard_.pruning_points) {
    PruningPointView view;
    view.point = p;
    Project(capture, PruningPointPosition(p, capture.trial_time), p.diameter, &view);
    if (view.in_view && view.depth > config_.approach.end_margin) {
      // The servo first centres the point at constant depth (the camera moves from c0 to
      // c1, orientation held), then advances: every line of sight on that way must be free,
      // from the camera up to end_margin before the point. Held orientation advances along
      // the centred line of sight (nothing more to check); a turning blade sweeps new ones.
      const std::vector<Eigen::Isometry3d> cameras = ApproachPoses(capture.wMc, view, orientation);
      const size_t sights =
          orientation.turn_blade ? cameras.size() : config_.approach.centring_samples + 1;
      view.approach_clear = true;
      for (size_t k = 0; k < sights && view.approach_clear; ++k) {
        const Eigen::Vector3d camera = cameras[k].translation();
        const Eigen::Vector3d towards = (view.position - camera).normalized();
        view.approach_clear =
            collision_->SweepClear(camera, view.position - config_.approach.end_margin * towards,
                                   config_.approach.corridor_radius);
      }
      view.arm_clear = view.approach_clear && ArmApproachClear(cameras, view);
      moved_robot = moved_robot || view.approach_clear;
    }
    out.push_back(view);
  }
  // The arm checks moved the collision scene's robot: back to the arm as it is, once.
  if (moved_robot) collision_->UpdateRobot(arm_->LinkPoses(executor_->position()));
  return out;
}

void Simulator::Project(const CaptureState& capture, const Eigen::Vector3d& world, double diameter,
                        PruningPointView* view) const {
  const CameraIntrinsics& cam = config_.camera;
  const Eigen::Vector3d pc = capture.wMc.inverse() * world;
  view->position = world;
  view->depth = pc.z();
  if (ProjectPoint(cam, pc, &view->u, &view->v) && pc.z() > config_.renderer.near_clip) {
    view->in_view = InImage(cam, view->u, view->v);
  }
  if (view->in_view && !capture.depth.empty()) {
    const int i = static_cast<int>(std::lround(view->u)),
              j = static_cast<int>(std::lround(view->v));
    const float d = capture.depth[static_cast<size_t>(j) * cam.width + i];
    // The surface seen at the point is the branch's own front face (about one radius nearer).
    view->visible = d <= 0.0f || d >= pc.z() - (0.5 * diameter + 0.02);
  }
}

bool Simulator::PointVisible(const CaptureState& capture, uint32_t id) const {
  for (const PruningPointGt& p : orchard_.pruning_points) {
    if (p.id != id) continue;
    PruningPointView view;
    Project(capture, PruningPointPosition(p, capture.trial_time), p.diameter, &view);
    return view.visible;
  }
  return false;
}

std::vector<Eigen::Isometry3d> Simulator::ApproachPoses(
    const Eigen::Isometry3d& wMc0, const PruningPointView& view,
    const ApproachOrientation& orientation) const {
  const ApproachCheckParams& a = config_.approach;
  // Centring at constant depth, orientation held (c0 -> c1), then advancing to stop_depth.
  const Eigen::Vector3d axis = wMc0.linear().col(2);
  const Eigen::Vector3d c0 = wMc0.translation();
  const Eigen::Vector3d c1 = view.position - view.depth * axis;
  std::vector<Eigen::Isometry3d> cameras;
  for (int k = 0; k <= a.centring_samples; ++k) {
    Eigen::Isometry3d wMc = wMc0;
    wMc.translation() = c0 + (c1 - c0) * (double(k) / a.centring_samples);
    cameras.push_back(wMc);
  }
  // The turn the servo makes on the way (identity with the orientation held).
  Eigen::AngleAxisd turn(0.0, Eigen::Vector3d::UnitZ());
  if (orientation.turn_blade) {
    const Eigen::Vector3d cut = pruning_description::CutPlaneNormal(
        view.point.axis, Eigen::Vector3d::UnitZ(), orientation.cut_angle);
    turn = Eigen::AngleAxisd(pruning_description::BladeAlignment(
        blade_in_camera_, wMc0.linear().transpose() * cut, Eigen::Vector3d::UnitZ()));
  }
  const int samples = orientation.turn_blade ? a.turn_samples : a.advance_samples;
  const Eigen::Vector3d c2 = view.position - a.stop_depth * axis;  // held: the end of the advance
  for (int k = 1; k <= samples; ++k) {
    const double share = double(k) / samples;
    Eigen::Isometry3d wMc = wMc0;
    if (orientation.turn_blade) {
      wMc.linear() = wMc0.linear() * Eigen::AngleAxisd(share * turn.angle(), turn.axis());
      const double depth = view.depth + (a.stop_depth - view.depth) * share;
      wMc.translation() = view.position - depth * wMc.linear().col(2);
    } else {
      wMc.translation() = c1 + (c2 - c1) * share;  // the held advance, as it always was
    }
    cameras.push_back(wMc);
  }
  return cameras;
}

bool Simulator::ArmApproachClear(const std::vector<Eigen::Isometry3d>& cameras,
                                 const PruningPointView& view) const {
  const ApproachCheckParams& a = config_.approach;
  const std::string& target_branch = view.point.branch_name;
  // The arm along the approach (IK from the arm as it is, pose after pose).
  std::vector<Eigen::VectorXd> arm_poses;
  Eigen::VectorXd q = executor_->position();
  for (const Eigen::Isometry3d& wMc : cameras) {
    if (!arm_->SolvePose("camera_color_optical_frame", wMc, q, &q)) {
      return false;  // the arm cannot carry the camera there: not an approach to choose
    }
    arm_poses.push_back(q);
  }
  // Against the trees as they are, and with wind at sway_phases phases of a period as well:
  // the run takes seconds, over which every branch passes through all of them.
  std::vector<double> world_times = {trial_time()};
  const bool wind = config_.wind.amplitude > 0;
  if (wind) {
    for (int j = 0; j < a.sway_phases; ++j) {
      world_times.push_back(trial_time() + j / (a.sway_phases * config_.wind.frequency));
    }
  }
  // The links' poses along the approach, once for every world phase and both collision worlds.
  std::vector<std::map<std::string, Eigen::Isometry3d>> link_poses;
  for (const Eigen::VectorXd& q_k : arm_poses) link_poses.push_back(arm_->LinkPoses(q_k));
  const auto clear_in = [&](CollisionScene* scene) {
    bool clear = true;
    for (size_t w = 0; w < world_times.size() && clear; ++w) {
      if (wind) scene->ApplyWind(config_.wind.amplitude, config_.wind.frequency, world_times[w]);
      for (size_t k = 0; k < link_poses.size() && clear; ++k) {
        scene->UpdateRobot(link_poses[k]);
        for (const ContactInfo& c : scene->Query()) {
          const bool shear = std::find(a.shear_links.begin(), a.shear_links.end(), c.robot_link) !=
                             a.shear_links.end();
          if (!(shear && c.world_object == target_branch)) clear = false;
        }
      }
    }
    // The trees back as they are now (the caller puts the arm back).
    if (wind) scene->ApplyWind(config_.wind.amplitude, config_.wind.frequency, trial_time());
    return clear;
  };
  if (!clear_in(collision_.get())) return false;
  if (!clearance_collision_) return true;
  // The grown arm, in the world as it is now: touching there is coming within the clearance.
  if (occluder_object_ >= 0) {
    clearance_collision_->SetWorldCylinderPose(occluder_object_, OccluderPose());
  }
  return clear_in(clearance_collision_.get());
}

Eigen::Isometry3d Simulator::CameraPose() const { return LinkPose("camera_color_optical_frame"); }

Eigen::Isometry3d Simulator::LinkPose(const std::string& link) const {
  return arm_->LinkPose(link, executor_->position());
}

}  // namespace pruning_sim
