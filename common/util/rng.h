#pragma once
/// The one random number generator of the project's math (estimation, planning, the lab):
/// xoshiro256** seeded through splitmix64, with uniform and normal variates computed here rather
/// than by <random>'s distributions, so a seed gives the same stream with every standard library.
/// Not for cryptography.

#include <cmath>
#include <cstdint>

namespace meshsense {

/// splitmix64 step: a good 64-bit mixer, also used to derive per-run seeds.
inline uint64_t SplitMix64(uint64_t* state) {
  uint64_t z = (*state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// An independent seed for stream `stream` of a master `seed` (e.g. Monte Carlo run i).
inline uint64_t DeriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t s = seed * 0xD1B54A32D192ED03ull + stream;
  SplitMix64(&s);
  return SplitMix64(&s);
}

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) { Seed(seed); }

  void Seed(uint64_t seed) {
    uint64_t s = seed;
    for (auto& w : s_) w = SplitMix64(&s);
    has_spare_ = false;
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

  /// Uniform on [0, 1) with 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  /// Uniform on [a, b).
  double Uniform(double a, double b) { return a + (b - a) * Uniform(); }
  /// Uniform integer in [0, n).
  int Index(int n) { return static_cast<int>(Uniform() * n); }

  /// Standard normal (Marsaglia's polar method; the second variate of each pair is kept).
  double Normal() {
    if (has_spare_) {
      has_spare_ = false;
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
    has_spare_ = true;
    return u * f;
  }
  double Normal(double mean, double sd) { return mean + sd * Normal(); }

  /// A seed for a derived stream (run r of an experiment, vehicle n of an epoch...).
  static uint64_t Derive(uint64_t seed, uint64_t a, uint64_t b = 0) {
    uint64_t z = seed ^ (0x9e3779b97f4a7c15ULL * (a + 1)) ^ (0xbf58476d1ce4e5b9ULL * (b + 1));
    return SplitMix64(&z);
  }

 private:
  static uint64_t Rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t s_[4];
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace meshsense
