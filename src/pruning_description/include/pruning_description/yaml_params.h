// A YAML parameter file read into the parameter tree a node gets from the parameter server,
// without a master: the tests of the nodes' parameters load the shipped files with it. Scalars
// get the types rosparam (PyYAML, YAML 1.1) gives them: 3 is an integer, 3.0 and 1.0e-4 are
// numbers, 1e-4 (no dot) and quoted values are strings, true / yes / on are booleans.
#ifndef PRUNING_DESCRIPTION_YAML_PARAMS_H_
#define PRUNING_DESCRIPTION_YAML_PARAMS_H_

#include <string>

#include <xmlrpcpp/XmlRpcValue.h>

namespace pruning_description {

// Throws std::runtime_error when the file does not read or parse.
XmlRpc::XmlRpcValue LoadYamlParams(const std::string& path);

// overlay loaded over base, as a second rosparam load into the same namespace does: structs
// merge key by key, every other value of overlay replaces base's.
XmlRpc::XmlRpcValue MergeParams(const XmlRpc::XmlRpcValue& base,
                                const XmlRpc::XmlRpcValue& overlay);

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_YAML_PARAMS_H_
