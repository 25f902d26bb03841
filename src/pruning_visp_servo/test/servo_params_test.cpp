// Parameter validation: the defaults are valid, every bad value names its key; the shipped
// config/visp_servo.yaml (read without a master, as rosparam types it) holds exactly the code's
// defaults, and each profile loads over it.
#include <algorithm>
#include <string>

#include <gtest/gtest.h>

#include "pruning_description/yaml_params.h"
#include "pruning_visp_servo/servo_params.h"

namespace pruning_visp_servo {
namespace {

bool HasErrorFor(const ServoParams& params, const std::string& key) {
  for (const std::string& error : ValidateServoParams(params)) {
    if (error.compare(0, key.size() + 1, key + ":") == 0) return true;
  }
  return false;
}

TEST(ServoParamsTest, DefaultsAreValid) {
  const std::vector<std::string> errors = ValidateServoParams(ServoParams());
  EXPECT_TRUE(errors.empty()) << errors.front();
}

TEST(ServoParamsTest, BadValuesNameTheirKey) {
  ServoParams p;
  p.paper.gain_lateral = -1.0;
  EXPECT_TRUE(HasErrorFor(p, "paper/gain_lateral"));
  const std::vector<std::string> errors = ValidateServoParams(p);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0], "paper/gain_lateral: must be in [1e-09, 0.01], got -1");

  p = ServoParams();
  p.realign_threshold_px = 5.0;
  EXPECT_TRUE(HasErrorFor(p, "realign_threshold_px"));
  p = ServoParams();
  p.stop_depth = 0.1;  // below the sensor's min-Z
  EXPECT_TRUE(HasErrorFor(p, "stop_depth"));
  p = ServoParams();
  p.ik_timeout = 0.5;  // longer than a control period
  EXPECT_TRUE(HasErrorFor(p, "ik/timeout"));
  p.ik_timeout = -0.01;
  EXPECT_TRUE(HasErrorFor(p, "ik/timeout"));
  p.ik_timeout = 0.0;  // no watchdog: a lockstep simulation
  EXPECT_FALSE(HasErrorFor(p, "ik/timeout"));
  p = ServoParams();
  p.lost_after_frames = 0;
  EXPECT_TRUE(HasErrorFor(p, "safety/lost_after_frames"));
  p = ServoParams();
  p.control_period = NAN;
  EXPECT_TRUE(HasErrorFor(p, "control_period"));
  p = ServoParams();
  p.ibvs.gain_at_infinity = 5.0;
  EXPECT_TRUE(HasErrorFor(p, "ibvs/gain_at_zero"));
  p = ServoParams();
  p.depth.branch_depth_band = 0.0;
  EXPECT_TRUE(HasErrorFor(p, "depth/branch_depth_band"));
  p = ServoParams();
  p.depth.branch_samples = 0;
  EXPECT_TRUE(HasErrorFor(p, "depth/branch_samples"));
  p = ServoParams();
  p.compensate_branch_radius = true;
  p.depth.max_branch_radius = 0.05;  // compensated stop 0.15 m < min-Z
  EXPECT_TRUE(HasErrorFor(p, "depth/max_branch_radius"));
  p.compensate_branch_radius = false;
  EXPECT_FALSE(HasErrorFor(p, "depth/max_branch_radius"));
}

std::string Lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += "\n  " + line;
  return text;
}

// The leaf keys of a parameter tree, written with "/".
void LeafKeys(const XmlRpc::XmlRpcValue& tree, const std::string& prefix,
              std::vector<std::string>* keys) {
  XmlRpc::XmlRpcValue& node = const_cast<XmlRpc::XmlRpcValue&>(tree);
  for (auto it = node.begin(); it != node.end(); ++it) {
    if (it->second.getType() == XmlRpc::XmlRpcValue::TypeStruct) {
      LeafKeys(it->second, prefix + it->first + "/", keys);
    } else {
      keys->push_back(prefix + it->first);
    }
  }
}

const std::string kConfigDir = PRUNING_SERVO_CONFIG_DIR;

TEST(ServoParamsTest, TheShippedYamlHoldsTheCodeDefaults) {
  pruning_description::ParamReader reader(
      pruning_description::LoadYamlParams(kConfigDir + "/visp_servo.yaml"), kServoConfigFile);
  ServoParams params;
  ReadServoParams(&reader, &params);
  EXPECT_TRUE(reader.errors().empty()) << Lines(reader.errors());
  EXPECT_TRUE(reader.differing_defaults().empty())
      << "visp_servo.yaml and servo_params.h disagree on:" << Lines(reader.differing_defaults());
}

TEST(ServoParamsTest, EachProfileLoadsOverTheYamlAndChangesOnlyItsOwnKeys) {
  const XmlRpc::XmlRpcValue base =
      pruning_description::LoadYamlParams(kConfigDir + "/visp_servo.yaml");
  for (const char* profile :
       {"paper_reproduction", "paper_reproduction_stop_frame", "motion_compensation"}) {
    const XmlRpc::XmlRpcValue overlay =
        pruning_description::LoadYamlParams(kConfigDir + "/profiles/" + profile + ".yaml");
    std::vector<std::string> profile_keys;
    LeafKeys(overlay, "", &profile_keys);
    pruning_description::ParamReader reader(pruning_description::MergeParams(base, overlay),
                                            kServoConfigFile);
    ServoParams params;
    ReadServoParams(&reader, &params);
    EXPECT_TRUE(reader.errors().empty()) << profile << Lines(reader.errors());
    EXPECT_FALSE(reader.differing_defaults().empty()) << profile << " changes nothing";
    for (const std::string& key : reader.differing_defaults()) {
      EXPECT_NE(std::find(profile_keys.begin(), profile_keys.end(), key), profile_keys.end())
          << profile << ": " << key << " changed, but the profile does not set it";
    }
  }
  ServoParams paper;
  pruning_description::ParamReader reader(
      pruning_description::MergeParams(base, pruning_description::LoadYamlParams(
                                                 kConfigDir + "/profiles/paper_reproduction.yaml")),
      kServoConfigFile);
  ReadServoParams(&reader, &paper);
  EXPECT_EQ(paper.paper.forward_step, 0.0008);
  EXPECT_FALSE(paper.align_before_approach);
}

TEST(ServoParamsTest, EveryReadingProblemIsReportedAtOnce) {
  XmlRpc::XmlRpcValue tree;
  tree["paper"]["gain_lateral"] = std::string("fast");
  tree["ik"]["solver"] = std::string("trac_ik");
  tree["safety"]["lost_after_frame"] = 3;
  tree["stop_depth"] = 0.1;
  pruning_description::ParamReader reader(tree, kServoConfigFile);
  ServoParams params;
  ReadServoParams(&reader, &params);
  const std::vector<std::string>& errors = reader.errors();
  const auto has = [&errors](const std::string& message) {
    return std::find(errors.begin(), errors.end(), message) != errors.end();
  };
  EXPECT_TRUE(has("~paper/gain_lateral (visp_servo.yaml): must be a number, got 'fast'"))
      << Lines(errors);
  EXPECT_TRUE(has("~ik/solver (visp_servo.yaml): must be one of paper | fast, got 'trac_ik'"))
      << Lines(errors);
  EXPECT_TRUE(has("~safety/lost_after_frame (visp_servo.yaml): unknown parameter (misspelt?)"))
      << Lines(errors);
  EXPECT_TRUE(has("~stop_depth (visp_servo.yaml): must be in [0.05, 2], got 0.1") ||
              has("~stop_depth (visp_servo.yaml): must be >= depth/min_z (the stop must be seen "
                  "by the depth sensor)"))
      << Lines(errors);
}

TEST(ServoParamsTest, NamesParse) {
  IkSolverType solver;
  EXPECT_TRUE(ParseIkSolver("fast", &solver));
  EXPECT_EQ(solver, IkSolverType::kFast);
  EXPECT_FALSE(ParseIkSolver("trac_ik", &solver));
  JacobianType jacobian;
  EXPECT_TRUE(ParseJacobianType("analytic", &jacobian));
  EXPECT_EQ(jacobian, JacobianType::kAnalytic);
  EXPECT_FALSE(ParseJacobianType("numeric", &jacobian));
}

}  // namespace
}  // namespace pruning_visp_servo
