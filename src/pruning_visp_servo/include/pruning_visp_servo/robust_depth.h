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
  // Branch radius estimate (EstimateBranchRadius), used by stop/compensate_branch_radius.
  double branch_depth_band = 0.02;  // pixels within this of Z belong to the branch [m]
  double max_branch_radius = 0.02;  // estimates are clamped to this [m]
  double branch_max_z = 0.4;        // estimated only while the robust depth is below [m]
  int branch_samples = 10;          // the radius used is the median of this many estimates
};

struct DepthEstimate {
  bool valid = false;
  double depth = 0.0;  // median of the valid pixels [m] (valid only)
  int valid_pixels = 0;
  int window_pixels = 0;
  // Many pixels of the window have no data: with a last depth near min-Z this means the
  // target is closer than min-Z (the D435 reads 0 there), not that it vanished.
  bool mostly_empty = false;
  std::string reason;  // why not valid
};

DepthEstimate RobustDepthAt(const DepthImage& image, double u, double v,
                            const RobustDepthParams& params);

// Radius of the branch (a cylinder) whose surface is at robust depth z at pixel (u, v), from
// its silhouette in the depth image: along 4 directions (0, 45, 90, 135 deg) through the pixel
// the run of pixels within depth.branch_depth_band of z (gaps of up to 2 pixels allowed) gives
// a chord c_k; a strip of width W with normal at angle phi has c_k = W / |cos(theta_k - phi)|,
// so each orthogonal pair gives W = 1 / sqrt(1/c_a^2 + 1/c_b^2) (a run longer than twice the
// widest branch counts as 1/c = 0: along the branch); W is the mean of the pairs, in pixels,
// and r = W z / (2 fx - W) (the silhouette edges are at about z + r). fx: focal length [px].
// NaN when the silhouette is unusable: the run reaches the image border, every direction is
// unbounded (a wide surface: no branch) or W < 3 px. Clamped to depth.max_branch_radius.
double EstimateBranchRadius(const DepthImage& image, double u, double v, double z, double fx,
                            const RobustDepthParams& params);

}  // namespace pruning_visp_servo

#endif  // PRUNING_VISP_SERVO_ROBUST_DEPTH_H_
