// The one way the C++ nodes of the stack read and check their parameters (the servo's
// visp_servo.yaml, the simulator's pruning_sim.yaml): a typed struct, whose members hold the
// defaults, is filled from the node's parameter tree; every problem is collected, none stops
// the reading, and all are reported at once. Keys are written with "/" as in the YAML file
// ("paper/gain_lateral"); each message names the key, the rule and the bad value. ROS-free: the
// tree is an XmlRpc value, which the node takes from the parameter server and a test loads
// from the YAML file (yaml_params.h).
#ifndef PRUNING_DESCRIPTION_PARAM_READER_H_
#define PRUNING_DESCRIPTION_PARAM_READER_H_

#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <xmlrpcpp/XmlRpcValue.h>
#include <Eigen/Core>

namespace pruning_description {

// Rules on values already read into a struct. Each failed rule adds "key: rule, got value".
class ParamChecks {
 public:
  template <typename T>
  void Check(bool ok, const std::string& key, const std::string& rule, const T& value) {
    if (!ok) Fail(key, rule, value);
  }
  // A rule between keys, whose message says what it compares (no single bad value).
  void Rule(bool ok, const std::string& key, const std::string& message) {
    if (!ok) errors_.push_back(key + ": " + message);
  }
  void Positive(const std::string& key, double value);     // > 0 and finite
  void NonNegative(const std::string& key, double value);  // >= 0 and finite
  void InRange(const std::string& key, double value, double lower, double upper);
  template <typename T>
  void Fail(const std::string& key, const std::string& rule, const T& value) {
    std::ostringstream message;
    message << key << ": " << rule << ", got " << value;
    errors_.push_back(message.str());
  }
  void Add(const std::vector<std::string>& errors) {
    errors_.insert(errors_.end(), errors.begin(), errors.end());
  }
  const std::vector<std::string>& errors() const { return errors_; }

 private:
  std::vector<std::string> errors_;
};

// Reads typed values from a parameter tree (a struct of structs), remembering every key it
// was asked for, so that the keys nobody asked for can be refused. An absent key leaves the
// value as it was: the default of the struct member it points to.
class ParamReader {
 public:
  // tree: the node's private parameters; file: the YAML file messages name, as in
  // "~paper/gain_lateral (visp_servo.yaml): must be a number, got 'fast'".
  ParamReader(const XmlRpc::XmlRpcValue& tree, const std::string& file);

  void Get(const std::string& key, bool* value);
  void Get(const std::string& key, int* value);
  void Get(const std::string& key, double* value);  // an integer is a number too
  void Get(const std::string& key, std::string* value);
  void Get(const std::string& key, std::vector<std::string>* value);
  void Get(const std::string& key, Eigen::Vector3d* value);  // a list of 3 numbers
  void Get(const std::string& key, Eigen::Vector3f* value);
  // A name from a fixed set: parse turns it into the value; allowed lists the names.
  template <typename T>
  void GetEnum(const std::string& key, bool (*parse)(const std::string&, T*),
               const std::string& allowed, T* value) {
    std::string text;
    const T before = *value;
    if (!ReadString(key, &text)) return;
    if (!parse(text, value)) {
      Bad(key, "must be one of " + allowed + ", got '" + text + "'");
    } else if (!(*value == before)) {
      differing_.push_back(key);
    }
  }
  // A key (or a whole sub-tree) that must be there; false, and an error, when it is not.
  bool Require(const std::string& key, const std::string& what);
  // A key of a shared file that this node does not use.
  void Accept(const std::string& key) { known_.insert(key); }
  bool Has(const std::string& key) const { return Find(key) != nullptr; }

  // An error for a key: "~key (file): what".
  void Bad(const std::string& key, const std::string& what);
  // The struct's own rules (ParamChecks, "key: rule, got value"), named like the rest.
  void AddChecks(const std::vector<std::string>& checks);
  // Refuses every key of the tree that no Get, Require or Accept named.
  void RefuseUnknownKeys();

  // Everything wrong so far, in the order found.
  const std::vector<std::string>& errors() const { return errors_; }
  // The keys whose value in the tree differs from the default they replaced (numbers: by more
  // than 1e-8 relative, the digits a YAML file writes); a test that loads the shipped file
  // expects none.
  const std::vector<std::string>& differing_defaults() const { return differing_; }

 private:
  const XmlRpc::XmlRpcValue* Find(const std::string& key) const;
  // The value at key, or nullptr when absent (the key is then known either way).
  const XmlRpc::XmlRpcValue* Lookup(const std::string& key);
  bool ReadString(const std::string& key, std::string* text);
  bool ReadNumber(const XmlRpc::XmlRpcValue& v, double* number) const;
  void CollectUnknown(const XmlRpc::XmlRpcValue& node, const std::string& prefix);

  XmlRpc::XmlRpcValue tree_;
  std::string file_;
  std::set<std::string> known_;
  std::vector<std::string> errors_;
  std::vector<std::string> differing_;
};

}  // namespace pruning_description

#endif  // PRUNING_DESCRIPTION_PARAM_READER_H_
