#pragma once
// The forward view's internals shared by its stages (core/src/forward/*.cpp): constants that more
// than one stage reads, the pixel grid a ray meets, the sample cells' splat, and the point walks.
// Private to core/; the stages' own constants and helpers stay in their files.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>

#include "levelscan/core/forward_view.hpp"
#include "sample_cells.hpp"

namespace levelscan {
namespace forward_detail {

inline constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();

inline constexpr float kCoarseQd_m = 0.04f;

inline constexpr float kMaxQd_m = 0.05f;  // the finest pixels: sampling.cpp's kMinQd_m

/// A run of wall pixels this thin at the bottom of a column is a strip of the floor, not wall.
inline constexpr float kFloorStripMax_m = 0.15f;

/// Occlusion is judged in blocks of at least this many pixels a side.
inline constexpr std::uint32_t kMinOcclusionBlock_px = 4;

/// Of a leaf a box hides at its side at least this share of min_width_m shows (a strip of wall
/// between a shadow and a corner does not make a door).
inline constexpr float kMinSideHiddenLeafShare = 0.5f;

/// The largest plane seen through a nearer one (its doorway, its windows) gives way to that one as
/// the wall when the nearer plane has at least this share of its area (or, through windows, all
/// of its area scaled to the nearer plane's depth: see analyse_view).
inline constexpr float kMinWallShareSeenThrough = 0.5f;

/// ... and its pixels lie at least this far beyond the farther plane's box, along the rays, to its
/// left, right and above (a window can stand 10-15 cm below the ceiling).
inline constexpr float kSeenThroughMargin_m = 0.05f;

/// The wall is in front of the scanner, at least this far: a plane behind it (a 360-degree
/// scan's back wall) is no wall, nor one nearer (the platform's own body; and projected along
/// the rays, a level window's strips of the floor and ceiling right below and above the
/// scanner spread into a large, false plane).
inline constexpr float kMinWallLevel_m = 0.5f;

inline bool in_front(const PlaneStats& p) { return p.level_m >= kMinWallLevel_m; }

/// A level image's pixel grid: pixel (i, j) covers origin + [i, i + 1) x [j, j + 1) qD (Eq. 9).
/// Its size as floats, which ray_pixel compares with (converted once, not per point).
struct PixelGrid {
  float u0 = 0, v0 = 0, inv_q = 0;
  float width = 0, height = 0;
};

// The wall among a scan's planes (nullptr for none): the largest in front, unless it is seen
// through a nearer plane. A wall that occluders shadow can show less than the room behind it
// through its doorway, and a plane far behind its windows spreads over more than the windows'
// area: the largest plane is then one seen through a nearer plane, whose box, along the rays,
// holds it with that plane's pixels to its left, right and above. The nearer plane is the wall.
inline const PlaneStats* choose_wall(Span<const PlaneStats> planes, float lvls_m) {
  const float margin_m = kSeenThroughMargin_m;
  const PlaneStats* wall = nullptr;
  // planes() is {planes_.data(), count}: never null with a nonzero count (the analyzer cannot
  // see that the workspace vectors are sized in the constructor).
  for (const PlaneStats& p : planes) {  // NOLINT(clang-analyzer-core.NullDereference)
    if (in_front(p) && (wall == nullptr || p.area_m2 > wall->area_m2)) wall = &p;
  }
  if (wall == nullptr) return nullptr;
  const PlaneStats* around = nullptr;
  for (const PlaneStats& q : planes) {
    if (!in_front(q) || q.mean_m.x() > wall->mean_m.x() - 2.0f * lvls_m) continue;
    // Large enough: half the farther plane's area, or as the scanner sees them (the farther one
    // scaled to the nearer's depth) at least all of it (seen through windows, a plane far behind
    // spreads over more square metres than they have; a box's face in front of the wall covers
    // less of the view than the wall).
    const float k = q.mean_m.x() / wall->mean_m.x();
    if (q.area_m2 < kMinWallShareSeenThrough * wall->area_m2 && q.area_m2 < k * k * wall->area_m2) continue;
    const bool holds = k * wall->bbox_min_m.y() >= q.bbox_min_m.y() + margin_m &&
                       k * wall->bbox_max_m.y() <= q.bbox_max_m.y() - margin_m &&
                       k * wall->bbox_max_m.z() <= q.bbox_max_m.z() - margin_m;
    if (holds && (around == nullptr || q.area_m2 > around->area_m2)) around = &q;
  }
  return around != nullptr ? around : wall;
}

inline PixelGrid grid_of(const PlaneStats& plane, float qd_m, const BitImage& img) {
  return PixelGrid{plane.origin_m.x(), plane.origin_m.y(), 1.0f / qd_m, static_cast<float>(img.width()),
                   static_cast<float>(img.height())};
}

struct Pixel {
  std::uint32_t x = 0, y = 0;
};

/// The pixel of `grid`, laid on the plane x = depth_m, that the ray from the scanner (at the
/// origin) through (x, y, z) meets, in px; false when the ray misses the grid or x is not
/// positive. Also gives where the ray meets that plane, (u_m, v_m) = (y, z) depth_m / x, when it
/// does. (A test with an out-parameter: the hot loops' std::optional went through the stack.)
inline bool ray_pixel(float x, float y, float z, const PixelGrid& grid, float depth_m, float& u_m, float& v_m,
                      Pixel& px) {
  if (!(x > 0)) return false;
  const float k = depth_m / x;
  u_m = y * k;
  v_m = z * k;
  const float u = (u_m - grid.u0) * grid.inv_q;
  const float v = (v_m - grid.v0) * grid.inv_q;
  // Pixel floor(u): floor(u) >= 0 iff u >= 0, and floor(u) < n iff u < n for an integer n, so
  // u itself is compared (as floats: NaN and huge values miss instead of overflowing a cast) and
  // then truncated, which is the floor there (no libm floor call on baseline x86-64).
  if (!(u >= 0 && v >= 0 && u < grid.width && v < grid.height)) return false;
  px = Pixel{static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v)};
  return true;
}

/// ray_pixel as an optional, for loops that need no (u_m, v_m).
inline std::optional<Pixel> pixel_along_ray(float x, float y, float z, const PixelGrid& grid, float depth_m) {
  float u_m = 0, v_m = 0;
  Pixel px;
  if (!ray_pixel(x, y, z, grid, depth_m, u_m, v_m, px)) return std::nullopt;
  return px;
}

using detail::cell_half_sides;
using detail::rolled_cell_half_sides;
using detail::turned_cell_rows;
using detail::kCellChunk;

/// Sample cell edges in pixels are clamped to +-2^24 first: beyond that floats are integers, so
/// the clamp commutes with floor and ceil (and keeps a cell that holds no pixel centre empty), and
/// then int32 arithmetic gives the int64 floor's spans in loops that vectorize (the scalar int64
/// floor and ceil, detail::floor_i64 / ceil_i64, took most of the splat's time). NaN goes to
/// -2^24, as floor_i64 sends it to its low end. (Two loops: the clamp and the floor in one did
/// not vectorize.)
inline constexpr float kEdgeBound = 16777216.0f;  // 2^24

inline float bounded_edge(float x) { return std::min(std::max(-kEdgeBound, x), kEdgeBound); }

/// floor(c) for |c| <= 2^24.
inline std::int32_t floor_i32(float c) {
  const auto t = static_cast<std::int32_t>(c);
  return t - static_cast<std::int32_t>(c < static_cast<float>(t));
}

/// The pixel spans of n <= kCellChunk sample cells from their bounded edges in pixels (pixel j's
/// centre at j + 0.5): e[0] = -(x low), e[1] = x high, e[2] = -(y low), e[3] = y high, negated
/// where ceil is taken (ceil(x) = -floor(-x), NaN included). Gives columns span[0]..span[1] and
/// rows span[2]..span[3] whose centres a cell holds, clamped to the image (0..wmax, 0..hmax);
/// rows 1..0 for a cell that holds none. For finite edges, low <= high (as the cells' are), the
/// very spans of the int64 floor and ceil and an int64 clamp.
inline void cell_spans(const float (*e)[kCellChunk], std::uint32_t n, std::int32_t wmax, std::int32_t hmax,
                std::uint32_t (*span)[kCellChunk]) {
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::int32_t x0 = -floor_i32(e[0][i]), x1 = floor_i32(e[1][i]);
    const std::int32_t y0 = -floor_i32(e[2][i]), y1 = floor_i32(e[3][i]);
    const std::int32_t empty = -static_cast<std::int32_t>((x1 < x0) | (y1 < y0));  // all ones
    span[0][i] = static_cast<std::uint32_t>(std::min(std::max(x0, 0), wmax));
    span[1][i] = static_cast<std::uint32_t>(std::min(std::max(x1, 0), wmax));
    span[2][i] = static_cast<std::uint32_t>((std::min(std::max(y0, 0), hmax) & ~empty) | (empty & 1));
    span[3][i] = static_cast<std::uint32_t>(std::min(std::max(y1, 0), hmax) & ~empty);
  }
}

/// Sets columns x0..x1 of rows y0..y1 (y0 > y1: none): the column masks once for all rows.
inline void set_block(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y0, std::uint32_t y1) {
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  if (w0 != w1) {  // (a cell across a word boundary: rare)
    for (std::uint32_t y = y0; y <= y1; ++y) img.set_span(x0, x1, y);
    return;
  }
  const std::uint64_t m = (~std::uint64_t{0} << (x0 & 63u)) & (~std::uint64_t{0} >> (63u - (x1 & 63u)));
  for (std::uint32_t y = y0; y <= y1; ++y) img.row(y)[w0] |= m;
}

/// Splats the sample cells of points (u, v) on the plane x = depth into an image, as the scanner
/// does (sample_cells.hpp), a chunk of points at a time; flush() splats what is left.
class CellSplat {
 public:
  CellSplat(const BitImage& img, const PixelGrid& grid, float depth, float half_u, float half_v, CellModel cells,
            float roll_rad)
      : img_(img), grid_(grid), half_u_(half_u), half_v_(half_v), cells_(cells), roll_(roll_rad),
        wmax_(static_cast<std::int32_t>(img.width() - 1u)), hmax_(static_cast<std::int32_t>(img.height() - 1u)) {
    std::fill(k_, k_ + kCellChunk, depth);
  }
  void add(float u, float v) {
    u_[n_] = u;
    v_[n_] = v;
    if (++n_ == kCellChunk) flush();
  }
  void flush() {
    float hus[kCellChunk], hvs[kCellChunk], e[4][kCellChunk];
    if (roll_.turned()) {
      rolled_cell_half_sides(cells_, roll_, u_, v_, k_, half_u_, half_v_, n_, hus, hvs);
      for (std::uint32_t i = 0; i < n_; ++i) {
        turned_cell_rows(roll_, (u_[i] - grid_.u0) * grid_.inv_q - 0.5f, (v_[i] - grid_.v0) * grid_.inv_q - 0.5f,
                         hus[i] * grid_.inv_q, hvs[i] * grid_.inv_q, wmax_, hmax_,
                         [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) { img_.set_span(x0, x1, y); });
      }
      n_ = 0;
      return;
    }
    std::uint32_t span[4][kCellChunk];
    cell_half_sides(cells_, u_, v_, k_, half_u_, half_v_, n_, hus, hvs);
    for (std::uint32_t i = 0; i < n_; ++i) {
      const float hu = hus[i], hv = hvs[i];
      e[0][i] = bounded_edge(-((u_[i] - hu - grid_.u0) * grid_.inv_q - 0.5f));
      e[1][i] = bounded_edge((u_[i] + hu - grid_.u0) * grid_.inv_q - 0.5f);
      e[2][i] = bounded_edge(-((v_[i] - hv - grid_.v0) * grid_.inv_q - 0.5f));
      e[3][i] = bounded_edge((v_[i] + hv - grid_.v0) * grid_.inv_q - 0.5f);
    }
    cell_spans(e, n_, wmax_, hmax_, span);
    for (std::uint32_t i = 0; i < n_; ++i) set_block(img_, span[0][i], span[1][i], span[2][i], span[3][i]);
    n_ = 0;
  }

 private:
  const BitImage& img_;
  const PixelGrid& grid_;
  float half_u_, half_v_;
  CellModel cells_;
  detail::CellRoll roll_;
  std::int32_t wmax_, hmax_;
  float u_[kCellChunk] = {}, v_[kCellChunk] = {}, k_[kCellChunk] = {};
  std::uint32_t n_ = 0;
};

/// for_points_near_plane's loop, for turned points or for the cloud's own (each loop with only
/// its own arithmetic: in one loop the rotation's nine floats pushed the rest to the stack).
/// kNear: the points within `slab` of the plane; otherwise those beyond it (NaN neither way).
template <bool kTurned, bool kNear, class Pts, class F>
void walk_near_plane(const Pts& pts, std::size_t first, const Eigen::Vector3d& coef, double slab,
                     const PixelGrid& grid_in, float depth_m, F& f) {
  const PixelGrid grid = grid_in;  // a copy f's stores cannot alias: kept in registers
  const double c0 = coef.x(), c1 = coef.y(), c2 = coef.z();
  const CloudView& c = pts.cloud;
  // Points::turn's rows, in its order: r(row, 0) x + (r(row, 1) y + r(row, 2) z).
  const Eigen::Matrix3f& m = pts.r;
  const float r00 = m(0, 0), r01 = m(0, 1), r02 = m(0, 2);
  const float r10 = m(1, 0), r11 = m(1, 1), r12 = m(1, 2);
  const float r20 = m(2, 0), r21 = m(2, 1), r22 = m(2, 2);
  for (std::size_t i = first, n = pts.size(); i < n; ++i) {
    float x = c.x(i), y = c.y(i), z = c.z(i);
    if constexpr (kTurned) {
      const float sx = x, sy = y, sz = z;
      x = r00 * sx + (r01 * sy + r02 * sz);
      y = r10 * sx + (r11 * sy + r12 * sz);
      z = r20 * sx + (r21 * sy + r22 * sz);
    }
    const double r = static_cast<double>(x) - (c0 + c1 * static_cast<double>(y) + c2 * static_cast<double>(z));
    if (kNear ? !(std::fabs(r) <= slab) : !(std::fabs(r) > slab)) continue;
    float u = 0, v = 0;
    Pixel px;
    if (!ray_pixel(x, y, z, grid, depth_m, u, v, px)) continue;
    f(i, px, r, u, v);
  }
}

/// Walks the points i >= first of `pts` (in input order) that lie within `slab` of the plane
/// x = coef . (1, y, z) and whose rays meet `grid` laid on x = depth_m: calls f(i, pixel, r, u,
/// v), r = x - coef . (1, y, z) in double, (u, v) where the ray meets x = depth_m. The loops of redraw_wall_mask and
/// split_leaf_by_depth, one definition so that both keep the very same arithmetic.
/// (fit_wall_plane's for_near keeps its own: it projects only when given an image.)
template <class Pts, class F>
void for_points_near_plane(const Pts& pts, std::size_t first, const Eigen::Vector3d& coef, double slab,
                           const PixelGrid& grid, float depth_m, F&& f) {
  if (pts.turned) {
    walk_near_plane<true, true>(pts, first, coef, slab, grid, depth_m, f);
  } else {
    walk_near_plane<false, true>(pts, first, coef, slab, grid, depth_m, f);
  }
}

/// for_points_near_plane for the points further than `slab` from the plane (the rays that
/// missed it, where they cross x = depth_m inside `grid`).
template <class Pts, class F>
void for_points_off_plane(const Pts& pts, const Eigen::Vector3d& coef, double slab, const PixelGrid& grid,
                          float depth_m, F&& f) {
  if (pts.turned) {
    walk_near_plane<true, false>(pts, 0, coef, slab, grid, depth_m, f);
  } else {
    walk_near_plane<false, false>(pts, 0, coef, slab, grid, depth_m, f);
  }
}

/// for_points_in_depth's loop, for turned points or for the cloud's own (as walk_near_plane).
template <bool kTurned, class Pts, class F>
void walk_depth(const Pts& pts, float lo_m, float hi_m, F& f) {
  const CloudView c = pts.cloud;  // a copy f's stores cannot alias
  const Eigen::Matrix3f& m = pts.r;  // Points::turn's rows, in its order
  const float r00 = m(0, 0), r01 = m(0, 1), r02 = m(0, 2);
  const float r10 = m(1, 0), r11 = m(1, 1), r12 = m(1, 2);
  const float r20 = m(2, 0), r21 = m(2, 1), r22 = m(2, 2);
  for (std::size_t i = 0, n = pts.size(); i < n; ++i) {
    const float sx = c.x(i);
    float x = sx;
    if constexpr (kTurned) x = r00 * sx + (r01 * c.y(i) + r02 * c.z(i));
    if (!(x >= lo_m && x <= hi_m)) continue;
    float y = c.y(i), z = c.z(i);
    if constexpr (kTurned) {
      const float sy = y, sz = z;
      y = r10 * sx + (r11 * sy + r12 * sz);
      z = r20 * sx + (r21 * sy + r22 * sz);
    }
    f(i, x, y, z);
  }
}

/// Calls f(i, x, y, z) for the points i of `pts` (in input order) with lo_m <= x <= hi_m: the
/// coordinates Points gives, y and z worked out only for those points; one loop for turned
/// points and one for the cloud's own (Points checked `turned` per coordinate).
template <class Pts, class F>
void for_points_in_depth(const Pts& pts, float lo_m, float hi_m, F&& f) {
  if (pts.turned) {
    walk_depth<true>(pts, lo_m, hi_m, f);
  } else {
    walk_depth<false>(pts, lo_m, hi_m, f);
  }
}

/// Clears pixels x0..x1 (inclusive) of row y: BitImage::set_span's counterpart.
inline void reset_span(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y) {
  std::uint64_t* r = img.row(y);
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  const std::uint64_t m0 = ~std::uint64_t{0} << (x0 & 63u);
  const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (x1 & 63u));
  if (w0 == w1) {
    r[w0] &= ~(m0 & m1);
    return;
  }
  r[w0] &= ~m0;
  for (std::uint32_t i = w0 + 1; i < w1; ++i) r[i] = 0;
  r[w1] &= ~m1;
}

/// Whether any of pixels x0..x1 (inclusive) of row y is set.
inline bool span_any(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y) {
  const std::uint64_t* r = img.row(y);
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  const std::uint64_t m0 = ~std::uint64_t{0} << (x0 & 63u);
  const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (x1 & 63u));
  if (w0 == w1) return (r[w0] & m0 & m1) != 0;
  if ((r[w0] & m0) != 0 || (r[w1] & m1) != 0) return true;
  for (std::uint32_t i = w0 + 1; i < w1; ++i) {
    if (r[i] != 0) return true;
  }
  return false;
}

/// A point of a staged copy (grid_aspect's sample, fit_wall_plane's points): three floats.
struct StagedPoint {
  float x, y, z;
};

/// Point k of a staged copy, float by float (a whole-struct copy went through the stack, and the
/// loads waited on it).
inline void read_staged(const unsigned char* staged, std::size_t k, float& x, float& y, float& z) {
  const unsigned char* const q = staged + k * sizeof(StagedPoint);
  std::memcpy(&x, q + offsetof(StagedPoint, x), sizeof(float));
  std::memcpy(&y, q + offsetof(StagedPoint, y), sizeof(float));
  std::memcpy(&z, q + offsetof(StagedPoint, z), sizeof(float));
}

/// The first of the largest parts (0 when there is none).
inline std::uint32_t largest_part(Span<const ComponentShape> shapes) {
  std::uint32_t largest = 0;
  for (std::uint32_t c = 1; c < static_cast<std::uint32_t>(shapes.size()); ++c) {
    if (shapes[c].pixels > shapes[largest].pixels) largest = c;
  }
  return largest;
}

}  // namespace forward_detail
}  // namespace levelscan
