#pragma once
/// The scanner's sample cells as the level scanner's plot and the forward view's wall mask splat
/// them (private to core/src): one model of the cell, worked out a chunk of points at a time in
/// loops the compiler vectorizes (the same correctly rounded operations, lane by lane).
#include <cmath>
#include <cstdint>
#include <cstring>

#include "levelscan/core/scan_params.hpp"

namespace levelscan::detail {

/// Points per chunk of cells.
constexpr std::uint32_t kCellChunk = 64;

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

/// Half-sides (hu[i], hv[i]) of the cells of points (u[i], v[i]), i < n <= kCellChunk, on planes
/// at depth k[i] facing the scanner at the origin: the cell of a grid of half steps half_u (pan,
/// or y/x for a pinhole) and half_v (tilt, or z/x), its sides the grid's Jacobian times the steps.
inline void cell_half_sides(CellModel cells, const float* u, const float* v, const float* k, float half_u,
                            float half_v, std::uint32_t n, float* hu, float* hv) {
  if (cells == CellModel::kPinhole) {  // u = k y/x, v = k z/x
    for (std::uint32_t i = 0; i < n; ++i) {
      hu[i] = half_u * k[i];
      hv[i] = half_v * k[i];
    }
    return;
  }
  float rho2[kCellChunk], rho[kCellChunk];
  for (std::uint32_t i = 0; i < n; ++i) rho2[i] = k[i] * k[i] + u[i] * u[i];
  sqrt_all(rho2, rho, n);
  for (std::uint32_t i = 0; i < n; ++i) {
    hu[i] = half_u * rho2[i] / k[i];
    hv[i] = half_v * (rho2[i] + v[i] * v[i]) / rho[i];
  }
}

}  // namespace levelscan::detail
