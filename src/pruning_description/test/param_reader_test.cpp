// The shared parameter reader on YAML files written here: typed values, defaults kept for
// absent keys, every problem reported at once with its key, rule and value, unknown keys
// refused, and rosparam's typing of YAML scalars.
#include <cstdio>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "pruning_description/param_reader.h"
#include "pruning_description/yaml_params.h"

namespace pruning_description {
namespace {

XmlRpc::XmlRpcValue Yaml(const std::string& text) {
  char path[] = "/tmp/param_reader_test_XXXXXX";
  const int fd = mkstemp(path);
  EXPECT_GE(fd, 0);
  std::ofstream(path) << text;
  const XmlRpc::XmlRpcValue tree = LoadYamlParams(path);
  std::remove(path);
  return tree;
}

struct Example {
  double gain = 0.5;
  int cycles = 3;
  bool enabled = false;
  std::string mode = "fast";
  std::vector<std::string> links = {"a"};
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  double untouched = 7.0;
};

void ReadExample(ParamReader* r, Example* e) {
  r->Get("control/gain", &e->gain);
  r->Get("control/cycles", &e->cycles);
  r->Get("enabled", &e->enabled);
  r->Get("mode", &e->mode);
  r->Get("links", &e->links);
  r->Get("xyz", &e->xyz);
  r->Get("untouched", &e->untouched);
}

TEST(ParamReaderTest, ReadsTypedValuesAndKeepsTheDefaultsOfAbsentKeys) {
  ParamReader r(Yaml("control: {gain: 2, cycles: 4}\nenabled: yes\nmode: slow\n"
                     "links: [b, c]\nxyz: [1, 2.5, 3]\n"),
                "example.yaml");
  Example e;
  ReadExample(&r, &e);
  r.RefuseUnknownKeys();
  EXPECT_TRUE(r.errors().empty()) << r.errors().front();
  EXPECT_EQ(e.gain, 2.0);  // an integer is a number too
  EXPECT_EQ(e.cycles, 4);
  EXPECT_TRUE(e.enabled);
  EXPECT_EQ(e.mode, "slow");
  EXPECT_EQ(e.links, (std::vector<std::string>{"b", "c"}));
  EXPECT_EQ(e.xyz, Eigen::Vector3d(1.0, 2.5, 3.0));
  EXPECT_EQ(e.untouched, 7.0);
  EXPECT_EQ(r.differing_defaults(), (std::vector<std::string>{"control/gain", "control/cycles",
                                                              "enabled", "mode", "links", "xyz"}));
}

TEST(ParamReaderTest, ReportsEveryProblemAtOnceWithKeyRuleAndValue) {
  ParamReader r(Yaml("control: {gain: fast, cycles: 2.5, gian: 1.0}\nenabled: 1\n"
                     "xyz: [1, 2]\nmode: '3'\nextra: {deep: {key: 1}}\n"),
                "example.yaml");
  Example e;
  ReadExample(&r, &e);
  ParamChecks checks;
  checks.InRange("untouched", e.untouched, 0.0, 1.0);
  checks.Rule(false, "mode", "must differ from mode");
  r.AddChecks(checks.errors());
  r.RefuseUnknownKeys();
  const std::vector<std::string> expected = {
      "~control/gain (example.yaml): must be a number, got 'fast'",
      "~control/cycles (example.yaml): must be an integer, got 2.5",
      "~enabled (example.yaml): must be true or false, got 1",
      "~xyz (example.yaml): must be a list of 3 numbers, got {1,2}",
      "~untouched (example.yaml): must be in [0, 1], got 7",
      "~mode (example.yaml): must differ from mode",
      "~control/gian (example.yaml): unknown parameter (misspelt?)",
      "~extra/deep/key (example.yaml): unknown parameter (misspelt?)",
  };
  EXPECT_EQ(r.errors(), expected);
  EXPECT_EQ(e.gain, 0.5) << "a bad value leaves the default";
  EXPECT_EQ(e.mode, "3") << "a quoted scalar is a string";
}

TEST(ParamReaderTest, RequireAndAcceptNameKeysOfSharedFiles) {
  ParamReader r(Yaml("camera: {fx: 600.0, distortion: [0, 0]}\n"), "sim.yaml");
  EXPECT_TRUE(r.Require("camera/fx", "missing"));
  EXPECT_FALSE(r.Require("start", "is required"));
  r.Accept("camera/distortion");
  double fx = 0.0;
  r.Get("camera/fx", &fx);
  r.RefuseUnknownKeys();
  EXPECT_EQ(r.errors(), (std::vector<std::string>{"~start (sim.yaml): is required"}));
  EXPECT_EQ(fx, 600.0);
}

TEST(ParamReaderTest, ScalarsGetRosparamsTypes) {
  const XmlRpc::XmlRpcValue tree =
      Yaml("a: 3\nb: 3.0\nc: 1.0e-4\nd: 1e-4\ne: 'x'\nf: off\ng: 0.0333333333\n");
  XmlRpc::XmlRpcValue t = tree;
  EXPECT_EQ(t["a"].getType(), XmlRpc::XmlRpcValue::TypeInt);
  EXPECT_EQ(t["b"].getType(), XmlRpc::XmlRpcValue::TypeDouble);
  EXPECT_EQ(static_cast<double>(t["c"]), 1.0e-4);
  EXPECT_EQ(t["d"].getType(), XmlRpc::XmlRpcValue::TypeString) << "YAML 1.1: no dot, no float";
  EXPECT_EQ(t["e"].getType(), XmlRpc::XmlRpcValue::TypeString);
  EXPECT_EQ(static_cast<bool>(t["f"]), false);
  EXPECT_EQ(static_cast<double>(t["g"]), 0.0333333333);
}

TEST(ParamReaderTest, AnOverlayReplacesOnlyItsOwnKeys) {
  XmlRpc::XmlRpcValue merged =
      MergeParams(Yaml("a: 1\nb: {c: 2, d: 3}\n"), Yaml("b: {d: 4}\ne: 5\n"));
  EXPECT_EQ(static_cast<int>(merged["a"]), 1);
  EXPECT_EQ(static_cast<int>(merged["b"]["c"]), 2);
  EXPECT_EQ(static_cast<int>(merged["b"]["d"]), 4);
  EXPECT_EQ(static_cast<int>(merged["e"]), 5);
}

}  // namespace
}  // namespace pruning_description
