// Bullet btCollisionWorld of the robot's links against the orchard (trees, wires, posts, ground).
#ifndef PRUNING_SIM_COLLISION_SCENE_H_
#define PRUNING_SIM_COLLISION_SCENE_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "pruning_sim/arm_model.h"
#include "pruning_sim/orchard.h"

namespace pruning_sim {

// One robot-world contact (the deepest point of that pair).
struct ContactInfo {
  std::string robot_link;
  std::string world_object;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // world [m]
  double penetration = 0.0;                            // [m], >= 0
};

// The parts grown by `clearance` [m] on every side (boxes and cylinders keep their corners, a
// little more than the rounded shell at that distance): a scene of these parts touches whatever
// comes within `clearance` of the real ones.
std::vector<CollisionPart> GrownParts(const std::vector<CollisionPart>& parts, double clearance);

// Only robot-world pairs are tested (robot-robot and world-world pairs are filtered out).
class CollisionScene {
 public:
  CollisionScene();
  ~CollisionScene();

  // Replaces the world objects: every cylinder of the orchard and a ground plane.
  void SetWorld(const Orchard& orchard);
  // Adds a named world cylinder (e.g. the occluding branch); returns its handle.
  int AddWorldCylinder(const CollisionCylinder& cylinder);
  // Moves a world cylinder added by AddWorldCylinder.
  void SetWorldCylinderPose(int handle, const Eigen::Isometry3d& wMo);
  // Moves every swaying orchard cylinder to its wind-displaced pose.
  void ApplyWind(double amplitude, double frequency, double time);
  // Replaces the robot parts.
  void SetRobot(const std::vector<CollisionPart>& parts);
  // Poses of the robot links in the world.
  void UpdateRobot(const std::map<std::string, Eigen::Isometry3d>& link_poses);
  // True when a sphere of this radius moved from `from` to `to` touches no world object.
  bool SweepClear(const Eigen::Vector3d& from, const Eigen::Vector3d& to, double radius) const;
  // Contacts with penetration >= 0 (touching counts).
  std::vector<ContactInfo> Query();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_COLLISION_SCENE_H_
