// Pinhole camera and D435 depth model of the simulated RealSense D435 colour stream.
//
// Pixel convention (used by the renderer, the projection helpers and every test):
// continuous pixel coordinates (u, v) have the CENTRE of pixel (column i, row j) at
// (u, v) = (i, j), so u = fx * x / z + cx is the column index of the pixel whose centre the
// ray hits, and pixel i covers u in [i - 0.5, i + 0.5). This is the OpenCV / ROS
// camera_info convention. The optical frame is x right, y down, z forward.
#ifndef PRUNING_SIM_CAMERA_MODEL_H_
#define PRUNING_SIM_CAMERA_MODEL_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "pruning_description/camera_intrinsics.h"

namespace pruning_sim {

// Intrinsics of the distortion-free colour camera (depth is aligned to it): the type the servo
// reads from camera_info.
using pruning_description::CameraIntrinsics;

// D435 depth model: valid range and stereo noise RMS = noise_factor * z^2 * subpixel / (fx * B).
struct DepthModel {
  double min_z = 0.17;        // [m]; nearer pixels read 0
  double max_z = 10.0;        // [m]; farther pixels read 0
  double baseline = 0.050;    // [m]
  double subpixel = 0.08;     // disparity RMS [px]
  double noise_factor = 3.0;  // multiplier of the stereo theory
  double depth_unit = 0.001;  // [m] per 16UC1 count
};

// Projects a point given in the optical frame. Returns false when z <= 0.
bool ProjectPoint(const CameraIntrinsics& camera, const Eigen::Vector3d& p_c, double* u, double* v);

// True when (u, v) lies inside the image (pixel-centre convention above).
bool InImage(const CameraIntrinsics& camera, double u, double v);

// RMS depth error of the D435 model at depth z [m].
double DepthNoiseRms(const DepthModel& model, double fx, double z);

// Turns clean linear depth [m] (0 = nothing) into D435-like 16UC1 depth: noise growing with
// z^2, quantised to depth_unit, 0 outside [min_z, max_z]. Seeded: the same (seed, frame) and
// input give the same output.
class DepthNoiser {
 public:
  DepthNoiser(const DepthModel& model, double fx, uint32_t seed);

  void Apply(const std::vector<float>& depth_m, uint64_t frame,
             std::vector<uint16_t>* depth_out) const;

 private:
  DepthModel model_;
  double fx_;
  uint32_t seed_;
  std::vector<float> gaussian_table_;  // standard normal samples, indexed by a per-pixel hash
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_CAMERA_MODEL_H_
