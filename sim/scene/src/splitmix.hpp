#pragma once
/// The generator's only source of randomness: splitmix64 (Steele, Lea, Flood 2014), used both as a
/// sequential stream (scene drawing) and counter-based (one independent draw per ray and purpose),
/// so results do not depend on iteration order, compiler or standard library.
#include <cmath>
#include <cstdint>

namespace levelscan::sim::detail {

constexpr std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// A uniform double in (0, 1] from 53 bits of h.
inline double unit_from_bits(std::uint64_t h) {
  return static_cast<double>((h >> 11) + 1) * (1.0 / 9007199254740992.0);
}

/// The counter-based draw number `stream` of ray `index` under `seed`.
inline std::uint64_t keyed_bits(std::uint64_t seed, std::uint64_t index, std::uint64_t stream) {
  return splitmix64(seed ^ splitmix64(index * 8u + stream));
}

/// Standard normal by Box-Muller from two keyed uniforms.
inline double keyed_normal(std::uint64_t seed, std::uint64_t index, std::uint64_t stream) {
  const double u1 = unit_from_bits(keyed_bits(seed, index, stream));
  const double u2 = unit_from_bits(keyed_bits(seed, index, stream + 1));
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(kTwoPi * u2);
}

/// Sequential stream for drawing scenes.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next() {
    state_ += 0x9e3779b97f4a7c15ULL;
    return splitmix64(state_);
  }
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) {
    return lo + (hi - lo) * (unit_from_bits(next()) - 0x1p-53);
  }
  /// Uniform integer in [lo, hi].
  int uniform_int(int lo, int hi) {
    const auto span = static_cast<std::uint64_t>(static_cast<std::int64_t>(hi) - lo + 1);
    return lo + static_cast<int>(next() % span);
  }

 private:
  std::uint64_t state_;
};

}  // namespace levelscan::sim::detail
