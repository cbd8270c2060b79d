#pragma once
// The level scanner's internals shared by its parts (core/src/level/*.cpp): the exact sums' types,
// the few constants and vector helpers more than one part reads, and a component's accumulator.
// Private to core/; each part keeps its own constants and helpers.
#include <cstdint>
#include <limits>

#include "levelscan/core/level_scanner.hpp"

namespace levelscan {
namespace level_detail {

__extension__ typedef unsigned __int128 UInt128;

inline constexpr std::uint32_t kInvalid = std::numeric_limits<std::uint32_t>::max();

inline constexpr std::int32_t kModeBinTicks = kTicksPerLevelStep / kModeBinsPerLevelStep;

inline constexpr std::uint32_t kAxisModeBins = 2 * kModeBinsPerLevelStep + 2;

// A level window spans at most 2 kTicksPerLevelStep ticks (ceil(dL - step) .. floor(dL + step)).
static_assert(2 * kTicksPerLevelStep / kModeBinTicks < kAxisModeBins, "a window's k bins fit");

/// Four 32-bit lanes (the GCC/Clang vector extension: SSE2 on x86-64, NEON on arm64). Tick mode
/// keeps the per-component minima and maxima of (k, u, v) in them: in general registers, six
/// running extremes spill in the hot loop.
typedef std::int32_t Lanes4 __attribute__((vector_size(16)));

typedef float Floats4 __attribute__((vector_size(16)));

inline Lanes4 lanes_min(Lanes4 a, Lanes4 b) {
  const Lanes4 lt = a < b;  // all ones where a < b
  return (a & lt) | (b & ~lt);
}

inline Lanes4 lanes_max(Lanes4 a, Lanes4 b) {
  const Lanes4 gt = a > b;
  return (a & gt) | (b & ~gt);
}

/// Per-lane minimum and maximum (minps/maxps: for finite lanes the order-free min and max).
inline Floats4 lanes_min(Floats4 a, Floats4 b) { return a < b ? a : b; }

inline Floats4 lanes_max(Floats4 a, Floats4 b) { return a > b ? a : b; }

}  // namespace level_detail

/// Per-component exact sums over one level: counts, integer tick sums, min/max, mode bins.
struct LevelScanner::Accum {
  std::uint32_t count = 0;
  std::int64_t sum[3] = {0, 0, 0};  // k ticks from the window's low end; u, v sub-pixel ticks
  level_detail::UInt128 sq[3] = {0, 0, 0};
  float min_uv[2] = {0, 0}, max_uv[2] = {0, 0};  // float mode
  std::int32_t min_s[2] = {0, 0}, max_s[2] = {0, 0};  // tick mode: frame-relative sub-pixel ticks
  std::int32_t min_k = 0, max_k = 0;
  std::uint32_t k_bins[level_detail::kAxisModeBins] = {};
  std::uint32_t mode_u = 0, mode_v = 0;  // offsets of the u column and v row bins in mode_bins_
  std::uint32_t col_bin0 = 0, row_bin0 = 0;  // mode_bins_ index of pixel column / row 0
  std::int32_t plane = -1;
  std::uint8_t image_label = 0;  // candidate number in the label image
};

}  // namespace levelscan
