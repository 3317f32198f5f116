// Seeded randomness. One run has one seed, and the same seed gives the same run. Two flavours:
//  - Rng: a sequential stream (std::mt19937_64) for decisions taken one after another;
//  - CounterRng: a stateless, counter-based generator (SplitMix64 finaliser over a key), so that
//    work split across threads (one LiDAR ray each) draws the same numbers whatever the thread
//    count or schedule: the draw for (stream, counter) depends on nothing else.
// Never std::random_device, never the wall clock.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>

namespace cb {

/// SplitMix64 finaliser: a bijective 64-bit mixer with good avalanche (Steele et al. 2014).
constexpr uint64_t Mix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// Derives an independent seed for a named sub-stream (sensor noise, sampling planner, ...).
constexpr uint64_t DeriveSeed(uint64_t seed, uint64_t stream) { return Mix64(seed ^ Mix64(stream)); }

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  double Uniform(double lo = 0.0, double hi = 1.0) { return std::uniform_real_distribution<double>(lo, hi)(engine_); }
  double Normal(double mean = 0.0, double stddev = 1.0) {
    return std::normal_distribution<double>(mean, stddev)(engine_);
  }
  int UniformInt(int lo, int hi) { return std::uniform_int_distribution<int>(lo, hi)(engine_); }
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
};

/// Stateless draws keyed by (seed, a, b, c): the same key always gives the same number.
class CounterRng {
 public:
  explicit CounterRng(uint64_t seed) : seed_(seed) {}

  uint64_t Bits(uint64_t a, uint64_t b = 0, uint64_t c = 0) const { return Mix64(Mix64(Mix64(seed_ ^ a) ^ b) ^ c); }
  /// Uniform in [0, 1) with 53 bits.
  double Uniform(uint64_t a, uint64_t b = 0, uint64_t c = 0) const {
    return static_cast<double>(Bits(a, b, c) >> 11) * 0x1.0p-53;
  }
  /// Standard normal by Box-Muller over two keyed uniforms.
  double Normal(uint64_t a, uint64_t b = 0, uint64_t c = 0) const {
    const double u1 = 1.0 - Uniform(a, b, 2 * c);  // (0, 1]
    const double u2 = Uniform(a, b, 2 * c + 1);
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t seed_;
};

}  // namespace cb
