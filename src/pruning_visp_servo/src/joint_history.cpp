#include "pruning_visp_servo/joint_history.h"

#include <algorithm>

namespace pruning_visp_servo {

void JointHistory::Add(double stamp, const Vector6d& q) {
  if (!q.allFinite()) return;
  if (!states_.empty() && stamp < states_.back().first) states_.clear();
  if (!states_.empty() && stamp == states_.back().first) states_.pop_back();
  states_.emplace_back(stamp, q);
  while (states_.front().first < stamp - span_) states_.pop_front();
}

bool JointHistory::At(double stamp, Vector6d* q, double tolerance) const {
  if (states_.empty() || stamp < states_.front().first - tolerance ||
      stamp > states_.back().first + tolerance) {
    return false;
  }
  if (stamp >= states_.back().first) {
    *q = states_.back().second;
    return true;
  }
  if (stamp <= states_.front().first) {
    *q = states_.front().second;
    return true;
  }
  const auto after = std::upper_bound(
      states_.begin(), states_.end(), stamp,
      [](double t, const std::pair<double, Vector6d>& state) { return t < state.first; });
  const auto before = std::prev(after);
  const double share = (stamp - before->first) / (after->first - before->first);
  *q = before->second + share * (after->second - before->second);
  return true;
}

}  // namespace pruning_visp_servo
