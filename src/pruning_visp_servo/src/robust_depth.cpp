#include "pruning_visp_servo/robust_depth.h"

#include <algorithm>
#include <cmath>

namespace pruning_visp_servo {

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
      if (std::isfinite(z) && z >= params.min_z && z <= params.max_z) values.push_back(z);
    }
  }
  estimate.valid_pixels = static_cast<int>(values.size());
  const double fraction =
      estimate.window_pixels > 0 ? static_cast<double>(values.size()) / estimate.window_pixels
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

}  // namespace pruning_visp_servo
