#include "pruning_visp_servo/robust_depth.h"

#include <algorithm>
#include <cmath>

namespace pruning_visp_servo {
namespace {

bool IsData(float z, const RobustDepthParams& params) {
  return std::isfinite(z) && z >= params.min_z && z <= params.max_z;
}

}  // namespace

DepthEstimate RobustDepthAt(const DepthImage& image, double u, double v,
                            const RobustDepthParams& params) {
  DepthEstimate estimate;
  if (!std::isfinite(u) || !std::isfinite(v)) {
    estimate.reason = "pixel is not finite";
    return estimate;
  }
  if (image.width <= 0 || image.height <= 0 ||
      image.depth_m.size() != static_cast<size_t>(image.width) * image.height) {
    estimate.reason = "empty or malformed depth image";
    return estimate;
  }
  // Pixel (u, v) with 0 = left/top edge of pixel 0: the pixel containing it.
  const int col = static_cast<int>(std::floor(u));
  const int row = static_cast<int>(std::floor(v));
  if (col < 0 || row < 0 || col >= image.width || row >= image.height) {
    estimate.reason = "pixel outside the depth image";
    return estimate;
  }
  const int h = std::max(0, params.window_half_size);
  std::vector<float> values;
  values.reserve(static_cast<size_t>((2 * h + 1) * (2 * h + 1)));
  for (int r = std::max(0, row - h); r <= std::min(image.height - 1, row + h); ++r) {
    for (int c = std::max(0, col - h); c <= std::min(image.width - 1, col + h); ++c) {
      ++estimate.window_pixels;
      const float z = image.At(r, c);
      if (IsData(z, params)) values.push_back(z);
    }
  }
  estimate.valid_pixels = static_cast<int>(values.size());
  const double fraction = estimate.window_pixels > 0
                              ? static_cast<double>(values.size()) / estimate.window_pixels
                              : 0.0;
  estimate.mostly_empty = fraction < params.min_valid_fraction;
  if (estimate.mostly_empty) {
    estimate.reason = "too few valid depth pixels at the target (" +
                      std::to_string(estimate.valid_pixels) + "/" +
                      std::to_string(estimate.window_pixels) + ")";
    return estimate;
  }
  const size_t middle = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + middle, values.end());
  double median = values[middle];
  if (values.size() % 2 == 0) {
    const float lower = *std::max_element(values.begin(), values.begin() + middle);
    median = 0.5 * (median + lower);
  }
  estimate.valid = true;
  estimate.depth = median;
  return estimate;
}

double EstimateBranchRadius(const DepthImage& image, double u, double v, double z, double fx,
                            const RobustDepthParams& params) {
  constexpr int kMaxGap = 2;  // invalid or off-band pixels bridged inside the silhouette
  if (!std::isfinite(u) || !std::isfinite(v) || !(z > 0.0) || !(fx > 0.0) ||
      image.depth_m.size() != static_cast<size_t>(image.width) * image.height) {
    return NAN;
  }
  const int col = static_cast<int>(std::floor(u));
  const int row = static_cast<int>(std::floor(v));
  if (col < 0 || row < 0 || col >= image.width || row >= image.height) return NAN;
  // Directions 0, 90 deg (one pair) and 45, 135 deg (the other), as (dcol, drow).
  const int directions[4][2] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}};
  double inverse_chord[4];  // 1 / chord [1/px]; 0 = longer than any branch (along it)
  int bounded = 0;
  for (int d = 0; d < 4; ++d) {
    const double step_length = d < 2 ? 1.0 : std::sqrt(2.0);
    // A run longer than twice the widest branch's silhouette is along the branch.
    const int limit =
        static_cast<int>(std::ceil(2.0 * params.max_branch_radius * fx / z / step_length));
    int pixels = 1;  // the pixel (u, v) itself
    bool unbounded = false;
    for (const int sign : {1, -1}) {
      int last_in = 0;
      for (int k = 1; k - last_in <= kMaxGap + 1; ++k) {
        if (k > limit) {
          unbounded = true;
          break;
        }
        const int c = col + sign * k * directions[d][0];
        const int r = row + sign * k * directions[d][1];
        if (c < 0 || r < 0 || c >= image.width || r >= image.height) return NAN;
        const float value = image.At(r, c);
        if (IsData(value, params) && std::abs(value - z) <= params.branch_depth_band) last_in = k;
      }
      pixels += last_in;
    }
    inverse_chord[d] = unbounded ? 0.0 : 1.0 / (pixels * step_length);
    if (!unbounded) ++bounded;
  }
  if (bounded == 0) return NAN;  // a wide surface, not a branch
  double width_sum = 0.0;
  int pairs = 0;
  for (int pair = 0; pair < 2; ++pair) {
    const double a = inverse_chord[2 * pair], b = inverse_chord[2 * pair + 1];
    if (a > 0.0 || b > 0.0) {
      width_sum += 1.0 / std::hypot(a, b);
      ++pairs;
    }
  }
  const double width = width_sum / pairs;  // [px]
  if (width < 3.0 || width >= 2.0 * fx) return NAN;
  return std::min(params.max_branch_radius, width * z / (2.0 * fx - width));
}

}  // namespace pruning_visp_servo
