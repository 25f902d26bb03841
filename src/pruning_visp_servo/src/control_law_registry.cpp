#include "pruning_visp_servo/control_law_registry.h"

#include <map>
#include <mutex>

#include "pruning_visp_servo/servo_params.h"

namespace pruning_visp_servo {
namespace {

struct Registry {
  std::mutex mutex;
  std::map<std::string, ControlLawFactory> factories;
};

// The built-in laws, registered when the registry is first used (not by static
// initialisers, which a static library's linker may drop).
Registry& TheRegistry() {
  static Registry* registry = [] {
    auto* r = new Registry();
    r->factories[PaperLaw::kName] = [](const ServoParams& p, const CameraIntrinsics&) {
      return std::make_unique<PaperLaw>(p.paper);
    };
    r->factories[IbvsLaw::kName] = [](const ServoParams& p, const CameraIntrinsics& k) {
      return std::make_unique<IbvsLaw>(p.ibvs, k, p.stop_depth, p.depth_memory);
    };
    return r;
  }();
  return *registry;
}

}  // namespace

bool RegisterControlLaw(const std::string& name, ControlLawFactory factory) {
  if (name.empty() || !factory) return false;
  Registry& registry = TheRegistry();
  std::lock_guard<std::mutex> lock(registry.mutex);
  registry.factories[name] = std::move(factory);
  return true;
}

bool IsControlLaw(const std::string& name) {
  Registry& registry = TheRegistry();
  std::lock_guard<std::mutex> lock(registry.mutex);
  return registry.factories.count(name) > 0;
}

std::vector<std::string> ControlLawNames() {
  Registry& registry = TheRegistry();
  std::lock_guard<std::mutex> lock(registry.mutex);
  std::vector<std::string> names;
  for (const auto& entry : registry.factories) names.push_back(entry.first);
  return names;
}

std::string ControlLawNameList() {
  std::string list;
  for (const std::string& name : ControlLawNames()) list += (list.empty() ? "" : " | ") + name;
  return list;
}

std::unique_ptr<ControlLaw> MakeControlLaw(const std::string& name, const ServoParams& params,
                                           const CameraIntrinsics& intrinsics) {
  ControlLawFactory factory;
  {
    Registry& registry = TheRegistry();
    std::lock_guard<std::mutex> lock(registry.mutex);
    const auto found = registry.factories.find(name);
    if (found == registry.factories.end()) return nullptr;
    factory = found->second;
  }
  return factory(params, intrinsics);
}

}  // namespace pruning_visp_servo
