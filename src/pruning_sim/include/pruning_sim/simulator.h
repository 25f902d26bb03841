// The simulated world: orchard, kinematic arm, joint control, contacts and RGB-D rendering.
#ifndef PRUNING_SIM_SIMULATOR_H
#define PRUNING_SIM_SIMULATOR_H

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pruning_sim/arm_model.h"
#include "pruning_sim/camera_model.h"
#include "pruning_sim/collision_scene.h"
#include "pruning_sim/joint_controller.h"
#include "pruning_sim/orchard.h"
#include "pruning_sim/renderer.h"

namespace pruning_sim {

// Branch sway of every lateral and sub-branch (tip displacement amplitude * sin(2 pi f t)).
struct WindParams {
  double amplitude = 0.0;  // [m] at the branch tips; 0 = still air
  double frequency = 0.5;  // [Hz]
};

// A branch that crosses the camera view, between the robot and the row.
struct OccluderParams {
  bool enabled = false;
  double y = 0.50;          // world y of its axis [m]
  double x_center = 0.10;   // world x at the middle of its sweep [m]
  double z_center = 1.20;   // world z of its middle [m]
  double length = 1.2;      // [m]
  double diameter = 0.03;   // [m]
  double tilt = 0.35;       // from vertical, about world y [rad]
  double sweep = 0.35;      // half-amplitude of its motion along x [m]
  double period = 8.0;      // of its motion [s]
};

// ProjectPruningPoints' approach_clear: the lines of sight from the camera to the point stay
// free while the servo centres it (camera moving at constant depth, orientation held) and
// then advances along the optical axis. A nearer branch there hides the point on the way (a
// tracker loses it) or is hit by the shear.
struct ApproachCheckParams {
  double corridor_radius = 0.01;  // radius of the sphere swept along each line of sight [m]
  double end_margin = 0.03;       // the lines of sight end this far before the point [m]
  int centring_samples = 8;       // lines of sight checked along the centring move (+ 1)
};

// The default start pose of config/pruning_sim.yaml: camera_color_optical_frame at world
// (0, 0.30, 1.20) looking horizontally along +y at the middle tree.
Eigen::VectorXd DefaultStartPose();

// Everything the simulator core needs; filled and validated by the node (or a test).
struct SimConfig {
  uint32_t seed = 1;                        // orchard seed
  double dt = 1.0 / 30.0;                   // control period = camera frame period [s]
  Eigen::VectorXd start_q = DefaultStartPose();  // JointNames() order [rad]
  OrchardParams orchard;
  CameraIntrinsics camera;
  DepthModel depth;
  std::vector<JointLimit> joint_limits = std::vector<JointLimit>(6);  // JointNames() order
  double velocity_scale = 1.0;      // fraction of max_velocity the controller uses
  double acceleration_scale = 1.0;  // fraction of max_acceleration
  std::vector<std::string> contact_excluded_links = {"world", "warthog_base_link"};
  WindParams wind;
  OccluderParams occluder;
  ApproachCheckParams approach;
  RendererOptions renderer;  // camera is overwritten with `camera`
};

// Throws std::invalid_argument with "<key> (pruning_sim.yaml): <rule>, got <value>".
void ValidateSimConfig(const SimConfig& config);

// A pruning point with its projection into the last rendered image.
struct PruningPointView {
  PruningPointGt point;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // current (wind-displaced), world [m]
  double u = 0.0, v = 0.0;  // [px]
  double depth = 0.0;       // along the optical axis [m]
  bool in_view = false;
  bool visible = false;
  bool approach_clear = false;  // in view and the approach corridor is free (ApproachCheckParams)
};

// Owns the world; single-threaded (the renderer's GL context belongs to the calling thread).
class Simulator {
 public:
  Simulator(const SimConfig& config, const std::string& urdf_xml);
  ~Simulator();

  // Rebuilds the orchard from `seed` and puts the arm at q (velocity 0). Time goes on.
  void Reset(uint32_t seed, const Eigen::VectorXd& q);
  // Joint target of the position controller (JointNames() order).
  void SetJointTarget(const Eigen::VectorXd& q);
  // Advances one period dt: joints, wind, occluder, then contacts.
  void Step();
  // Renders the current state: colour, clean depth [m] and D435 depth (16UC1 counts).
  void Render(RenderOutput* out, std::vector<uint16_t>* depth_counts);
  // Pruning points projected into the last rendered frame (visible: depth test against it).
  std::vector<PruningPointView> ProjectPruningPoints() const;

  Eigen::Isometry3d CameraPose() const;                 // wMc of camera_color_optical_frame
  Eigen::Isometry3d LinkPose(const std::string& link) const;
  uint64_t frame() const { return frame_; }             // starts at 1 (no zero stamp)
  double time() const { return frame_ * config_.dt; }  // [s]
  uint32_t seed() const { return seed_; }
  const Orchard& orchard() const { return orchard_; }
  const JointController& controller() const { return *controller_; }
  const std::vector<ContactInfo>& contacts() const { return contacts_; }
  const SimConfig& config() const { return config_; }
  const ArmModel& arm() const { return *arm_; }
  Renderer& renderer() { return *renderer_; }

 private:
  void UpdateDynamic();
  Eigen::Isometry3d OccluderPose() const;

  SimConfig config_;
  std::unique_ptr<ArmModel> arm_;
  std::unique_ptr<JointController> controller_;
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<CollisionScene> collision_;
  std::unique_ptr<DepthNoiser> noiser_;
  Orchard orchard_;
  uint32_t seed_ = 0;
  uint64_t frame_ = 1;
  int occluder_mesh_ = -1;
  int occluder_object_ = -1;
  std::vector<ContactInfo> contacts_;
  std::vector<float> last_depth_;     // clean depth of the last render
  Eigen::Isometry3d last_wMc_ = Eigen::Isometry3d::Identity();
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SIMULATOR_H
