#pragma once
/// Integer floor and ceil of floats, shared by the level scanner's and the forward view's sample
/// cells (private to core/src).
#include <algorithm>
#include <cstdint>

namespace levelscan::detail {

/// floor() as an integer, without the libm call that baseline x86-64 needs for std::floor;
/// identical to std::floor for every value it is used on (clamped far beyond any image). In
/// float: trunc(x) is an integer-valued float, so converting it back is exact. NaN gives the low
/// clamp (std::max returns its first argument when the compare fails), so a NaN footprint edge
/// makes an empty span, never a NaN cast.
inline std::int64_t floor_i64(float x) {
  x = std::min(std::max(-4.0e18f, x), 4.0e18f);
  const auto t = static_cast<std::int64_t>(x);
  return t - (x < static_cast<float>(t) ? 1 : 0);
}
/// ceil() as an integer: ceil(x) = -floor(-x) exactly.
inline std::int64_t ceil_i64(float x) { return -floor_i64(-x); }

}  // namespace levelscan::detail
