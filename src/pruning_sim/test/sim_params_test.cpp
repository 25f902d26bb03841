// The simulator node's parameters read without a master from the files its launch file loads
// (config/pruning_sim.yaml, pruning_description's d435_640x480.yaml under camera/ and
// ur5e_joint_limits.yaml under joint_limits/), typed as rosparam types them: no error, and the
// code's defaults are the files' values.
#include <dirent.h>

#include <algorithm>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "pruning_description/yaml_params.h"
#include "pruning_sim/sim_params.h"

namespace pruning_sim {
namespace {

std::string Lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += "\n  " + line;
  return text;
}

XmlRpc::XmlRpcValue ShippedTree() {
  XmlRpc::XmlRpcValue tree = pruning_description::LoadYamlParams(
      std::string(PRUNING_SIM_CONFIG_DIR) + "/pruning_sim.yaml");
  tree["camera"] = pruning_description::LoadYamlParams(std::string(PRUNING_DESCRIPTION_CONFIG_DIR) +
                                                       "/d435_640x480.yaml");
  tree["joint_limits"] = pruning_description::LoadYamlParams(
      std::string(PRUNING_DESCRIPTION_CONFIG_DIR) + "/ur5e_joint_limits.yaml");
  return tree;
}

TEST(SimParamsTest, TheShippedFilesReadWithoutErrorAndHoldTheCodeDefaults) {
  pruning_description::ParamReader reader(ShippedTree(), kSimConfigFile);
  NodeConfig node;
  SimConfig sim;
  ReadSimParams(&reader, &node, &sim);
  EXPECT_TRUE(reader.errors().empty()) << Lines(reader.errors());
  // SimConfig's defaults are the ideal simulator of the unit tests and the benchmark where the
  // files ask for more: the arm at half its speed (controller/velocity_scale 0.5 against 1.0),
  // the elbow's +-pi (JointLimit's default is the +-2 pi of the other five joints); the file
  // writes the board's -pi/2 to 8 digits. Every other key: the code's default is the file's.
  const std::vector<std::string> deliberate = {
      "joint_limits/joints/elbow_joint/min_position",
      "joint_limits/joints/elbow_joint/max_position",
      "controller/velocity_scale",
      "calibration_board/rpy",
  };
  EXPECT_EQ(reader.differing_defaults(), deliberate)
      << "the YAML files and the code disagree on:" << Lines(reader.differing_defaults());
  EXPECT_EQ(sim.joint_limits[2].max_position, M_PI);
  EXPECT_EQ(sim.velocity_scale, 0.5);
}

// rosparam load of a scenario over the node's namespace: its maps merge into the tree's.
void Overlay(const XmlRpc::XmlRpcValue& over, XmlRpc::XmlRpcValue* tree) {
  for (auto it = over.begin(); it != over.end(); ++it) {
    XmlRpc::XmlRpcValue value = it->second;
    if (value.getType() == XmlRpc::XmlRpcValue::TypeStruct && tree->hasMember(it->first) &&
        (*tree)[it->first].getType() == XmlRpc::XmlRpcValue::TypeStruct) {
      Overlay(value, &(*tree)[it->first]);
    } else {
      (*tree)[it->first] = value;
    }
  }
}

TEST(SimParamsTest, EveryScenarioReadsWithoutErrorOverTheShippedFile) {
  const std::string dir = std::string(PRUNING_SIM_CONFIG_DIR) + "/scenarios";
  std::vector<std::string> names;
  DIR* d = opendir(dir.c_str());
  ASSERT_NE(d, nullptr) << dir;
  while (const dirent* entry = readdir(d)) {
    const std::string name = entry->d_name;
    if (name.size() > 5 && name.substr(name.size() - 5) == ".yaml") names.push_back(name);
  }
  closedir(d);
  std::sort(names.begin(), names.end());
  for (const char* wanted : {"clutter.yaml", "low_sun.yaml", "occlusion.yaml"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), wanted), names.end()) << wanted;
  }
  for (const std::string& name : names) {
    XmlRpc::XmlRpcValue tree = ShippedTree();
    Overlay(pruning_description::LoadYamlParams(dir + "/" + name), &tree);
    pruning_description::ParamReader reader(tree, kSimConfigFile);
    NodeConfig node;
    SimConfig sim;
    ReadSimParams(&reader, &node, &sim);
    EXPECT_TRUE(reader.errors().empty()) << name << Lines(reader.errors());
    if (name == "low_sun.yaml") {
      EXPECT_TRUE(sim.light.per_trial && sim.renderer.shadows);
      EXPECT_LE(sim.light.sun_elevation_max, 20.5 * M_PI / 180.0);
    }
    if (name == "clutter.yaml") EXPECT_EQ(sim.orchard.background_rows, 3);
  }
}

TEST(SimParamsTest, EveryProblemIsReportedAtOnce) {
  XmlRpc::XmlRpcValue tree = ShippedTree();
  tree["orchard"]["num_tress"] = 5;
  tree["camera_latency"] = -1.0;
  tree["seed"] = std::string("one");
  XmlRpc::XmlRpcValue no_start;
  for (auto it = tree.begin(); it != tree.end(); ++it) {
    if (it->first != "start_joint_positions") no_start[it->first] = it->second;
  }
  pruning_description::ParamReader reader(no_start, kSimConfigFile);
  NodeConfig node;
  SimConfig sim;
  ReadSimParams(&reader, &node, &sim);
  const std::vector<std::string> expected = {
      "~seed (pruning_sim.yaml): must be an integer, got 'one'",
      "~start_joint_positions (pruning_sim.yaml): is required (a map joint name -> rad)",
      "~orchard/num_tress (pruning_sim.yaml): unknown parameter (misspelt?)",
      "~camera_latency (pruning_sim.yaml): must be in [0, 0.5] s, got -1",
  };
  EXPECT_EQ(reader.errors(), expected) << Lines(reader.errors());
}

}  // namespace
}  // namespace pruning_sim
