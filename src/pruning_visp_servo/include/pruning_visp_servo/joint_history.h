// The last joint states by stamp, to know where the arm was when an image was captured: the
// images arrive one camera latency late, the joint states fresh (docs/controller.md, "Motion
// compensation"). ROS-free.
#ifndef PRUNING_VISP_SERVO_JOINT_HISTORY_H_
#define PRUNING_VISP_SERVO_JOINT_HISTORY_H_

#include <cstddef>
#include <deque>
#include <utility>

#include "pruning_visp_servo/ik_types.h"

namespace pruning_visp_servo {

class JointHistory {
 public:
  // span [s]: states older than the newest by more than this are dropped.
  explicit JointHistory(double span = 1.0) : span_(span) {}
  // A state at stamp [s]; one older than the newest restarts the history (a clock jump).
  void Add(double stamp, const Vector6d& q);
  void Clear() { states_.clear(); }
  // The joints at stamp, linearly interpolated between the two states around it; false when
  // stamp lies outside what the history covers (beyond its newest by more than tolerance).
  bool At(double stamp, Vector6d* q, double tolerance = 1e-3) const;
  size_t size() const { return states_.size(); }

 private:
  double span_;
  std::deque<std::pair<double, Vector6d>> states_;  // oldest first
};

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_JOINT_HISTORY_H_
