// Robust depth at a pixel of an aligned depth image: median of the valid pixels of a window,
// aware of the sensor's min-Z (nearer pixels read 0 or are unreliable). ROS-free.
#ifndef PRUNING_VISP_SERVO_ROBUST_DEPTH_H_
#define PRUNING_VISP_SERVO_ROBUST_DEPTH_H_

#include <string>
#include <vector>

namespace pruning_visp_servo {

// A depth image in metres, row-major; 0 or NaN = no data.
struct DepthImage {
  double stamp = 0.0;  // [s]
  int width = 0;
  int height = 0;
  std::vector<float> depth_m;
  float At(int row, int col) const { return depth_m[static_cast<size_t>(row) * width + col]; }
};

struct RobustDepthParams {
  int window_half_size = 3;         // window = (2 h + 1)^2 pixels around the point
  double min_z = 0.17;              // sensor min-Z [m]; nearer values are not data
  double max_z = 10.0;              // farthest valid depth [m]
  double min_valid_fraction = 0.3;  // of the window's pixels inside the image
};

struct DepthEstimate {
  bool valid = false;
  double depth = 0.0;           // median of the valid pixels [m] (valid only)
  int valid_pixels = 0;
  int window_pixels = 0;
  // Many pixels of the window have no data: with a last depth near min-Z this means the
  // target is closer than min-Z (the D435 reads 0 there), not that it vanished.
  bool mostly_empty = false;
  std::string reason;           // why not valid
};

DepthEstimate RobustDepthAt(const DepthImage& image, double u, double v,
                            const RobustDepthParams& params);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_ROBUST_DEPTH_H_
