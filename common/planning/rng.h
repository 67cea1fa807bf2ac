#pragma once
/// A small, portable random number generator for the planners and experiments: xoshiro256**
/// seeded through SplitMix64, with its own uniform and normal draws so that the same seed gives
/// the same numbers with any standard library.

#include <cmath>
#include <cstdint>

namespace meshsense::planning {

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) { Seed(seed); }

  void Seed(uint64_t seed) {
    uint64_t z = seed;
    for (auto& s : s_) s = SplitMix(&z);
    have_normal_ = false;
  }

  /// Next 64 random bits.
  uint64_t Next() {
    const uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  /// Uniform in [0, 1).
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  /// Uniform integer in [0, n).
  int Index(int n) { return static_cast<int>(Uniform() * n); }
  /// Standard normal (Marsaglia polar method).
  double Normal() {
    if (have_normal_) {
      have_normal_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * Uniform() - 1.0;
      v = 2.0 * Uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    have_normal_ = true;
    return u * f;
  }
  /// A seed for a derived stream (run r of an experiment, vehicle n of an epoch...).
  static uint64_t Derive(uint64_t seed, uint64_t a, uint64_t b = 0) {
    uint64_t z = seed ^ (0x9e3779b97f4a7c15ULL * (a + 1)) ^ (0xbf58476d1ce4e5b9ULL * (b + 1));
    return SplitMix(&z);
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static uint64_t SplitMix(uint64_t* z) {
    uint64_t x = (*z += 0x9e3779b97f4a7c15ULL);
    x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
    x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
    return x ^ (x >> 31);
  }
  uint64_t s_[4];
  bool have_normal_ = false;
  double spare_ = 0;
};

}  // namespace meshsense::planning
