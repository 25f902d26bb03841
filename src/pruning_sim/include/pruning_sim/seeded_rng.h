// Deterministic random draws for everything the simulator generates from a seed.
#ifndef PRUNING_SIM_SEEDED_RNG_H_
#define PRUNING_SIM_SEEDED_RNG_H_

#include <cmath>
#include <cstdint>
#include <random>

namespace pruning_sim {

// Uniform, integer and normal draws from std::mt19937_64. Why not the std distributions:
// they are implementation-defined (another standard library would build another orchard from
// the same seed); these conversions are not.
class SeededRng {
 public:
  explicit SeededRng(uint32_t seed) : engine_(seed) {}
  double Uniform(double lo, double hi) {
    const double unit = static_cast<double>(engine_() >> 11) * (1.0 / 9007199254740992.0);
    return lo + (hi - lo) * unit;
  }
  int Int(int lo, int hi) {
    return lo + static_cast<int>(Uniform(0.0, 1.0) * (hi - lo + 1 - 1e-9));
  }
  double Normal(double sigma) {  // Box-Muller
    const double u1 = Uniform(1e-12, 1.0), u2 = Uniform(0.0, 1.0);
    return sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  }

 private:
  std::mt19937_64 engine_;
};

}  // namespace pruning_sim

#endif  // PRUNING_SIM_SEEDED_RNG_H_
