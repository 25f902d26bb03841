#include "pruning_sim/orchard.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>

#include <Eigen/Geometry>

#include "pruning_description/param_reader.h"
#include "pruning_sim/seeded_rng.h"

namespace pruning_sim {
namespace {

constexpr int kLateralSegments = 6;
constexpr int kSubSegments = 3;
constexpr int kLeaderSegments = 12;

// Point and tangent at arc length s along a polyline.
void PointAt(const Branch& b, double s, Eigen::Vector3d* p, Eigen::Vector3d* t, double* r,
             std::pair<SwayMode, SwayMode>* sway) {
  double acc = 0.0;
  for (size_t i = 0; i + 1 < b.points.size(); ++i) {
    const double seg = (b.points[i + 1] - b.points[i]).norm();
    if (acc + seg >= s || i + 2 == b.points.size()) {
      const double f = std::min(1.0, std::max(0.0, (s - acc) / seg));
      *p = b.points[i] + f * (b.points[i + 1] - b.points[i]);
      *t = (b.points[i + 1] - b.points[i]).normalized();
      *r = b.radii[i] + f * (b.radii[i + 1] - b.radii[i]);
      const auto& s0 = b.sway[i];
      const auto& s1 = b.sway[i + 1];
      sway->first.direction = (1 - f) * s0.first.direction + f * s1.first.direction;
      sway->first.phase = s0.first.phase;
      sway->second.direction = (1 - f) * s0.second.direction + f * s1.second.direction;
      sway->second.phase = s0.second.phase;
      return;
    }
    acc += seg;
  }
}

double Length(const Branch& b) {
  double l = 0.0;
  for (size_t i = 0; i + 1 < b.points.size(); ++i) l += (b.points[i + 1] - b.points[i]).norm();
  return l;
}

// Grows a curved, slightly drooping tapered polyline from `start` along `direction`.
void Grow(const Eigen::Vector3d& start, Eigen::Vector3d direction, double length, double r_base,
          double r_tip, int segments, double bend_sigma, double droop, SeededRng* rng, Branch* b) {
  direction.normalize();
  Eigen::Vector3d p = start;
  const double step = length / segments;
  for (int i = 0; i <= segments; ++i) {
    b->points.push_back(p);
    b->radii.push_back(r_base + (r_tip - r_base) * static_cast<double>(i) / segments);
    if (i == segments) break;
    p += step * direction;
    Eigen::Vector3d bend(rng->Normal(bend_sigma), rng->Normal(bend_sigma), rng->Normal(bend_sigma));
    direction = (direction + bend - droop * Eigen::Vector3d::UnitZ()).normalized();
  }
}

// Fills the sway modes: the own mode grows as (s / L)^2 along the branch.
void SetSway(const Eigen::Vector3f& direction, float phase, const SwayMode& parent, Branch* b) {
  const double total = Length(*b);
  double acc = 0.0;
  b->sway.clear();
  for (size_t i = 0; i < b->points.size(); ++i) {
    if (i > 0) acc += (b->points[i] - b->points[i - 1]).norm();
    const double w = total > 0 ? (acc / total) * (acc / total) : 0.0;
    SwayMode own;
    own.direction = direction * static_cast<float>(w);
    own.phase = phase;
    b->sway.emplace_back(own, parent);
  }
}

Eigen::Vector3f RandomSwayDirection(SeededRng* rng) {
  // Mostly vertical bobbing with some horizontal motion.
  Eigen::Vector3f d(static_cast<float>(rng->Uniform(-0.5, 0.5)),
                    static_cast<float>(rng->Uniform(-0.5, 0.5)), 1.0f);
  return d.normalized();
}

}  // namespace

std::vector<std::string> OrchardParamErrors(const OrchardParams& p) {
  pruning_description::ParamChecks checks;
  const auto Require = [&checks](bool ok, const std::string& field, const std::string& rule) {
    checks.Rule(ok, "orchard/" + field, rule);
  };
  Require(p.num_trees >= 1 && p.num_trees <= 50, "num_trees", "must be in [1, 50]");
  Require(p.spacing_min > 0.2 && p.spacing_max >= p.spacing_min, "spacing_min/spacing_max",
          "need 0.2 < spacing_min <= spacing_max");
  Require(
      p.leader_height_min > p.first_lateral_max + 0.3 && p.leader_height_max >= p.leader_height_min,
      "leader_height_min/max", "need first_lateral_max + 0.3 < min <= max");
  Require(p.leader_base_diameter > p.leader_top_diameter && p.leader_top_diameter > 0,
          "leader_base_diameter", "need base > top > 0");
  Require(p.first_lateral_min > 0 && p.first_lateral_max >= p.first_lateral_min,
          "first_lateral_min/max", "need 0 < min <= max");
  Require(p.lateral_gap_min > 0.01 && p.lateral_gap_max >= p.lateral_gap_min, "lateral_gap_min/max",
          "need 0.01 < min <= max");
  Require(p.lateral_diameter_min > 0 && p.lateral_diameter_max >= p.lateral_diameter_min,
          "lateral_diameter_min/max", "need 0 < min <= max");
  Require(
      p.lateral_length_min > p.stub_length + 0.05 && p.lateral_length_max >= p.lateral_length_min,
      "lateral_length_min/max", "need stub_length + 0.05 < min <= max");
  Require(p.along_row_fraction >= 0 && p.along_row_fraction <= 1, "along_row_fraction",
          "must be in [0, 1]");
  Require(p.max_sub_branches >= 0 && p.max_sub_branches <= 10, "max_sub_branches",
          "must be in [0, 10]");
  Require(p.stub_length > 0, "stub_length", "must be > 0");
  Require(p.num_wires >= 0 && p.num_wires <= 10, "num_wires", "must be in [0, 10]");
  Require(p.wire_high >= p.wire_low && p.wire_low > 0, "wire_low/wire_high",
          "need 0 < low <= high");
  Require(p.wire_diameter > 0, "wire_diameter", "must be > 0");
  Require(p.trees_per_post >= 1, "trees_per_post", "must be >= 1");
  Require(p.post_diameter > 0 && p.post_height > 0, "post_diameter/post_height", "must be > 0");
  Require(p.tube_sides >= 3 && p.tube_sides <= 32, "tube_sides", "must be in [3, 32]");
  Require(p.leader_sway >= 0 && p.leader_sway <= 10, "leader_sway", "must be in [0, 10]");
  Require(p.background_rows >= 0 && p.background_rows <= 10, "background_rows",
          "must be in [0, 10]");
  Require(p.row_spacing >= 1.5 && p.row_spacing <= 10, "row_spacing", "must be in [1.5, 10] m");
  Require(p.background_trees >= 1 && p.background_trees <= 50, "background_trees",
          "must be in [1, 50]");
  Require(p.background_tube_sides >= 3 && p.background_tube_sides <= 32, "background_tube_sides",
          "must be in [3, 32]");
  return checks.errors();
}

bool CutAtPruningPoint(uint32_t point_id, Orchard* orchard, CutResult* result,
                       std::string* message) {
  const auto point = std::find_if(orchard->pruning_points.begin(), orchard->pruning_points.end(),
                                  [point_id](const PruningPointGt& p) { return p.id == point_id; });
  if (point == orchard->pruning_points.end()) {
    *message = "no pruning point " + std::to_string(point_id) +
               " in this world (cut already, or never there)";
    return false;
  }
  const auto lateral = std::find_if(orchard->branches.begin(), orchard->branches.end(),
                                    [&](const Branch& b) { return b.id == point->branch_id; });
  if (lateral == orchard->branches.end() || lateral->points.size() < 2) {
    *message = "pruning point " + std::to_string(point_id) + ": its branch " +
               std::to_string(point->branch_id) + " is not in this world";
    return false;
  }
  // Where along the lateral the cut lies: the nearest point of its polyline to the cut's axis
  // point (it lies on the polyline, PointAt in AddPruningPoint).
  double best = std::numeric_limits<double>::infinity(), s_cut = 0.0, along = 0.0;
  size_t segment = 0;
  for (size_t i = 0; i + 1 < lateral->points.size(); ++i) {
    const Eigen::Vector3d d = lateral->points[i + 1] - lateral->points[i];
    const double length = d.norm();
    const double f = std::min(1.0, std::max(0.0, (point->axis_point - lateral->points[i]).dot(d) /
                                                     std::max(length * length, 1e-12)));
    const double distance = (lateral->points[i] + f * d - point->axis_point).norm();
    if (distance < best) {
      best = distance;
      s_cut = along + f * length;
      segment = i;
    }
    along += length;
  }
  Eigen::Vector3d p, tangent;
  double r = 0.0;
  std::pair<SwayMode, SwayMode> sway;
  PointAt(*lateral, s_cut, &p, &tangent, &r, &sway);
  *result = CutResult();
  result->branch_id = lateral->id;
  result->removed_length = along - s_cut;
  // Keep the points before the cut, end at the cut.
  lateral->points.resize(segment + 1);
  lateral->radii.resize(segment + 1);
  lateral->sway.resize(segment + 1);
  lateral->points.push_back(p);
  lateral->radii.push_back(r);
  lateral->sway.push_back(sway);
  // Sub-branches grow from 35-90 % of the lateral's length, beyond the cut near its base
  // (GrowSubBranches): they fall with the cut part, and their own sub-branches with them.
  std::vector<uint32_t> falling = {lateral->id};
  for (size_t k = 0; k < falling.size(); ++k) {
    for (const Branch& b : orchard->branches) {
      if (b.parent_id == static_cast<int>(falling[k]) && b.type == Branch::Type::kSubBranch) {
        falling.push_back(b.id);
        result->removed_branches.push_back(b.id);
      }
    }
  }
  const auto removed = [&](uint32_t id) {
    return std::find(result->removed_branches.begin(), result->removed_branches.end(), id) !=
           result->removed_branches.end();
  };
  orchard->branches.erase(std::remove_if(orchard->branches.begin(), orchard->branches.end(),
                                         [&](const Branch& b) { return removed(b.id); }),
                          orchard->branches.end());
  auto& points = orchard->pruning_points;
  result->removed_points.push_back(point_id);
  for (const PruningPointGt& q : points) {
    if (q.id != point_id && removed(q.branch_id)) result->removed_points.push_back(q.id);
  }
  points.erase(std::remove_if(points.begin(), points.end(),
                              [&](const PruningPointGt& q) {
                                return std::find(result->removed_points.begin(),
                                                 result->removed_points.end(),
                                                 q.id) != result->removed_points.end();
                              }),
               points.end());
  return true;
}

void ValidateOrchardParams(const OrchardParams& params) {
  const std::vector<std::string> errors = OrchardParamErrors(params);
  if (!errors.empty()) throw std::invalid_argument(errors.front());
}

namespace {

// The ids GenerateOrchard hands out, in the order it grows the branches and cuts.
struct IdCounter {
  uint32_t next_branch = 0;
  uint32_t next_point = 0;
};

// Trunk positions: the middle tree at center_x, neighbours at random spacings.
void PlaceTrunks(const OrchardParams& params, SeededRng* rng, Orchard* orchard) {
  std::vector<double> spacing(std::max(0, params.num_trees - 1));
  for (double& s : spacing) s = rng->Uniform(params.spacing_min, params.spacing_max);
  orchard->trunk_x.assign(params.num_trees, params.center_x);
  const int mid = params.num_trees / 2;
  for (int t = mid + 1; t < params.num_trees; ++t)
    orchard->trunk_x[t] = orchard->trunk_x[t - 1] + spacing[t - 1];
  for (int t = mid - 1; t >= 0; --t) orchard->trunk_x[t] = orchard->trunk_x[t + 1] - spacing[t];
}

// The direction a lateral grows in from the leader: mostly along the row (+-x), some at any
// azimuth (along_row_fraction), 35-115 degrees from vertical.
Eigen::Vector3d LateralDirection(const OrchardParams& params, SeededRng* rng) {
  double azimuth;
  if (rng->Uniform(0, 1) < params.along_row_fraction) {
    azimuth = (rng->Uniform(0, 1) < 0.5 ? 0.0 : M_PI) + rng->Normal(0.45);
  } else {
    azimuth = rng->Uniform(-M_PI, M_PI);
  }
  const double from_vertical = rng->Uniform(35.0, 115.0) * M_PI / 180.0;
  return Eigen::Vector3d(std::sin(from_vertical) * std::cos(azimuth),
                         std::sin(from_vertical) * std::sin(azimuth), std::cos(from_vertical));
}

// The pruning point of a lateral: stub_length beyond the leader's surface, on the branch's
// surface facing the robot.
void AddPruningPoint(const Branch& lateral, double leader_r, const OrchardParams& params,
                     IdCounter* ids, Orchard* orchard) {
  PruningPointGt cut;
  cut.id = ids->next_point++;
  cut.tree_id = lateral.tree_id;
  cut.branch_id = lateral.id;
  cut.branch_name = orchard->BranchName(lateral);
  double r_cut = 0.0;
  PointAt(lateral, leader_r + params.stub_length, &cut.axis_point, &cut.axis, &r_cut, &cut.sway);
  cut.diameter = 2.0 * r_cut;
  // Move the cut to the surface facing the robot (the row's side at y = 0): the part of
  // that direction perpendicular to the branch is the surface normal there.
  const Eigen::Vector3d toward_robot(0.0, params.row_y > 0.0 ? -1.0 : 1.0, 0.0);
  Eigen::Vector3d normal = toward_robot - toward_robot.dot(cut.axis) * cut.axis;
  normal = normal.norm() > 1e-6 ? normal.normalized() : Eigen::Vector3d(0.0, 0.0, -1.0);
  cut.position = cut.axis_point + r_cut * normal;
  orchard->pruning_points.push_back(cut);
}

void GrowSubBranches(const Branch& lateral, const OrchardParams& params, SeededRng* rng,
                     IdCounter* ids, Orchard* orchard) {
  const int subs = rng->Int(0, params.max_sub_branches);
  const double lat_len = Length(lateral);
  for (int s = 0; s < subs; ++s) {
    const double at = lat_len * rng->Uniform(0.35, 0.9);
    Eigen::Vector3d p, tangent;
    double r_parent = 0.0;
    std::pair<SwayMode, SwayMode> parent_sway;
    PointAt(lateral, at, &p, &tangent, &r_parent, &parent_sway);
    Eigen::Vector3d side =
        tangent.cross(Eigen::Vector3d(rng->Normal(1), rng->Normal(1), rng->Normal(1)));
    if (side.norm() < 1e-3) side = tangent.unitOrthogonal();
    const Eigen::Vector3d sub_dir =
        (tangent + 1.2 * side.normalized() + 0.5 * Eigen::Vector3d::UnitZ()).normalized();
    Branch sub;
    sub.id = ids->next_branch++;
    sub.tree_id = lateral.tree_id;
    sub.parent_id = static_cast<int>(lateral.id);
    sub.type = Branch::Type::kSubBranch;
    const double r_sub = std::max(0.002, r_parent * rng->Uniform(0.4, 0.7));
    Grow(p, sub_dir, rng->Uniform(0.08, 0.25), r_sub, 0.4 * r_sub, kSubSegments, 0.08, 0.01, rng,
         &sub);
    SetSway(RandomSwayDirection(rng), static_cast<float>(rng->Uniform(0, 2 * M_PI)),
            parent_sway.first, &sub);
    orchard->branches.push_back(sub);
  }
}

// One lateral at height h of the leader (of a tree `height` tall), its pruning point and its
// sub-branches.
void GrowLateral(const Branch& leader, double h, double height, const OrchardParams& params,
                 SeededRng* rng, IdCounter* ids, Orchard* orchard) {
  Eigen::Vector3d attach, leader_axis;
  double leader_r = 0.0;
  std::pair<SwayMode, SwayMode> unused;
  PointAt(leader, h, &attach, &leader_axis, &leader_r, &unused);
  const Eigen::Vector3d dir = LateralDirection(params, rng);
  // Laterals higher up are shorter and thinner (spindle shape).
  const double rel =
      (h - params.first_lateral_min) / std::max(0.1, height - params.first_lateral_min);
  const double length = params.lateral_length_min +
                        (params.lateral_length_max - params.lateral_length_min) *
                            std::min(1.0, std::max(0.0, (1.0 - 0.7 * rel) * rng->Uniform(0.5, 1.0) +
                                                            0.15 * rng->Uniform(0, 1)));
  const double diameter = std::min(
      params.lateral_diameter_max,
      params.lateral_diameter_min + (params.lateral_diameter_max - params.lateral_diameter_min) *
                                        rng->Uniform(0.0, 1.0) * (1.0 - 0.5 * rel));
  const double r_lat = std::min(0.5 * diameter, 0.9 * leader_r);

  Branch lateral;
  lateral.id = ids->next_branch++;
  lateral.tree_id = leader.tree_id;
  lateral.parent_id = static_cast<int>(leader.id);
  lateral.type = Branch::Type::kLateral;
  // Start on the leader axis, so the tube grows out of the trunk without a gap.
  Grow(attach, dir, length + leader_r, r_lat, 0.35 * r_lat, kLateralSegments, 0.09, 0.03 * length,
       rng, &lateral);
  const SwayMode no_sway;
  SetSway(RandomSwayDirection(rng), static_cast<float>(rng->Uniform(0, 2 * M_PI)), no_sway,
          &lateral);
  orchard->branches.push_back(lateral);
  AddPruningPoint(lateral, leader_r, params, ids, orchard);
  GrowSubBranches(lateral, params, rng, ids, orchard);
}

// Tree t: its leader, then laterals from first_lateral up to 0.3 m below its top.
void GrowTree(int t, const OrchardParams& params, SeededRng* rng, IdCounter* ids,
              Orchard* orchard) {
  const double x0 = orchard->trunk_x[t] + rng->Normal(0.01);
  const double y0 = params.row_y + rng->Normal(0.01);
  const double height = rng->Uniform(params.leader_height_min, params.leader_height_max);
  const double r_base = 0.5 * params.leader_base_diameter * rng->Uniform(0.9, 1.1);
  const double r_top = 0.5 * params.leader_top_diameter;

  Branch leader;
  leader.id = ids->next_branch++;
  leader.tree_id = static_cast<uint32_t>(t);
  leader.type = Branch::Type::kLeader;
  Grow(Eigen::Vector3d(x0, y0, orchard->ground_z), Eigen::Vector3d::UnitZ(), height, r_base, r_top,
       kLeaderSegments, 0.015, 0.0, rng, &leader);
  const SwayMode no_sway;
  leader.sway.assign(leader.points.size(), {no_sway, no_sway});
  orchard->branches.push_back(leader);

  double h = rng->Uniform(params.first_lateral_min, params.first_lateral_max);
  while (h < height - 0.3) {
    GrowLateral(leader, h, height, params, rng, ids, orchard);
    h += rng->Uniform(params.lateral_gap_min, params.lateral_gap_max);
  }
}

// Trellis: wires along the row behind the trunks.
void AddWires(const OrchardParams& params, Orchard* orchard) {
  const double x_lo = orchard->trunk_x.front() - 0.6, x_hi = orchard->trunk_x.back() + 0.6;
  for (int w = 0; w < params.num_wires; ++w) {
    const double z =
        params.num_wires == 1
            ? params.wire_low
            : params.wire_low + (params.wire_high - params.wire_low) * w / (params.num_wires - 1);
    CollisionCylinder wire;
    wire.name = "wire_" + std::to_string(w);
    wire.p0 = Eigen::Vector3d(x_lo, params.row_y + params.wire_offset_y, z);
    wire.p1 = Eigen::Vector3d(x_hi, params.row_y + params.wire_offset_y, z);
    wire.radius = 0.5 * params.wire_diameter;
    orchard->wires.push_back(wire);
  }
}

// Trellis: posts every few trees and at both row ends.
void AddPosts(const OrchardParams& params, Orchard* orchard) {
  std::vector<int> post_slots;  // slot t: between tree t-1 and t (0 and num_trees: row ends)
  for (int t = 0; t < params.num_trees; t += params.trees_per_post) post_slots.push_back(t);
  post_slots.push_back(params.num_trees);
  for (size_t i = 0; i < post_slots.size(); ++i) {
    const int t = post_slots[i];
    double x;
    if (t == 0)
      x = orchard->trunk_x.front() - 0.5 * params.spacing_min;
    else if (t >= params.num_trees)
      x = orchard->trunk_x.back() + 0.5 * params.spacing_min;
    else
      x = 0.5 * (orchard->trunk_x[t - 1] + orchard->trunk_x[t]);
    CollisionCylinder post;
    post.name = "post_" + std::to_string(i);
    post.p0 = Eigen::Vector3d(x, params.row_y + params.wire_offset_y + 0.5 * params.post_diameter,
                              orchard->ground_z);
    post.p1 = post.p0 + Eigen::Vector3d(0, 0, params.post_height);
    post.radius = 0.5 * params.post_diameter;
    orchard->posts.push_back(post);
  }
}

// The sway of tree t at height z: its own mode (horizontal, leader_sway at the top) times
// (z / height)^2.
SwayMode TreeSwayAt(const SwayMode& top, double ground_z, double height, double z) {
  const double h = std::min(1.0, std::max(0.0, (z - ground_z) / height));
  SwayMode mode = top;
  mode.direction *= static_cast<float>(h * h);
  return mode;
}

// leader_sway > 0: every tree sways as a whole too. The leader takes the tree's mode as its
// own; a lateral (whose parent mode was the still leader's) takes the tree's mode at its base
// as its parent mode, and so does its pruning point; a sub-branch, whose two modes are its own
// and its lateral's, swings in phase with its lateral (the two merge into one) and takes the
// tree's mode at the lateral's base. The draws come from their own stream, so the world is
// the same as with still leaders but for the sway.
void AddTreeSway(const OrchardParams& params, uint32_t seed, Orchard* orchard) {
  if (params.leader_sway <= 0) return;
  SeededRng rng(seed ^ 0x5bd1e995u);
  std::map<uint32_t, const Branch*> by_id;
  std::map<uint32_t, std::pair<SwayMode, double>> tree;  // tree id -> (mode at the top, height)
  for (const Branch& b : orchard->branches) {
    by_id[b.id] = &b;
    if (b.type != Branch::Type::kLeader) continue;
    const double angle = rng.Uniform(0, 2 * M_PI);
    SwayMode top;
    top.direction = static_cast<float>(params.leader_sway) *
                    Eigen::Vector3f(std::cos(angle), std::sin(angle), 0.0f);
    top.phase = static_cast<float>(rng.Uniform(0, 2 * M_PI));
    tree[b.tree_id] = {top, b.points.back().z() - orchard->ground_z};
  }
  const auto tree_at = [&](uint32_t tree_id, double z) {
    const auto& t = tree.at(tree_id);
    return TreeSwayAt(t.first, orchard->ground_z, t.second, z);
  };
  // The height of the base of the lateral a branch (lateral or sub-branch) belongs to.
  const auto lateral_base_z = [&](const Branch& b) {
    const Branch* lateral =
        b.type == Branch::Type::kSubBranch ? by_id.at(static_cast<uint32_t>(b.parent_id)) : &b;
    return lateral->points.front().z();
  };
  std::map<uint32_t, SwayMode> lateral_parent;  // branch id -> the tree's mode at its base
  for (Branch& b : orchard->branches) {
    if (b.type == Branch::Type::kLeader) {
      for (size_t i = 0; i < b.points.size(); ++i)
        b.sway[i].first = tree_at(b.tree_id, b.points[i].z());
      continue;
    }
    const SwayMode base = tree_at(b.tree_id, lateral_base_z(b));
    lateral_parent[b.id] = base;
    for (auto& modes : b.sway) {
      if (b.type == Branch::Type::kSubBranch) {
        modes.first.direction += modes.second.direction;
        modes.first.phase = modes.second.phase;
      }
      modes.second = base;
    }
  }
  for (PruningPointGt& p : orchard->pruning_points) p.sway.second = lateral_parent.at(p.branch_id);
}

// Background row k (1, 2, ...) behind the target row: an orchard of its own, from its own seed,
// moved along the row by up to half a spacing, merged with the next branch and tree ids and
// its trellis named row_<k>/...; its pruning points are dropped.
void AddBackgroundRow(const OrchardParams& params, uint32_t seed, int k, Orchard* orchard) {
  SeededRng rng(seed ^ (0x85ebca6bu * static_cast<uint32_t>(k)));
  OrchardParams row = params;
  row.background_rows = 0;
  row.num_trees = params.background_trees;
  row.row_y = params.row_y + (params.row_y >= 0 ? 1.0 : -1.0) * k * params.row_spacing;
  row.center_x = params.center_x + rng.Uniform(-0.5, 0.5) * params.spacing_max;
  const Orchard behind =
      GenerateOrchard(row, static_cast<uint32_t>(rng.Uniform(0.0, 4294967295.0)));
  const uint32_t branch_offset = static_cast<uint32_t>(orchard->branches.size());
  uint32_t tree_offset = 0;
  for (const Branch& b : orchard->branches) tree_offset = std::max(tree_offset, b.tree_id + 1);
  for (Branch b : behind.branches) {
    b.id += branch_offset;
    b.tree_id += tree_offset;
    if (b.parent_id >= 0) b.parent_id += static_cast<int>(branch_offset);
    b.row = k;
    orchard->branches.push_back(b);
  }
  const std::string prefix = "row_" + std::to_string(k) + "/";
  for (CollisionCylinder w : behind.wires) {
    w.name = prefix + w.name;
    w.row = k;
    orchard->wires.push_back(w);
  }
  for (CollisionCylinder p : behind.posts) {
    p.name = prefix + p.name;
    p.row = k;
    orchard->posts.push_back(p);
  }
}

}  // namespace

Orchard GenerateOrchard(const OrchardParams& params, uint32_t seed) {
  ValidateOrchardParams(params);
  SeededRng rng(seed);
  Orchard orchard;
  orchard.seed = seed;
  orchard.params = params;
  PlaceTrunks(params, &rng, &orchard);
  IdCounter ids;
  for (int t = 0; t < params.num_trees; ++t) GrowTree(t, params, &rng, &ids, &orchard);
  AddTreeSway(params, seed, &orchard);
  AddWires(params, &orchard);
  AddPosts(params, &orchard);
  for (int k = 1; k <= params.background_rows; ++k) AddBackgroundRow(params, seed, k, &orchard);
  return orchard;
}

std::string Orchard::BranchName(const Branch& branch) const {
  std::ostringstream os;
  os << "tree_" << branch.tree_id << '/';
  if (branch.type == Branch::Type::kLeader)
    os << "leader";
  else
    os << "branch_" << branch.id;
  return os.str();
}

namespace {

// Every other point of a branch (and its last): the background rows' tubes, a few pixels wide,
// need half the rings.
Branch Decimated(const Branch& b) {
  Branch out = b;
  out.points.clear();
  out.radii.clear();
  out.sway.clear();
  const size_t n = b.points.size();
  for (size_t i = 0; i < n; ++i) {
    if (i % 2 != 0 && i + 1 != n) continue;  // the even points and the last
    out.points.push_back(b.points[i]);
    out.radii.push_back(b.radii[i]);
    out.sway.push_back(b.sway[i]);
  }
  return out;
}

}  // namespace

std::vector<Mesh> Orchard::BuildMeshes() const {
  std::vector<Mesh> meshes(1);
  if (params.background_rows > 0) {
    meshes.emplace_back();
    meshes.back().closed = true;  // tubes only
  }
  const auto mesh_of = [&](int row) -> Mesh& { return row == 0 ? meshes[0] : meshes[1]; };
  // Far rows: plain colours (what their bark averages to) and fewer facets.
  const auto for_row = [&](Appearance a, int row) {
    if (row == 0) return a;
    if (a.tex_mix > 0) {
      for (int c = 0; c < 3; ++c) a.color[c] *= kDistantBarkFactor[c];
      a.tex_mix = 0.0f;
    }
    return a;
  };
  Appearance bark;
  bark.color = Eigen::Vector3f(0.62f, 0.48f, 0.38f);
  for (const Branch& b : branches) {
    Appearance a = bark;
    const float tint = 0.9f + 0.2f * static_cast<float>((b.id * 2654435761u) % 1000) / 1000.0f;
    a.color *= tint;
    if (b.row == 0) {
      AppendTube(b.points, b.radii, b.sway, params.tube_sides, a, &mesh_of(0));
    } else {
      const Branch coarse = Decimated(b);
      AppendTube(coarse.points, coarse.radii, coarse.sway, params.background_tube_sides,
                 for_row(a, b.row), &mesh_of(b.row));
    }
  }
  Appearance steel;
  steel.color = Eigen::Vector3f(0.55f, 0.57f, 0.6f);
  steel.tex_mix = 0.0f;
  const SwayMode none;
  for (const CollisionCylinder& w : wires) {
    AppendTube({w.p0, w.p1}, {w.radius, w.radius}, {{none, none}, {none, none}},
               w.row == 0 ? 6 : params.background_tube_sides, for_row(steel, w.row),
               &mesh_of(w.row));
  }
  Appearance wood;
  wood.color = Eigen::Vector3f(0.75f, 0.68f, 0.55f);
  wood.uv_scale = 1.0f / 0.3f;
  for (const CollisionCylinder& p : posts) {
    AppendTube({p.p0, p.p1}, {p.radius, p.radius}, {{none, none}, {none, none}},
               p.row == 0 ? 12 : params.background_tube_sides, for_row(wood, p.row),
               &mesh_of(p.row));
  }
  Appearance soil;
  soil.color = Eigen::Vector3f(0.45f, 0.5f, 0.3f);
  soil.uv_scale = 1.0f / 0.5f;
  Mesh ground;
  ground.casts_shadows = false;
  AppendGround(0.5 * (trunk_x.front() + trunk_x.back()), params.row_y, ground_z, 40.0, soil,
               &ground);
  meshes.push_back(ground);
  return meshes;
}

std::vector<CollisionCylinder> Orchard::CollisionCylinders(bool background_rows) const {
  std::vector<CollisionCylinder> out;
  for (const Branch& b : branches) {
    if (b.row != 0 && !background_rows) continue;
    const std::string name = BranchName(b);
    for (size_t i = 0; i + 1 < b.points.size(); ++i) {
      CollisionCylinder c;
      c.name = name;
      c.p0 = b.points[i];
      c.p1 = b.points[i + 1];
      c.radius = std::max(b.radii[i], b.radii[i + 1]);
      c.sway0 = b.sway[i];
      c.sway1 = b.sway[i + 1];
      c.row = b.row;
      out.push_back(c);
    }
  }
  for (const std::vector<CollisionCylinder>* trellis : {&wires, &posts}) {
    for (const CollisionCylinder& c : *trellis)
      if (c.row == 0 || background_rows) out.push_back(c);
  }
  return out;
}

}  // namespace pruning_sim
