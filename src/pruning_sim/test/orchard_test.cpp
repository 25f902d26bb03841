// Orchard generator: determinism, tall-spindle facts, pruning ground truth.
#include <cmath>
#include <cstring>
#include <map>
#include <set>

#include <gtest/gtest.h>

#include "polyline_distance.h"
#include "pruning_sim/orchard.h"

namespace pruning_sim {
namespace {

TEST(OrchardTest, SameSeedGivesSameWorld) {
  const OrchardParams params;
  const Orchard a = GenerateOrchard(params, 42);
  const Orchard b = GenerateOrchard(params, 42);
  ASSERT_EQ(a.branches.size(), b.branches.size());
  for (size_t i = 0; i < a.branches.size(); ++i) {
    ASSERT_EQ(a.branches[i].points.size(), b.branches[i].points.size());
    for (size_t k = 0; k < a.branches[i].points.size(); ++k) {
      EXPECT_EQ(a.branches[i].points[k], b.branches[i].points[k]);
      EXPECT_EQ(a.branches[i].radii[k], b.branches[i].radii[k]);
    }
  }
  ASSERT_EQ(a.pruning_points.size(), b.pruning_points.size());
  for (size_t i = 0; i < a.pruning_points.size(); ++i) {
    EXPECT_EQ(a.pruning_points[i].position, b.pruning_points[i].position);
    EXPECT_EQ(a.pruning_points[i].branch_id, b.pruning_points[i].branch_id);
  }
  const Mesh ma = a.BuildMeshes().front(), mb = b.BuildMeshes().front();
  ASSERT_EQ(ma.vertices.size(), mb.vertices.size());
  EXPECT_EQ(
      0, std::memcmp(ma.vertices.data(), mb.vertices.data(), ma.vertices.size() * sizeof(Vertex)));
  EXPECT_EQ(ma.indices, mb.indices);

  const Orchard c = GenerateOrchard(params, 43);
  ASSERT_FALSE(c.pruning_points.empty());
  EXPECT_NE(a.pruning_points[0].position, c.pruning_points[0].position);
}

std::vector<Eigen::Vector3d> Swayed(const Branch& b, double amplitude, double time) {
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < b.points.size(); ++i)
    out.push_back(b.points[i] +
                  SwayOffset(b.sway[i].first, b.sway[i].second, amplitude, 0.5, time));
  return out;
}

TEST(OrchardTest, SwayingLeadersCarryTheirLateralsAndKeepTheWorld) {
  OrchardParams swaying;
  swaying.leader_sway = 2.0;
  const Orchard still = GenerateOrchard(OrchardParams(), 42);
  const Orchard tree = GenerateOrchard(swaying, 42);
  // The same world at rest: only the sway differs.
  ASSERT_EQ(still.branches.size(), tree.branches.size());
  for (size_t i = 0; i < still.branches.size(); ++i) {
    EXPECT_EQ(still.branches[i].points, tree.branches[i].points);
    EXPECT_EQ(still.branches[i].radii, tree.branches[i].radii);
  }
  ASSERT_EQ(still.pruning_points.size(), tree.pruning_points.size());
  const double amplitude = 0.02;  // at the laterals' tips; leaders' tops 4 cm
  double still_motion = 0.0, tree_motion = 0.0;
  for (double time : {0.3, 0.8, 1.4}) {
    std::map<uint32_t, std::vector<Eigen::Vector3d>> leaders;
    for (const Branch& b : tree.branches) {
      if (b.type == Branch::Type::kLeader) leaders[b.tree_id] = Swayed(b, amplitude, time);
    }
    for (const Branch& b : tree.branches) {
      if (b.type != Branch::Type::kLateral) continue;
      // A lateral starts on its leader's axis, and stays there as both sway.
      EXPECT_LT(DistanceToPolyline(Swayed(b, amplitude, time).front(), leaders.at(b.tree_id)),
                2e-4);
    }
    for (size_t k = 0; k < tree.pruning_points.size(); ++k) {
      const PruningPointGt &a = still.pruning_points[k], &p = tree.pruning_points[k];
      EXPECT_EQ(a.position, p.position);
      still_motion = std::max(still_motion,
                              SwayOffset(a.sway.first, a.sway.second, amplitude, 0.5, time).norm());
      tree_motion = std::max(tree_motion,
                             SwayOffset(p.sway.first, p.sway.second, amplitude, 0.5, time).norm());
    }
  }
  // Near the leader the laterals' own sway hardly moves the cut; the tree's does.
  EXPECT_LT(still_motion, 0.002);
  EXPECT_GT(tree_motion, 0.01);
}

TEST(OrchardTest, TallSpindleFacts) {
  OrchardParams params;
  for (uint32_t seed = 1; seed <= 5; ++seed) {
    const Orchard o = GenerateOrchard(params, seed);
    ASSERT_EQ(o.trunk_x.size(), 5u);
    for (size_t t = 1; t < o.trunk_x.size(); ++t) {
      const double spacing = o.trunk_x[t] - o.trunk_x[t - 1];
      EXPECT_GE(spacing, params.spacing_min - 1e-9);
      EXPECT_LE(spacing, params.spacing_max + 1e-9);
    }
    int laterals = 0, subs = 0;
    for (const Branch& b : o.branches) {
      if (b.type == Branch::Type::kLeader) {
        const double h = b.points.back().z() - b.points.front().z();
        EXPECT_GT(h, 2.6);
        EXPECT_LT(h, 3.3);
      } else if (b.type == Branch::Type::kLateral) {
        ++laterals;
        EXPECT_GE(b.points.front().z(), params.first_lateral_min - 0.05);
        EXPECT_GE(2 * b.radii.front(), params.lateral_diameter_min - 1e-9);
        EXPECT_LE(2 * b.radii.front(), params.lateral_diameter_max + 1e-9);
        EXPECT_GT(b.radii.front(), b.radii.back());  // tapered
        double length = 0.0;
        for (size_t k = 1; k < b.points.size(); ++k)
          length += (b.points[k] - b.points[k - 1]).norm();
        EXPECT_GE(length, params.lateral_length_min);  // measured from the leader axis
        EXPECT_LE(length, params.lateral_length_max + 0.04);
      } else {
        ++subs;
        EXPECT_GE(b.parent_id, 0);
      }
    }
    EXPECT_GT(laterals, 5 * 8);
    EXPECT_GT(subs, 0);
    EXPECT_EQ(o.wires.size(), 4u);
    EXPECT_NEAR(o.wires.front().p0.z(), 0.6, 1e-9);
    EXPECT_NEAR(o.wires.back().p0.z(), 3.0, 1e-9);
    EXPECT_GE(o.posts.size(), 2u);
    // One cut point per lateral, on the lateral, close to the trunk.
    EXPECT_EQ(static_cast<int>(o.pruning_points.size()), laterals);
    for (const PruningPointGt& p : o.pruning_points) {
      const Branch& lateral = o.branches[p.branch_id];
      ASSERT_EQ(lateral.id, p.branch_id);
      EXPECT_EQ(lateral.type, Branch::Type::kLateral);
      const Eigen::Vector3d base = lateral.points.front();  // on the leader axis
      const double from_axis = (p.position - base).norm();
      EXPECT_GT(from_axis, params.stub_length);
      EXPECT_LT(from_axis, params.stub_length + 0.04);
      EXPECT_NEAR(p.axis.norm(), 1.0, 1e-9);
      // On the surface (one radius from the axis, across the branch), facing the robot.
      EXPECT_NEAR((p.position - p.axis_point).norm(), 0.5 * p.diameter, 1e-9);
      EXPECT_NEAR((p.position - p.axis_point).dot(p.axis), 0.0, 1e-9);
      EXPECT_LT(p.position.y(), p.axis_point.y());
      EXPECT_GT(p.diameter, 0.003);
      EXPECT_LT(p.diameter, params.lateral_diameter_max + 1e-9);
    }
  }
}

TEST(OrchardTest, BackgroundRowsLeaveTheTargetRowAsItWasAndStayOutOfReach) {
  OrchardParams cluttered;
  cluttered.background_rows = 3;
  const Orchard alone = GenerateOrchard(OrchardParams(), 42);
  const Orchard clutter = GenerateOrchard(cluttered, 42);
  // The target row, its trellis and its cuts are those of the row alone.
  ASSERT_GT(clutter.branches.size(), alone.branches.size());
  for (size_t i = 0; i < alone.branches.size(); ++i) {
    EXPECT_EQ(clutter.branches[i].points, alone.branches[i].points);
    EXPECT_EQ(clutter.branches[i].row, 0);
  }
  ASSERT_EQ(clutter.pruning_points.size(), alone.pruning_points.size());
  for (size_t i = 0; i < alone.pruning_points.size(); ++i) {
    EXPECT_EQ(clutter.pruning_points[i].position, alone.pruning_points[i].position);
  }
  EXPECT_EQ(clutter.trunk_x, alone.trunk_x);
  // The rows behind: whole trees (ids and parents of their own), row_spacing apart, every
  // point at least 1.5 m behind the target row's trunks.
  std::map<int, int> leaders_per_row;
  std::set<uint32_t> ids;
  for (const Branch& b : clutter.branches) {
    EXPECT_TRUE(ids.insert(b.id).second) << "duplicate branch id " << b.id;
    if (b.row == 0) continue;
    if (b.type == Branch::Type::kLeader) {
      ++leaders_per_row[b.row];
      EXPECT_NEAR(b.points.front().y(), cluttered.row_y + b.row * cluttered.row_spacing, 0.05);
    } else {
      ASSERT_GE(b.parent_id, 0);
      EXPECT_EQ(clutter.branches[b.parent_id].row, b.row);
      EXPECT_EQ(clutter.branches[b.parent_id].tree_id, b.tree_id);
    }
    for (const Eigen::Vector3d& p : b.points) EXPECT_GT(p.y(), cluttered.row_y + 1.5);
  }
  EXPECT_EQ(leaders_per_row, (std::map<int, int>{{1, 9}, {2, 9}, {3, 9}}));
  // Rendered (untextured, closed), not in the collision world.
  EXPECT_EQ(clutter.CollisionCylinders().size(), alone.CollisionCylinders().size());
  EXPECT_GT(clutter.CollisionCylinders(true).size(), 4 * alone.CollisionCylinders().size());
  const std::vector<Mesh> meshes = clutter.BuildMeshes(), alone_meshes = alone.BuildMeshes();
  ASSERT_EQ(meshes.size(), 3u);
  ASSERT_EQ(alone_meshes.size(), 2u);
  EXPECT_EQ(meshes[0].indices, alone_meshes[0].indices);
  EXPECT_TRUE(meshes[1].closed);
  for (const Vertex& v : meshes[1].vertices) ASSERT_EQ(v.tex_mix, 0.0f);
  EXPECT_FALSE(meshes[2].casts_shadows);  // the ground
  EXPECT_EQ(meshes[2].indices, alone_meshes[1].indices);
}

TEST(OrchardTest, RejectsBadParameters) {
  OrchardParams params;
  params.spacing_max = 0.5;  // < spacing_min
  EXPECT_THROW(GenerateOrchard(params, 1), std::invalid_argument);
  params = OrchardParams();
  params.tube_sides = 2;
  try {
    ValidateOrchardParams(params);
    FAIL() << "tube_sides = 2 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tube_sides"), std::string::npos);
  }
  params = OrchardParams();
  params.background_rows = 1;
  params.row_spacing = 1.0;  // the next row within the arm's reach
  try {
    ValidateOrchardParams(params);
    FAIL() << "row_spacing = 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("orchard/row_spacing"), std::string::npos) << e.what();
  }
}

// A pruning cut: the lateral ends at the cut's axis point (the stub stays), its sub-branches
// and its pruning point leave the world, nothing else changes; an unknown point changes nothing.
TEST(OrchardTest, ACutShortensTheLateralToItsStubAndTakesItsSubBranches) {
  const OrchardParams params;
  Orchard world = GenerateOrchard(params, 7);
  // A lateral with sub-branches.
  const PruningPointGt* cut = nullptr;
  for (const PruningPointGt& p : world.pruning_points) {
    for (const Branch& b : world.branches) {
      if (b.type == Branch::Type::kSubBranch && b.parent_id == static_cast<int>(p.branch_id)) {
        cut = &p;
        break;
      }
    }
    if (cut) break;
  }
  ASSERT_NE(cut, nullptr);
  const PruningPointGt target = *cut;
  const Orchard before = world;
  std::set<uint32_t> subs;
  for (const Branch& b : before.branches)
    if (b.parent_id == static_cast<int>(target.branch_id)) subs.insert(b.id);

  CutResult result;
  std::string message;
  ASSERT_TRUE(CutAtPruningPoint(target.id, &world, &result, &message)) << message;
  EXPECT_EQ(result.branch_id, target.branch_id);
  EXPECT_EQ(std::set<uint32_t>(result.removed_branches.begin(), result.removed_branches.end()),
            subs);
  EXPECT_EQ(result.removed_points, std::vector<uint32_t>{target.id});
  EXPECT_EQ(world.branches.size(), before.branches.size() - subs.size());
  EXPECT_EQ(world.pruning_points.size(), before.pruning_points.size() - 1);
  const Branch* stub = nullptr;
  for (const Branch& b : world.branches) {
    EXPECT_EQ(subs.count(b.id), 0u) << "sub-branch " << b.id << " survived the cut";
    if (b.id == target.branch_id) stub = &b;
  }
  ASSERT_NE(stub, nullptr);
  // The stub ends at the cut; it is the lateral's base up to there.
  EXPECT_LT((stub->points.back() - target.axis_point).norm(), 1e-9);
  EXPECT_EQ(stub->points.front(), before.branches[target.branch_id].points.front());
  double stub_length = 0.0;
  for (size_t i = 0; i + 1 < stub->points.size(); ++i)
    stub_length += (stub->points[i + 1] - stub->points[i]).norm();
  EXPECT_LT(stub_length, 0.12);  // the leader's radius + stub_length (5 cm)
  EXPECT_GT(result.removed_length, params.lateral_length_min - 0.12);
  EXPECT_EQ(stub->points.size(), stub->radii.size());
  EXPECT_EQ(stub->points.size(), stub->sway.size());
  // Every other branch and pruning point as it was.
  for (const Branch& b : before.branches) {
    if (b.id == target.branch_id || subs.count(b.id)) continue;
    bool found = false;
    for (const Branch& a : world.branches) {
      if (a.id != b.id) continue;
      found = true;
      EXPECT_EQ(a.points, b.points);
    }
    EXPECT_TRUE(found) << "branch " << b.id;
  }
  // The same cut again, or a point that never was: refused, nothing changes.
  const size_t branches = world.branches.size();
  EXPECT_FALSE(CutAtPruningPoint(target.id, &world, &result, &message));
  EXPECT_NE(message.find("no pruning point " + std::to_string(target.id)), std::string::npos)
      << message;
  EXPECT_FALSE(CutAtPruningPoint(100000, &world, &result, &message));
  EXPECT_EQ(world.branches.size(), branches);
}

}  // namespace
}  // namespace pruning_sim
