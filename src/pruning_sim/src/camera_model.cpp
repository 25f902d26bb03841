#include "pruning_sim/camera_model.h"

#include <cmath>
#include <random>
#include <stdexcept>

namespace pruning_sim {
namespace {

constexpr int kGaussianTableBits = 16;

// SplitMix64: a fast, well-mixed hash of a 64-bit counter.
inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

}  // namespace

bool ProjectPoint(const CameraIntrinsics& camera, const Eigen::Vector3d& p_c, double* u,
                  double* v) {
  if (!(p_c.z() > 0.0)) return false;
  *u = camera.fx * p_c.x() / p_c.z() + camera.cx;
  *v = camera.fy * p_c.y() / p_c.z() + camera.cy;
  return true;
}

bool InImage(const CameraIntrinsics& camera, double u, double v) {
  return u >= -0.5 && v >= -0.5 && u < camera.width - 0.5 && v < camera.height - 0.5;
}

double DepthNoiseRms(const DepthModel& model, double fx, double z) {
  return model.noise_factor * z * z * model.subpixel / (fx * model.baseline);
}

DepthNoiser::DepthNoiser(const DepthModel& model, double fx, uint32_t seed)
    : model_(model), fx_(fx), seed_(seed) {
  if (!(fx > 0.0) || !(model.baseline > 0.0) || !(model.depth_unit > 0.0)) {
    throw std::invalid_argument("DepthNoiser: fx, baseline and depth_unit must be > 0");
  }
  std::mt19937 rng(0x5EEDu);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  gaussian_table_.resize(1u << kGaussianTableBits);
  for (float& g : gaussian_table_) g = normal(rng);
}

void DepthNoiser::Apply(const std::vector<float>& depth_m, uint64_t frame,
                        std::vector<uint16_t>* depth_out) const {
  depth_out->resize(depth_m.size());
  const double k = model_.noise_factor * model_.subpixel / (fx_ * model_.baseline);
  const double inv_unit = 1.0 / model_.depth_unit;
  const uint64_t frame_key = SplitMix64((static_cast<uint64_t>(seed_) << 32) ^ frame);
  const uint32_t mask = (1u << kGaussianTableBits) - 1u;
  const double max_count = 65535.0;
  for (size_t i = 0; i < depth_m.size(); ++i) {
    const double z = depth_m[i];
    if (!(z >= model_.min_z) || z > model_.max_z) {
      (*depth_out)[i] = 0;
      continue;
    }
    const uint64_t h = SplitMix64(frame_key + i);
    const double noise = k * z * z * gaussian_table_[h & mask];
    const double counts = std::round((z + noise) * inv_unit);
    (*depth_out)[i] = counts <= 0.0 ? 0 : static_cast<uint16_t>(std::min(counts, max_count));
  }
}

}  // namespace pruning_sim
