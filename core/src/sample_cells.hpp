#pragma once
/// The scanner's sample cells as the level scanner's plot and the forward view's wall mask splat
/// them (private to core/src): one model of the cell, worked out a chunk of points at a time in
/// loops the compiler vectorizes (the same correctly rounded operations, lane by lane).
#include <algorithm>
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

/// Cells turned by a grid's roll (ScanParams::cell_roll_rad): the cosine and sine of the roll,
/// and a point's coordinates in the grid's own frame, where cell_half_sides gives its half-sides.
struct CellRoll {
  float c = 1, s = 0;
  explicit CellRoll(float roll_rad) : c(std::cos(roll_rad)), s(std::sin(roll_rad)) {}
  bool turned() const { return s != 0; }
  /// (u, v) of n points into the grid's frame: along its columns' and rows' axes.
  void to_grid(const float* u, const float* v, std::uint32_t n, float* gu, float* gv) const {
    for (std::uint32_t i = 0; i < n; ++i) {
      gu[i] = c * u[i] + s * v[i];
      gv[i] = c * v[i] - s * u[i];
    }
  }
};

/// cell_half_sides (n <= kCellChunk) for cells turned by `roll`: the half-sides along the grid's
/// own axes, from the points' coordinates in its frame (the points' own where it is not turned).
inline void rolled_cell_half_sides(CellModel cells, const CellRoll& roll, const float* u, const float* v,
                                   const float* k, float half_u, float half_v, std::uint32_t n, float* hu, float* hv) {
  if (!roll.turned()) {
    cell_half_sides(cells, u, v, k, half_u, half_v, n, hu, hv);
    return;
  }
  float gu[kCellChunk], gv[kCellChunk];
  roll.to_grid(u, v, n, gu, gv);
  cell_half_sides(cells, gu, gv, k, half_u, half_v, n, hu, hv);
}

/// The pixels a cell turned by roll r holds: centre (cx, cy) and half-sides (a, b) along the
/// cell's own axes (c, s) and (-s, c), in pixels whose centres lie on the integers, |s| <= c.
/// Calls row(y, x0, x1) for each row y of pixel centres inside the cell, x0 <= x1 its first and
/// last, clamped to [0, xmax] x [0, ymax]; none where the cell holds no centre (or is NaN).
template <class Row>
inline void turned_cell_rows(const CellRoll& r, float cx, float cy, float a, float b, std::int32_t xmax,
                             std::int32_t ymax, Row&& row) {
  const float half_h = a * std::fabs(r.s) + b * r.c;
  const float y0f = std::max(std::ceil(cy - half_h), 0.0f), y1f = std::min(std::floor(cy + half_h), static_cast<float>(ymax));
  if (!(y0f <= y1f)) return;  // (NaN too; from here both lie in [0, ymax])
  const auto y1 = static_cast<std::int32_t>(y1f);
  for (auto y = static_cast<std::int32_t>(y0f); y <= y1; ++y) {
    // |dx c + dy s| <= a and |dy c - dx s| <= b, dx = x - cx, dy = y - cy
    const float dy = static_cast<float>(y) - cy;
    float lo = (-a - dy * r.s) / r.c, hi = (a - dy * r.s) / r.c;
    if (r.s != 0) {
      const float l2 = (dy * r.c - b) / r.s, h2 = (dy * r.c + b) / r.s;
      lo = std::max(lo, std::min(l2, h2));
      hi = std::min(hi, std::max(l2, h2));
    }
    const float x0 = std::max(std::ceil(cx + lo), 0.0f), x1 = std::min(std::floor(cx + hi), static_cast<float>(xmax));
    if (x0 <= x1) row(static_cast<std::uint32_t>(y), static_cast<std::uint32_t>(x0), static_cast<std::uint32_t>(x1));
  }
}

}  // namespace levelscan::detail
