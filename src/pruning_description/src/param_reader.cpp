#include "pruning_description/param_reader.h"

#include <algorithm>
#include <cmath>

namespace pruning_description {
namespace {

using XmlRpc::XmlRpcValue;

std::string Show(const XmlRpcValue& v) {
  if (v.getType() == XmlRpcValue::TypeString) return "'" + static_cast<std::string>(v) + "'";
  std::ostringstream os;
  os << v;
  return os.str();
}

// A YAML file writes a number to some 9 or 10 significant digits (1/30 as 0.0333333333, 1e-9
// relative away): what differs by more differs in what was meant.
bool Differs(double a, double b) {
  return std::abs(a - b) > 1e-8 * std::max(std::abs(a), std::abs(b));
}

}  // namespace

void ParamChecks::Positive(const std::string& key, double value) {
  if (!(value > 0.0) || !std::isfinite(value)) Fail(key, "must be > 0", value);
}

void ParamChecks::NonNegative(const std::string& key, double value) {
  if (!(value >= 0.0) || !std::isfinite(value)) Fail(key, "must be >= 0", value);
}

void ParamChecks::InRange(const std::string& key, double value, double lower, double upper) {
  if (!(value >= lower && value <= upper)) {
    std::ostringstream rule;
    rule << "must be in [" << lower << ", " << upper << "]";
    Fail(key, rule.str(), value);
  }
}

ParamReader::ParamReader(const XmlRpcValue& tree, const std::string& file)
    : tree_(tree), file_(file) {}

const XmlRpcValue* ParamReader::Find(const std::string& key) const {
  const XmlRpcValue* node = &tree_;
  size_t start = 0;
  while (start <= key.size()) {
    const size_t slash = std::min(key.find('/', start), key.size());
    const std::string name = key.substr(start, slash - start);
    if (node->getType() != XmlRpcValue::TypeStruct || !node->hasMember(name)) return nullptr;
    node = &(*const_cast<XmlRpcValue*>(node))[name];  // operator[] const is not in every xmlrpcpp
    start = slash + 1;
  }
  return node;
}

const XmlRpcValue* ParamReader::Lookup(const std::string& key) {
  known_.insert(key);
  return Find(key);
}

void ParamReader::Get(const std::string& key, bool* value) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return;
  if (v->getType() != XmlRpcValue::TypeBoolean)
    return Bad(key, "must be true or false, got " + Show(*v));
  const bool read = static_cast<bool>(*const_cast<XmlRpcValue*>(v));
  if (read != *value) differing_.push_back(key);
  *value = read;
}

void ParamReader::Get(const std::string& key, int* value) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return;
  if (v->getType() != XmlRpcValue::TypeInt) return Bad(key, "must be an integer, got " + Show(*v));
  const int read = static_cast<int>(*const_cast<XmlRpcValue*>(v));
  if (read != *value) differing_.push_back(key);
  *value = read;
}

bool ParamReader::ReadNumber(const XmlRpcValue& v, double* number) const {
  XmlRpcValue& value = const_cast<XmlRpcValue&>(v);
  if (v.getType() == XmlRpcValue::TypeDouble) {
    *number = static_cast<double>(value);
  } else if (v.getType() == XmlRpcValue::TypeInt) {
    *number = static_cast<int>(value);
  } else {
    return false;
  }
  return true;
}

void ParamReader::Get(const std::string& key, double* value) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return;
  double read;
  if (!ReadNumber(*v, &read)) return Bad(key, "must be a number, got " + Show(*v));
  if (Differs(read, *value)) differing_.push_back(key);
  *value = read;
}

bool ParamReader::ReadString(const std::string& key, std::string* text) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return false;
  if (v->getType() != XmlRpcValue::TypeString) {
    Bad(key, "must be a string, got " + Show(*v));
    return false;
  }
  *text = static_cast<std::string>(*const_cast<XmlRpcValue*>(v));
  return true;
}

void ParamReader::Get(const std::string& key, std::string* value) {
  std::string read;
  if (!ReadString(key, &read)) return;
  if (read != *value) differing_.push_back(key);
  *value = read;
}

void ParamReader::Get(const std::string& key, std::vector<std::string>* value) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return;
  std::vector<std::string> read;
  bool ok = v->getType() == XmlRpcValue::TypeArray;
  for (int i = 0; ok && i < v->size(); ++i) {
    const XmlRpcValue& item = (*const_cast<XmlRpcValue*>(v))[i];
    ok = item.getType() == XmlRpcValue::TypeString;
    if (ok) read.push_back(static_cast<std::string>(const_cast<XmlRpcValue&>(item)));
  }
  if (!ok) return Bad(key, "must be a list of strings, got " + Show(*v));
  if (read != *value) differing_.push_back(key);
  *value = read;
}

void ParamReader::Get(const std::string& key, Eigen::Vector3d* value) {
  const XmlRpcValue* v = Lookup(key);
  if (!v) return;
  Eigen::Vector3d read;
  bool ok = v->getType() == XmlRpcValue::TypeArray && v->size() == 3;
  for (int i = 0; ok && i < 3; ++i) ok = ReadNumber((*const_cast<XmlRpcValue*>(v))[i], &read[i]);
  if (!ok) return Bad(key, "must be a list of 3 numbers, got " + Show(*v));
  for (int i = 0; i < 3; ++i) {
    if (Differs(read[i], (*value)[i])) {
      differing_.push_back(key);
      break;
    }
  }
  *value = read;
}

void ParamReader::Get(const std::string& key, Eigen::Vector3f* value) {
  Eigen::Vector3d wide = value->cast<double>();
  const size_t differing_before = differing_.size();
  Get(key, &wide);
  // A float default differs from the file's decimal digits in double: compare as floats.
  if (differing_.size() > differing_before && wide.cast<float>() == *value) differing_.pop_back();
  *value = wide.cast<float>();
}

bool ParamReader::Require(const std::string& key, const std::string& what) {
  known_.insert(key);
  if (Has(key)) return true;
  Bad(key, what);
  return false;
}

void ParamReader::Bad(const std::string& key, const std::string& what) {
  errors_.push_back("~" + key + " (" + file_ + "): " + what);
}

void ParamReader::AddChecks(const std::vector<std::string>& checks) {
  for (const std::string& check : checks) {
    const size_t colon = check.find(": ");
    Bad(check.substr(0, colon), check.substr(colon + 2));
  }
}

void ParamReader::CollectUnknown(const XmlRpcValue& node, const std::string& prefix) {
  XmlRpcValue& tree = const_cast<XmlRpcValue&>(node);
  for (auto it = tree.begin(); it != tree.end(); ++it) {
    const std::string key = prefix + it->first;
    // A known sub-tree may still hold a misspelt key: only the leaves count.
    if (it->second.getType() == XmlRpcValue::TypeStruct && it->second.size() > 0) {
      CollectUnknown(it->second, key + "/");
    } else if (known_.count(key) == 0) {
      Bad(key, "unknown parameter (misspelt?)");
    }
  }
}

void ParamReader::RefuseUnknownKeys() {
  if (tree_.getType() == XmlRpcValue::TypeStruct) CollectUnknown(tree_, "");
}

}  // namespace pruning_description
