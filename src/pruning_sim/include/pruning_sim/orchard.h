// Seeded procedural tall-spindle apple orchard: trees, trellis, ground and pruning ground truth.
#ifndef PRUNING_SIM_ORCHARD_H_
#define PRUNING_SIM_ORCHARD_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "pruning_sim/mesh.h"

namespace pruning_sim {

// Shape of the generated orchard row (metres, radians). The row runs along world x.
struct OrchardParams {
  int num_trees = 5;         // trees in the row
  double row_y = 0.85;       // world y of the trunks
  double center_x = 0.10;    // world x of the middle tree's trunk
  double spacing_min = 0.9;  // tree spacing in the row, uniform in [min, max]
  double spacing_max = 1.2;
  double leader_height_min = 2.8;  // leader (central trunk) height
  double leader_height_max = 3.2;
  double leader_base_diameter = 0.055;  // at the ground
  double leader_top_diameter = 0.012;   // at the tip
  double first_lateral_min = 0.9;       // height of the lowest lateral
  double first_lateral_max = 1.1;
  double lateral_gap_min = 0.08;  // vertical gap between successive laterals
  double lateral_gap_max = 0.16;
  double lateral_diameter_min = 0.010;  // lateral diameter at the leader
  double lateral_diameter_max = 0.025;
  double lateral_length_min = 0.30;
  double lateral_length_max = 0.80;
  double along_row_fraction = 0.75;  // share of laterals trained along the row (+-x)
  int max_sub_branches = 3;          // per lateral, uniform in [0, max]
  double stub_length = 0.05;         // renewal stub: cut this far from the leader surface
  int num_wires = 4;                 // trellis wires, evenly from wire_low to wire_high
  double wire_low = 0.6;
  double wire_high = 3.0;
  double wire_diameter = 0.004;
  double wire_offset_y = 0.04;  // wires run this far behind the trunks (+y)
  int trees_per_post = 3;       // a post every this many tree spacings
  double post_diameter = 0.10;
  double post_height = 3.2;
  int tube_sides = 10;  // facets of branch tubes in the render mesh
  // With wind, each tree also sways as a whole: its leader's top by leader_sway times the
  // wind's amplitude, horizontally, growing as (z / height)^2, and it carries its laterals and
  // their pruning points (docs/evaluation.md, "Wind"). 0 = still leaders (the laterals sway).
  double leader_sway = 0.0;
  // Clutter (docs/evaluation.md, "Clutter"): this many more rows behind the target row, every
  // row_spacing further from the robot, of background_trees trees each, grown like the target
  // row's (with their own trellis) from their own seed streams. They are rendered, but they
  // are not in the collision world: the nearest is at least 1.5 m behind the target row,
  // beyond the arm's reach. Their laterals carry no pruning points. 0 = the target row alone.
  int background_rows = 0;
  double row_spacing = 3.0;
  int background_trees = 9;
  int background_tube_sides = 4;  // facets of their tubes (3 m and more away: a few pixels wide)
};

// A leader, lateral or sub-branch: a tapered polyline with per-point wind-sway modes.
struct Branch {
  enum class Type { kLeader, kLateral, kSubBranch };
  uint32_t id = 0;  // unique in the orchard
  uint32_t tree_id = 0;
  int parent_id = -1;  // branch id of the parent; -1 for a leader
  Type type = Type::kLeader;
  std::vector<Eigen::Vector3d> points;              // world [m], base first
  std::vector<double> radii;                        // [m], one per point
  std::vector<std::pair<SwayMode, SwayMode>> sway;  // (own, parent) mode per point
  int row = 0;  // 0: the target row; k: background row k (OrchardParams::background_rows)
};

// A cylinder of the collision world (branch segment, wire, post), with its sway at both ends.
struct CollisionCylinder {
  std::string name;  // world object name: tree_3/branch_12, tree_3/leader, wire_2, post_1
  Eigen::Vector3d p0, p1;
  double radius = 0.0;
  std::pair<SwayMode, SwayMode> sway0, sway1;
  int row = 0;  // as Branch::row
};

// A ground-truth cut point on a lateral, near the trunk.
struct PruningPointGt {
  uint32_t id = 0;
  uint32_t tree_id = 0;
  uint32_t branch_id = 0;
  std::string branch_name;  // the branch's collision object name (Orchard::BranchName), e.g.
                            // tree_1/branch_4
  // The cut point on the branch surface that faces the robot's side of the row, world [m],
  // at rest (no wind): the point the camera sees there and whose depth stops the servo, so
  // "centred at the stop depth" puts pruner_tcp on it (docs/interfaces.md, "Frames").
  Eigen::Vector3d position;
  Eigen::Vector3d axis_point;  // the same cut on the branch axis (position - radius * normal)
  Eigen::Vector3d axis;        // unit, along the branch, away from the leader
  double diameter = 0.0;       // [m]
  std::pair<SwayMode, SwayMode> sway;
};

// One generated world.
struct Orchard {
  uint32_t seed = 0;
  OrchardParams params;
  std::vector<Branch> branches;
  std::vector<CollisionCylinder> wires;
  std::vector<CollisionCylinder> posts;
  std::vector<double> trunk_x;  // per tree
  double ground_z = 0.0;
  std::vector<PruningPointGt> pruning_points;

  // Render meshes, drawn in this order: the target row (trees, wires, posts), the background
  // rows (if any: untextured, kDistantBarkFactor), the ground (casts no shadow).
  std::vector<Mesh> BuildMeshes() const;
  // Collision cylinders of the target row's branches, wires and posts (the ground is a plane
  // at ground_z); with background_rows, those of the rows behind it too (rendering peers).
  std::vector<CollisionCylinder> CollisionCylinders(bool background_rows = false) const;
  // World object name of a branch (tree_<t>/leader or tree_<t>/branch_<id>).
  std::string BranchName(const Branch& branch) const;
};

// Generates the orchard; the same (params, seed) always gives the same world.
Orchard GenerateOrchard(const OrchardParams& params, uint32_t seed);

// What a pruning cut took off the tree (CutAtPruningPoint).
struct CutResult {
  uint32_t branch_id = 0;                  // the cut lateral; its stub stays
  std::vector<uint32_t> removed_branches;  // its sub-branches, gone with the cut part
  std::vector<uint32_t> removed_points;    // pruning points on what was cut off (the cut's own)
  double removed_length = 0.0;             // of the lateral beyond the cut [m]
};

// A pruning cut at pruning point point_id (docs/evaluation.md, "Several cuts"): its lateral
// ends at the cut (its axis point; radius and sway there as they were), its sub-branches go
// with the part cut off, and the pruning points on what was cut off leave the ground truth.
// The rest of the world stays as it is (the ids of the other branches and points too).
// False, with the reason and nothing changed, for an unknown point.
bool CutAtPruningPoint(uint32_t point_id, Orchard* orchard, CutResult* result,
                       std::string* message);

// One "orchard/<key>: rule" message per bad value; empty when the parameters are valid.
std::vector<std::string> OrchardParamErrors(const OrchardParams& params);
// Throws std::invalid_argument with the first of OrchardParamErrors.
void ValidateOrchardParams(const OrchardParams& params);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_ORCHARD_H_
