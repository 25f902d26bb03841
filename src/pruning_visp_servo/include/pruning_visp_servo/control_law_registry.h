// Control laws by name: the servo's `control_law` parameter and the StartServo request's
// control_law field pick one here. ROS-free.
//
// A new law (docs/controller.md, "Adding a control law"): a class implementing ControlLaw
// (control_law.h), registered once under its name before the servo starts a run with it:
//   RegisterControlLaw("my_law", [](const ServoParams& p, const CameraIntrinsics& k) {
//     return std::make_unique<MyLaw>(p, k);
//   });
// The built-in laws (paper, ibvs) are registered in control_law_registry.cpp.
#ifndef PRUNING_VISP_SERVO_CONTROL_LAW_REGISTRY_H_
#define PRUNING_VISP_SERVO_CONTROL_LAW_REGISTRY_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "pruning_visp_servo/control_law.h"

namespace pruning_visp_servo {

struct ServoParams;

// Makes a law for one run from the servo's parameters and the run's camera intrinsics; may
// throw std::invalid_argument (bad intrinsics, ...).
using ControlLawFactory = std::function<std::unique_ptr<ControlLaw>(
    const ServoParams& params, const CameraIntrinsics& intrinsics)>;

// Adds (or replaces) a law; false for an empty name or factory.
bool RegisterControlLaw(const std::string& name, ControlLawFactory factory);
bool IsControlLaw(const std::string& name);
// The registered names, sorted, and them joined as "a | b" for messages.
std::vector<std::string> ControlLawNames();
std::string ControlLawNameList();
// The law registered under name for a run; null when there is none.
std::unique_ptr<ControlLaw> MakeControlLaw(const std::string& name, const ServoParams& params,
                                           const CameraIntrinsics& intrinsics);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_CONTROL_LAW_REGISTRY_H_
