// Distance from a point to a polyline, for the sway tests (orchard_test, simulator_test).
#ifndef PRUNING_SIM_TEST_POLYLINE_DISTANCE_H_
#define PRUNING_SIM_TEST_POLYLINE_DISTANCE_H_

#include <algorithm>
#include <cmath>
#include <vector>

#include <Eigen/Core>

namespace pruning_sim {

// Distance from x to the polyline through points [m].
inline double DistanceToPolyline(const Eigen::Vector3d& x,
                                 const std::vector<Eigen::Vector3d>& points) {
  double best = INFINITY;
  for (size_t i = 0; i + 1 < points.size(); ++i) {
    const Eigen::Vector3d d = points[i + 1] - points[i];
    const double f = std::min(1.0, std::max(0.0, (x - points[i]).dot(d) / d.squaredNorm()));
    best = std::min(best, (points[i] + f * d - x).norm());
  }
  return best;
}

}  // namespace pruning_sim

#endif  // PRUNING_SIM_TEST_POLYLINE_DISTANCE_H_
