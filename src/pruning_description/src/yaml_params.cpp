#include "pruning_description/yaml_params.h"

#include <algorithm>
#include <regex>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

namespace pruning_description {
namespace {

using XmlRpc::XmlRpcValue;

// PyYAML's YAML 1.1 resolver, which rosparam uses (sexagesimal and base-2/8/16 left out: the
// stack's files use none).
XmlRpcValue Scalar(const YAML::Node& node) {
  const std::string& text = node.Scalar();
  if (node.Tag() == "!") return XmlRpcValue(text);  // quoted: always a string
  static const std::regex kBool(
      "yes|Yes|YES|no|No|NO|true|True|TRUE|false|False|FALSE|on|On|ON|off|Off|OFF");
  static const std::regex kInt("[-+]?(0|[1-9][0-9_]*)");
  static const std::regex kFloat("[-+]?([0-9][0-9_]*)?\\.[0-9_]*([eE][-+][0-9]+)?");
  if (std::regex_match(text, kBool)) {
    const char c = text[0];
    const bool on = c == 'y' || c == 'Y' || c == 't' || c == 'T' || text == "on" || text == "On" ||
                    text == "ON";
    return XmlRpcValue(on);
  }
  std::string digits = text;
  digits.erase(std::remove(digits.begin(), digits.end(), '_'), digits.end());
  if (std::regex_match(text, kInt)) return XmlRpcValue(std::stoi(digits));
  if (std::regex_match(text, kFloat) && text != "." &&
      text.find_first_of("0123456789") != std::string::npos) {
    return XmlRpcValue(std::stod(digits));
  }
  return XmlRpcValue(text);
}

XmlRpcValue ToXmlRpc(const YAML::Node& node, const std::string& where) {
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      return Scalar(node);
    case YAML::NodeType::Sequence: {
      XmlRpcValue list;
      list.setSize(static_cast<int>(node.size()));
      for (size_t i = 0; i < node.size(); ++i) {
        list[static_cast<int>(i)] = ToXmlRpc(node[i], where + "[" + std::to_string(i) + "]");
      }
      return list;
    }
    case YAML::NodeType::Map: {
      XmlRpcValue tree;
      tree.begin();  // an empty map is a struct too
      for (const auto& item : node) {
        const std::string key = item.first.as<std::string>();
        tree[key] = ToXmlRpc(item.second, where + "/" + key);
      }
      return tree;
    }
    default:
      throw std::runtime_error("LoadYamlParams: " + where + " has no value");
  }
}

}  // namespace

XmlRpc::XmlRpcValue LoadYamlParams(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("LoadYamlParams: " + path + ": " + e.what());
  }
  if (root.IsNull()) {
    XmlRpc::XmlRpcValue empty;
    empty.begin();
    return empty;
  }
  return ToXmlRpc(root, path + ":");
}

XmlRpc::XmlRpcValue MergeParams(const XmlRpc::XmlRpcValue& base,
                                const XmlRpc::XmlRpcValue& overlay) {
  using XmlRpc::XmlRpcValue;
  if (base.getType() != XmlRpcValue::TypeStruct || overlay.getType() != XmlRpcValue::TypeStruct) {
    return overlay;
  }
  XmlRpcValue merged = base;
  XmlRpcValue& items = const_cast<XmlRpcValue&>(overlay);
  for (auto it = items.begin(); it != items.end(); ++it) {
    merged[it->first] =
        merged.hasMember(it->first) ? MergeParams(merged[it->first], it->second) : it->second;
  }
  return merged;
}

}  // namespace pruning_description
