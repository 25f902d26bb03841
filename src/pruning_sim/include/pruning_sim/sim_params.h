// The simulator node's parameters: NodeConfig (the node's own) and SimConfig (the simulator's),
// read from the node's parameter tree (pruning_description/param_reader.h). ROS-free: the node
// hands over the tree of the parameter server, the tests the one of the shipped YAML files.
#ifndef PRUNING_SIM_SIM_PARAMS_H_
#define PRUNING_SIM_SIM_PARAMS_H_

#include <string>
#include <vector>

#include "pruning_description/param_reader.h"
#include "pruning_description/topics.h"
#include "pruning_sim/simulator.h"

namespace pruning_sim {

// The file the node's parameters come from, named in every message.
constexpr char kSimConfigFile[] = "pruning_sim.yaml";

// Node-level settings (the rest is SimConfig).
struct NodeConfig {
  std::string mode = "lockstep";  // lockstep | realtime
  double lockstep_timeout = 1.0;  // bounded wall-clock wait for the answer to a frame [s]
  // The topic whose message names the image it answered (header.stamp) and says whether a
  // command went with it (command_sent): the servo's state.
  std::string answer_topic =
      pruning_description::topics::Global(pruning_description::topics::kServoState);
  // Capture to publish [s]; the images keep the capture stamp. The D435's colour latency.
  double camera_latency = 0.066;
  std::string camera_frame = "camera_color_optical_frame";
};

// One message per bad value of the node's own settings, "key: rule, got value".
std::vector<std::string> NodeConfigErrors(const NodeConfig& node);

// Reads the node's parameters (pruning_sim.yaml, ~camera from pruning_description's
// d435_640x480.yaml, ~joint_limits from its ur5e_joint_limits.yaml) into the typed configs,
// refuses unknown keys and adds the messages of NodeConfigErrors and SimConfigErrors: the reader
// then holds every problem, each as "~key (pruning_sim.yaml): what".
void ReadSimParams(pruning_description::ParamReader* reader, NodeConfig* node, SimConfig* sim);

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SIM_PARAMS_H_
