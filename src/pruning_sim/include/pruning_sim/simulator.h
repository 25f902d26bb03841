// The simulated world: orchard, kinematic arm, joint control, contacts and RGB-D rendering.
#ifndef PRUNING_SIM_SIMULATOR_H_
#define PRUNING_SIM_SIMULATOR_H_

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pruning_sim/arm_model.h"
#include "pruning_sim/camera_model.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/orchard.h"
#include "pruning_sim/renderer.h"
#include "pruning_sim/trajectory_executor.h"

namespace pruning_sim {

// Branch sway of every lateral and sub-branch (tip displacement amplitude * sin(2 pi f t)).
struct WindParams {
  double amplitude = 0.0;  // [m] at the branch tips; 0 = still air
  double frequency = 0.5;  // [Hz]
};

// A branch that crosses the camera view, between the robot and the row.
struct OccluderParams {
  bool enabled = false;
  // "sweep": a fixed sweep across the row (y, x_center, z_center, tilt, sweep, period).
  // "crossing": out of the scene until Simulator::PlaceOccluderCrossing names the trial's
  // target, then once across the line of sight to it (the crossing_* values; docs/evaluation.md,
  // "Occlusion").
  std::string mode = "sweep";
  double y = 0.50;         // sweep: world y of its axis [m]
  double x_center = 0.10;  // sweep: world x at the middle of its sweep [m]
  double z_center = 1.20;  // sweep: world z of its middle [m]
  double length = 1.2;     // [m]
  double diameter = 0.03;  // [m]
  double tilt = 0.35;      // sweep: from vertical, about world y [rad]
  double sweep = 0.35;     // sweep: half-amplitude of its motion along x [m]
  double period = 8.0;     // sweep: of its motion [s]
  // crossing: drawn per trial from the seed, uniformly in [min, max]: how far in front of the
  // target (along the line of sight from the camera's pose when it is placed) its axis passes
  // [m], the trial time at which it passes the line of sight [s] and its axis' angle from the
  // vertical [rad]; it moves across the line of sight, horizontally, at crossing_speed [m/s],
  // from one side or the other (drawn too).
  double crossing_gap_min = 0.08, crossing_gap_max = 0.15;
  double crossing_time_min = 1.0, crossing_time_max = 3.0;
  double crossing_tilt_max = 0.4;
  double crossing_speed = 0.15;
};

// The sun and the camera's exposure (docs/evaluation.md, "Low sun and shadows"). Without
// per_trial the sun stands where sun_direction says, at sun_strength_min, exposure_min; with it
// every trial draws, from its seed, the sun's elevation above the horizon and its azimuth
// (from world +x towards +y) [rad], its strength and the exposure gain, uniformly in
// [min, max]. The exposure then varies in the trial as gain * (1 + exposure_variation *
// sin(2 pi t / exposure_period + phase)), the phase drawn too: an auto exposure that hunts.
struct LightParams {
  Eigen::Vector3d sun_direction = Eigen::Vector3d(0.4, -0.5, 0.77);  // towards the sun, world
  bool per_trial = false;
  double sun_elevation_min = 0.1, sun_elevation_max = 0.35;  // [rad]
  double sun_azimuth_min = -M_PI, sun_azimuth_max = M_PI;    // [rad]
  double sun_strength_min = 1.0, sun_strength_max = 1.0;
  double exposure_min = 1.0, exposure_max = 1.0;
  double exposure_variation = 0.0;  // relative, [0, 1)
  double exposure_period = 3.0;     // [s]
};

// A chessboard standing in the world, for the hand-eye calibration (render only: no contacts).
struct CalibrationBoardParams {
  bool enabled = false;
  int inner_columns = 7, inner_rows = 5;
  double square = 0.03;  // [m]
  // Pose of the board's frame (mesh.h, AppendChessboard) in the world: position [m] and
  // roll, pitch, yaw [rad] (URDF convention, R = Rz Ry Rx).
  Eigen::Vector3d xyz = Eigen::Vector3d(-0.09, 0.72, 1.26);
  Eigen::Vector3d rpy = Eigen::Vector3d(-M_PI / 2, 0.0, 0.0);
};

// ProjectPruningPoints' approach_clear: the lines of sight from the camera to the point stay
// free while the servo centres it (camera moving at constant depth, orientation held) and
// then advances along the optical axis. A nearer branch there hides the point on the way (a
// tracker loses it) or is hit by the shear.
struct ApproachCheckParams {
  double corridor_radius = 0.01;  // radius of the sphere swept along each line of sight [m]
  double end_margin = 0.03;       // the lines of sight end this far before the point [m]
  int centring_samples = 8;       // lines of sight checked along the centring move (+ 1)
  double stop_depth = 0.20;       // the servo stops with the point this far ahead of the camera [m]
  int advance_samples = 8;  // arm poses checked along the advance (+ 1), after the centring ones
  // ... and along an advance that turns the blade, whose arm sweeps more between two poses.
  int turn_samples = 24;
  // With wind the arm is also checked against the trees at this many evenly spaced phases of
  // one sway period (a swaying branch must not meet the arm at any of them); 0 = as they are.
  int sway_phases = 4;
  // The arm keeps at least this far [m] from everything it may not touch at every checked
  // pose: the servo flies the approach from what it sees, not the modelled path, and leaves it
  // by millimetres (docs/evaluation.md, "Collisions fail a trial"); 0 = touching only.
  double arm_clearance = 0.005;
  // The shear's links: the only robot parts allowed to touch the target's own branch.
  std::vector<std::string> shear_links = {"shear_link"};
  // The URDF link whose z is the blade plane's normal (an approach that turns the blade).
  std::string blade_frame = "shear_blade";
};

// The approach ProjectPruningPoints checks. By default the servo's plain one: orientation held.
// With turn_blade, the cut orientation's (docs/controller.md, "Cut orientation"): while it
// advances the camera turns, evenly, by the rotation that puts the blade plane on the cut
// plane with the least turn of the view (pruning_description::BladeAlignment), the cut plane
// being the point's branch axis tilted by cut_angle [rad], and keeps the point centred; every
// line of sight of that way is checked too.
struct ApproachOrientation {
  bool turn_blade = false;
  double cut_angle = 0.0;
};

// The unit vector towards a sun at elevation (above the horizon) and azimuth (from world +x
// towards +y) [rad].
Eigen::Vector3d SunDirection(double elevation, double azimuth);
// "sun 12.3 deg up, azimuth -120.0 deg, strength 1.50, exposure 0.93", for logs.
std::string DescribeLight(const Light& light);

// The default start pose of config/pruning_sim.yaml: camera_color_optical_frame at world
// (0, 0.30, 1.20) looking horizontally along +y at the middle tree.
Eigen::VectorXd DefaultStartPose();

// Everything the simulator core needs; filled and validated by the node (or a test).
struct SimConfig {
  uint32_t seed = 1;                             // orchard seed
  double dt = 1.0 / 30.0;                        // control period = camera frame period [s]
  Eigen::VectorXd start_q = DefaultStartPose();  // ArmJointNames() order [rad]
  OrchardParams orchard;
  CameraIntrinsics camera = pruning_description::D435Intrinsics640x480();
  DepthModel depth;
  std::vector<JointLimit> joint_limits = std::vector<JointLimit>(6);  // ArmJointNames() order
  double velocity_scale = 1.0;      // fraction of max_velocity the controller uses
  double acceleration_scale = 1.0;  // fraction of max_acceleration
  JointServoParams joint_servo;     // the UR joint servo's lag (servoj)
  double speed_scaling = 1.0;       // initial speed scaling factor [0, 1]
  std::vector<std::string> contact_excluded_links = {"world", "warthog_base_link"};
  WindParams wind;
  OccluderParams occluder;
  CalibrationBoardParams calibration_board;
  ApproachCheckParams approach;
  LightParams light;
  RendererOptions renderer;  // camera is overwritten with `camera`
};

// One "<key>: <rule>, got <value>" message per bad value, keys as in pruning_sim.yaml
// (e.g. "controller/velocity_scale"); empty when the configuration is valid.
std::vector<std::string> SimConfigErrors(const SimConfig& config);
// Throws std::invalid_argument with every one of SimConfigErrors.
void ValidateSimConfig(const SimConfig& config);

// A pruning point with its projection into the last rendered image.
struct PruningPointView {
  PruningPointGt point;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // current (wind-displaced), world [m]
  double u = 0.0, v = 0.0;                             // [px]
  double depth = 0.0;                                  // along the optical axis [m]
  bool in_view = false;
  bool visible = false;
  bool approach_clear = false;  // in view and the approach corridor is free (ApproachCheckParams)
  // approach_clear, and the arm that carries the camera along that approach (by IK) touches
  // nothing but the target's branch, and that only with the shear.
  bool arm_clear = false;
};

// What a camera frame saw, kept to answer questions about that frame later (with camera
// latency, frames are published after the arm has moved on).
struct CaptureState {
  Eigen::Isometry3d wMc = Eigen::Isometry3d::Identity();  // camera_color_optical_frame
  Eigen::Isometry3d wMt = Eigen::Isometry3d::Identity();  // pruner_tcp
  double max_joint_speed = 0.0;  // largest |joint velocity| of the arm [rad/s]
  std::vector<float> depth;      // clean depth [m]
  double trial_time = 0.0;       // since the last Reset [s]
};

// Owns the world; single-threaded (the renderer's GL context belongs to the calling thread).
class Simulator {
 public:
  Simulator(const SimConfig& config, const std::string& urdf_xml);
  ~Simulator();

  // Rebuilds the orchard from `seed` and puts the arm at rest at q, with no trajectory. Time
  // goes on; every random draw and the wind from now on are keyed on the seed and the time
  // since this reset, so a trial does not depend on what ran before it.
  // start_time > time(): the clock first jumps forward so that the first frame of the new world
  // is captured at start_time (rounded up to a frame): a trial that starts at the same time runs
  // bit-identically, its arithmetic on the same numbers.
  // keep_world: the orchard stays as it is (with its cuts) instead of being grown from the
  // seed again; the rest (clock, noise, light, arm, occluder) is reset as for a new world.
  void Reset(uint32_t seed, const Eigen::VectorXd& q, double start_time = 0.0,
             bool keep_world = false);
  // A pruning cut at pruning point point_id (orchard.h, CutAtPruningPoint): the part cut off
  // leaves the render and the collision world from the next frame on. False, with the reason
  // and nothing changed, for a point that is not there.
  bool CutAtPruningPoint(uint32_t point_id, CutResult* result, std::string* message);
  // A joint trajectory arriving now (trajectory_executor.h has the rules).
  CommandVerdict ReceiveTrajectory(const TrajectoryCommand& command, std::string* message);
  // Convenience for tests and benchmarks: a one-point trajectory to q, one period from now.
  void SetJointTarget(const Eigen::VectorXd& q);
  void SetSpeedScaling(double factor) { executor_->SetSpeedScaling(factor); }
  // Advances to the next camera frame's capture time (frame() + 1 periods): joints, wind,
  // occluder, then contacts.
  void Step();
  // Advances to time t [s] (between time() and the next capture), e.g. to a frame's publish
  // time under camera latency.
  void AdvanceTo(double t);
  // Renders the current state: colour, clean depth [m] and D435 depth (16UC1 counts).
  void Render(RenderOutput* out, std::vector<uint16_t>* depth_counts);
  const CaptureState& last_capture() const { return last_capture_; }
  // Pruning points projected into a captured frame (visible: depth test against it).
  std::vector<PruningPointView> ProjectPruningPoints(
      const CaptureState& capture,
      const ApproachOrientation& orientation = ApproachOrientation()) const;
  std::vector<PruningPointView> ProjectPruningPoints() const {
    return ProjectPruningPoints(last_capture_);
  }

  // The camera poses ProjectPruningPoints checks for the approach from wMc0 to `view`: centring at
  // constant depth (centring_samples + 1, orientation held), then advancing to stop_depth
  // (advance_samples), turning the blade with `orientation`.
  std::vector<Eigen::Isometry3d> ApproachPoses(const Eigen::Isometry3d& wMc0,
                                               const PruningPointView& view,
                                               const ApproachOrientation& orientation) const;
  Eigen::Isometry3d CameraPose() const;  // wMc of camera_color_optical_frame
  Eigen::Isometry3d LinkPose(const std::string& link) const;
  uint64_t frame() const { return frame_; }  // captures so far; starts at 1 (no zero stamp)
  double capture_time(uint64_t frame) const { return frame * config_.dt; }  // [s]
  double time() const { return time_; }                                     // [s]
  double trial_time() const {
    return time_ - reset_frame_ * config_.dt;
  }  // since the reset's frame [s]
  uint32_t seed() const { return seed_; }
  const Orchard& orchard() const { return orchard_; }
  // Where the pruning point p is at trial time t: its rest position moved by the same sway as
  // the rendered and collision geometry of its branch (docs/evaluation.md, "Wind").
  Eigen::Vector3d PruningPointPosition(const PruningPointGt& p, double trial_time) const;
  // With wind: (id, position at trial time t) of every pruning point; empty in still air,
  // where the rest positions hold.
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> MovingPruningPoints(double trial_time) const;
  // occluder/mode crossing: plans the occluder's one crossing of the line of sight from the
  // camera (where it is now) to pruning point target_id, drawn from the seed and the target
  // (docs/evaluation.md, "Occlusion"); it holds until the next Reset. False, with the reason,
  // when the occluder is not in that mode or the point is unknown (nothing changes then).
  bool PlaceOccluderCrossing(uint32_t target_id, std::string* message);
  // The point the planned crossing passes in front of (-1: none planned) and the trial time at
  // which it does.
  int64_t occluded_point_id() const { return crossing_.point_id; }
  double occluder_crossing_time() const { return crossing_.time; }
  // Whether pruning point id is in view and visible in a captured frame (the depth test of
  // ProjectPruningPoints against that frame's depth), at its position then. False when unknown.
  bool PointVisible(const CaptureState& capture, uint32_t id) const;
  // The light of the last update (drawn at Reset with light/per_trial, the exposure of now).
  const Light& light() const { return renderer_->light(); }
  const TrajectoryExecutor& controller() const { return *executor_; }
  const std::vector<ContactInfo>& contacts() const { return contacts_; }
  const SimConfig& config() const { return config_; }
  const ArmModel& arm() const { return *arm_; }
  Renderer& renderer() { return *renderer_; }

 private:
  // The occluder's planned crossing (occluder/mode crossing).
  struct OccluderCrossing {
    int64_t point_id = -1;  // -1: none planned, the occluder is out of the scene
    double time = 0.0;      // trial time at which its axis passes the line of sight [s]
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();           // its centre then, world [m]
    Eigen::Vector3d velocity = Eigen::Vector3d::Zero();         // [m/s]
    Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();  // its axis = column z
  };

  void UpdateDynamic();
  void BuildScene();
  // The trial's sun and exposure gain (LightParams), drawn from the seed.
  void DrawLight();
  Eigen::Isometry3d OccluderPose() const;
  // Projection (u, v, depth, in_view, visible) of a world point with a branch of `diameter`
  // into a captured frame.
  void Project(const CaptureState& capture, const Eigen::Vector3d& world, double diameter,
               PruningPointView* view) const;
  // Whether the arm, carrying the camera along those poses, touches nothing but the target
  // branch with the shear, and keeps approach/arm_clearance from all else. Leaves the collision
  // scene's robot at the last pose it checked.
  bool ArmApproachClear(const std::vector<Eigen::Isometry3d>& cameras,
                        const PruningPointView& view) const;

  SimConfig config_;
  std::unique_ptr<ArmModel> arm_;
  std::unique_ptr<TrajectoryExecutor> executor_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<CollisionScene> collision_;
  // The same world with the robot's parts grown by approach/arm_clearance (GrownParts), for the
  // approach check only (the contacts of the run stay collision_'s); null with no clearance.
  std::unique_ptr<CollisionScene> clearance_collision_;
  // approach/blade_frame's z in camera_color_optical_frame (fixed joints): the blade's normal.
  Eigen::Vector3d blade_in_camera_ = Eigen::Vector3d::UnitZ();
  std::unique_ptr<DepthNoiser> noiser_;
  Orchard orchard_;
  uint32_t seed_ = 0;
  uint64_t frame_ = 1;
  uint64_t reset_frame_ = 1;  // frame_ at the last Reset
  double time_ = 0.0;
  int occluder_mesh_ = -1;
  int occluder_object_ = -1;
  OccluderCrossing crossing_;
  Light trial_light_;            // drawn at Reset; its exposure is the trial's gain
  double exposure_phase_ = 0.0;  // of the exposure's variation [rad]
  std::vector<ContactInfo> contacts_;
  CaptureState last_capture_;  // of the last render
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SIMULATOR_H_
