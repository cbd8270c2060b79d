#pragma once
/// Square roots of float arrays, shared by the level scanner's and the forward view's sample
/// cells (private to core/src).
#include <cmath>
#include <cstdint>
#include <cstring>

namespace levelscan::detail {

/// r[i] = std::sqrt(a[i]) for i < n: four at a time where SSE is (sqrtps rounds as sqrtss does,
/// both correctly), which the compiler does not do itself while std::sqrt may set errno.
inline void sqrt_all(const float* a, float* r, std::uint32_t n) {
  std::uint32_t i = 0;
#if defined(__SSE2__)
  typedef float Lanes __attribute__((vector_size(16)));
  for (; i + 4 <= n; i += 4) {
    Lanes x;
    std::memcpy(&x, a + i, sizeof x);
    const Lanes y = __builtin_ia32_sqrtps(x);
    std::memcpy(r + i, &y, sizeof y);
  }
#endif
  for (; i < n; ++i) r[i] = std::sqrt(a[i]);
}

}  // namespace levelscan::detail
