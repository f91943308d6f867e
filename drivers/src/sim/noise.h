#pragma once
// Deterministic random numbers for the simulator (private header).
//
// Two flavours, both independent of the standard library's distributions (whose algorithms differ between
// implementations) and of thread scheduling:
//  * CounterNoise: a counter-based generator. A draw is a pure function of (seed, stream, a, b), so each
//    laser ray or IMU sample gets its own numbers whatever thread computes it and in whatever order.
//  * SplitMix64: a small sequential generator for world generation, which runs on one thread.

#include <cmath>
#include <cstdint>

namespace tilam::sim::detail {

/// The splitmix64 finaliser (Steele, Lea, Flood 2014): a bijective 64-bit mix.
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// 64 random bits to a double in the open interval (0, 1).
inline double unitOpen(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * (1.0 / 9007199254740992.0);  // 2^-53
}

/// Box-Muller from two open-interval uniforms.
inline double gaussianFromUniforms(double u1, double u2) {
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

/// Independent noise streams of the simulator. Values are part of the output: do not renumber.
enum class Stream : std::uint64_t {
  LaserRange = 1,
  LaserDropout = 2,
  LaserIntensity = 3,
  ImuAttitude = 4,
  ImuRate = 5,
  ImuBias = 6,
  OdometrySlip = 7,
  OdometrySpeed = 8,
  PathTracking = 9,
};

/// Counter-based noise: every draw is a hash of (seed, stream, a, b).
class CounterNoise {
 public:
  CounterNoise(std::uint64_t seed, Stream stream)
      : key_(mix64(mix64(seed) ^ (static_cast<std::uint64_t>(stream) * 0xD1B54A32D192ED03ULL))) {}

  std::uint64_t bits(std::uint64_t a, std::uint64_t b = 0) const { return mix64(mix64(key_ ^ a) ^ b); }
  /// Uniform in (0, 1).
  double uniform(std::uint64_t a, std::uint64_t b = 0) const { return unitOpen(bits(a, b)); }
  /// Standard normal.
  double gaussian(std::uint64_t a, std::uint64_t b = 0) const {
    const std::uint64_t h = bits(a, b);
    return gaussianFromUniforms(unitOpen(h), unitOpen(mix64(h)));
  }

 private:
  std::uint64_t key_;
};

/// A sequential generator: the splitmix64 mix of a counter (for single-threaded generation).
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}

  std::uint64_t next() { return mix64(state_++); }
  /// Uniform in (lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * unitOpen(next()); }
  /// Standard normal.
  double gaussian() {
    const double u1 = unitOpen(next());
    return gaussianFromUniforms(u1, unitOpen(next()));
  }

 private:
  std::uint64_t state_;
};

}  // namespace tilam::sim::detail
