// A level's image: its frame, the points or their sample cells plotted into it, and the small
// holes filled (Eqs. 6-9).
#include "levelscan/core/level_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#include "int_floor.hpp"
#include "level/internal.hpp"
#include "sample_cells.hpp"

namespace levelscan {
using namespace level_detail;  // NOLINT(google-build-using-namespace): the scanner's shared internals

namespace {

using detail::ceil_i64;
using detail::floor_i64;
using detail::cell_half_sides;
using detail::rolled_cell_half_sides;
using detail::CellRoll;
using detail::turned_cell_rows;
using detail::kCellChunk;

/// Calls f(p, checked) for every sorted position p of a window's range (LevelScanner::PointRange):
/// `checked` is std::true_type in the end buckets, whose points may lie outside the window, and
/// std::false_type in the buckets between them, whose points all lie inside it.
template <class Range, class F>
inline void for_each_window_point(const Range& r, F&& f) {
  for (std::uint32_t p = r.begin; p < r.inner_begin; ++p) f(p, std::true_type{});
  for (std::uint32_t p = r.inner_begin; p < r.inner_end; ++p) f(p, std::false_type{});
  for (std::uint32_t p = r.inner_end; p < r.end; ++p) f(p, std::true_type{});
}

/// The absolute pixel of a tick-mode coordinate: floor(su / 2^16) (an arithmetic shift, as GCC
/// and Clang do on every target; C++20 guarantees it).
inline std::int32_t pixel_of(std::int32_t su) { return su >> 16; }

static_assert(kSubPixelTicks == 1 << 16, "pixel_of shifts by 16");


/// What plotting needs of one level image, read once per level rather than per point.
struct SplatFrame {
  std::uint64_t* words;
  std::size_t stride;
  float half_u, half_v, inv_q;  // half the pan and the tilt step
  CellModel cells;
  CellRoll roll;
  std::int64_t gu, gv, wmax, hmax;
  // Whether the frame's first and last cells are floats exactly (always but for absurd
  // coordinates): pixels are then worked out in float and 32 bits, the same integers.
  bool exact;
  std::int32_t gu32, gv32;
  float gu_f, gv_f, gu_top, gv_top;  // its first and last cells
};

SplatFrame splat_frame(std::uint64_t* words, std::size_t stride, float half_u, float half_v, float inv_q,
                       CellModel cells, CellRoll roll, std::int64_t gu, std::int64_t gv, std::int64_t wmax,
                       std::int64_t hmax) {
  constexpr std::int64_t kExactInFloat = std::int64_t{1} << 24;
  auto exact = [&](std::int64_t c) { return c >= -kExactInFloat && c <= kExactInFloat; };
  const bool e = exact(gu) && exact(gu + wmax) && exact(gv) && exact(gv + hmax);
  const auto gu32 = static_cast<std::int32_t>(e ? gu : 0), gv32 = static_cast<std::int32_t>(e ? gv : 0);
  return SplatFrame{words, stride, half_u, half_v, inv_q, cells, roll, gu, gv, wmax, hmax, e, gu32, gv32,
                    static_cast<float>(gu32), static_cast<float>(gv32),
                    static_cast<float>(e ? gu + wmax : 0), static_cast<float>(e ? gv + hmax : 0)};
}

/// Fills words w0+1 .. w1-1 of a row. Out of line: the compiler turns the loop into a memset
/// call, and inlined that makes every splat save and restore a dozen registers.
[[gnu::noinline]] void fill_words(std::uint64_t* row, std::uint32_t w0, std::uint32_t w1) {
  for (std::uint32_t i = w0 + 1; i < w1; ++i) row[i] = ~std::uint64_t{0};
}

/// Sets pixels xa..xb of rows ya..yb: one mask a row when they share a word (footprints are a few
/// pixels wide), else the end masks and whole words between.
inline void set_block(const SplatFrame& s, std::uint32_t xa, std::uint32_t xb, std::uint32_t ya, std::uint32_t yb) {
  const std::uint32_t w0 = xa >> 6, w1 = xb >> 6;
  const std::uint64_t m0 = ~std::uint64_t{0} << (xa & 63u);
  const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (xb & 63u));
  std::uint64_t* row = s.words + ya * s.stride;
  if (w0 == w1) {
    for (std::uint32_t y = ya; y <= yb; ++y, row += s.stride) row[w0] |= m0 & m1;
    return;
  }
  for (std::uint32_t y = ya; y <= yb; ++y, row += s.stride) {
    row[w0] |= m0;
    if (w1 > w0 + 1) fill_words(row, w0, w1);
    row[w1] |= m1;
  }
}

/// std::clamp(floor_i64(a) - g, 0, max) for a grid whose cells g and g + max are floats exactly
/// (|both| <= 2^24, given as g_f and top_f): a clamped to [g, g + max] first (NaN to g, as the
/// clamped floor sends it to 0), which a 32-bit truncation then floors.
inline std::uint32_t grid_pixel(float a, float g_f, float top_f, std::int32_t g) {
  const float c = std::min(std::max(g_f, a), top_f);
  const auto t = static_cast<std::int32_t>(c);
  return static_cast<std::uint32_t>(t - (c < static_cast<float>(t) ? 1 : 0) - g);
}

/// own[i] = y << 16 | x, the pixel of the point (u[i], v[i]) in the frame, i < n <= kCellChunk: in
/// a loop the compiler vectorizes where the frame is exact.
inline void chunk_pixels(const SplatFrame& s, const float* u, const float* v, std::uint32_t n, std::uint32_t* own) {
  if (s.exact) {
    for (std::uint32_t i = 0; i < n; ++i) {
      own[i] = grid_pixel(v[i] * s.inv_q, s.gv_f, s.gv_top, s.gv32) << 16 |
               grid_pixel(u[i] * s.inv_q, s.gu_f, s.gu_top, s.gu32);
    }
    return;
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto x = static_cast<std::uint32_t>(std::clamp<std::int64_t>(floor_i64(u[i] * s.inv_q) - s.gu, 0, s.wmax));
    const auto y = static_cast<std::uint32_t>(std::clamp<std::int64_t>(floor_i64(v[i] * s.inv_q) - s.gv, 0, s.hmax));
    own[i] = y << 16 | x;
  }
}

/// floor() in 32 bits of |x| <= 2^30: the truncation, less one where it rounded up.
inline std::int32_t floor_i32(float x) {
  const auto t = static_cast<std::int32_t>(x);
  return t - (x < static_cast<float>(t) ? 1 : 0);
}

/// A chunk's footprints as pixel ranges clamped to the frame, and which are empty (no pixel centre
/// inside: the point's own pixel is then set alone).
struct Footprints {
  std::uint32_t xa[kCellChunk], xb[kCellChunk], ya[kCellChunk], yb[kCellChunk];
  std::uint32_t empty[kCellChunk];
};

/// The footprints of pixel-space edges e (u low, u high, v low, v high) of n <= kCellChunk points:
/// in 32 bits, a loop the compiler vectorizes, when the frame is exact and every edge within
/// 2^30 pixels (NaN is not), else with floor_i64. The same integers either way.
inline void footprint_ranges(const SplatFrame& s, const float (&e)[4][kCellChunk], std::uint32_t n, Footprints& fp) {
  // |edge| <= 2^30 compared on the bits without the sign (NaNs and infinities are larger), as
  // integers: a loop that vectorizes.
  constexpr std::int32_t kLimitBits = 0x4E800000;  // 2^30
  std::int32_t outside = 0;
  for (const float* edge : e) {
    for (std::uint32_t i = 0; i < n; ++i) {
      std::int32_t bits = 0;
      std::memcpy(&bits, edge + i, sizeof bits);
      outside |= (bits & 0x7FFFFFFF) > kLimitBits ? 1 : 0;
    }
  }
  if (s.exact && outside == 0) {
    const auto wmax = static_cast<std::int32_t>(s.wmax), hmax = static_cast<std::int32_t>(s.hmax);
    for (std::uint32_t i = 0; i < n; ++i) {
      const std::int32_t x0 = -floor_i32(-e[0][i]) - s.gu32, x1 = floor_i32(e[1][i]) - s.gu32;
      const std::int32_t y0 = -floor_i32(-e[2][i]) - s.gv32, y1 = floor_i32(e[3][i]) - s.gv32;
      fp.empty[i] = x1 < x0 || y1 < y0 ? 1u : 0u;
      fp.xa[i] = static_cast<std::uint32_t>(std::min(std::max(x0, 0), wmax));
      fp.xb[i] = static_cast<std::uint32_t>(std::min(std::max(x1, 0), wmax));
      fp.ya[i] = static_cast<std::uint32_t>(std::min(std::max(y0, 0), hmax));
      fp.yb[i] = static_cast<std::uint32_t>(std::min(std::max(y1, 0), hmax));
    }
    return;
  }
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::int64_t x0 = ceil_i64(e[0][i]) - s.gu, x1 = floor_i64(e[1][i]) - s.gu;
    const std::int64_t y0 = ceil_i64(e[2][i]) - s.gv, y1 = floor_i64(e[3][i]) - s.gv;
    fp.empty[i] = x1 < x0 || y1 < y0 ? 1u : 0u;
    fp.xa[i] = static_cast<std::uint32_t>(std::clamp<std::int64_t>(x0, 0, s.wmax));
    fp.xb[i] = static_cast<std::uint32_t>(std::clamp<std::int64_t>(x1, 0, s.wmax));
    fp.ya[i] = static_cast<std::uint32_t>(std::clamp<std::int64_t>(y0, 0, s.hmax));
    fp.yb[i] = static_cast<std::uint32_t>(std::clamp<std::int64_t>(y1, 0, s.hmax));
  }
}

// Sets the pixels whose centres lie in the sample footprints of points (u[i], v[i]), i < n <=
// kCellChunk, on planes at depth k[i] (cell_half_sides), and each point's own pixel (own[i] =
// y << 16 | x) where its footprint leaves it out. Pixel j's centre is at (j + 0.5) qD: inside
// [c - h, c + h] for j in [ceil(..), floor(..)].
// Cells turned by the grid's roll: each row of pixel centres a cell holds, and its own pixel.
void splat_turned_chunk(const SplatFrame& s, const float* u, const float* v, const float* k,
                        const std::uint32_t* own, std::uint32_t n) {
  float hus[kCellChunk], hvs[kCellChunk];
  rolled_cell_half_sides(s.cells, s.roll, u, v, k, s.half_u, s.half_v, n, hus, hvs);
  const auto wmax = static_cast<std::int32_t>(s.wmax), hmax = static_cast<std::int32_t>(s.hmax);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t ox = own[i] & 0xFFFFu, oy = own[i] >> 16;
    s.words[oy * s.stride + (ox >> 6)] |= std::uint64_t{1} << (ox & 63u);
    // (the centre relative to the frame in double: the frame's first cell can be far out)
    const auto cx = static_cast<float>(static_cast<double>(u[i] * s.inv_q) - 0.5 - static_cast<double>(s.gu));
    const auto cy = static_cast<float>(static_cast<double>(v[i] * s.inv_q) - 0.5 - static_cast<double>(s.gv));
    turned_cell_rows(s.roll, cx, cy, hus[i] * s.inv_q, hvs[i] * s.inv_q, wmax, hmax,
                     [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) { set_block(s, x0, x1, y, y); });
  }
}

inline void splat_chunk(const SplatFrame& s, const float* u, const float* v, const float* k,
                        const std::uint32_t* own, std::uint32_t n) {
  if (s.roll.turned()) {
    splat_turned_chunk(s, u, v, k, own, n);
    return;
  }
  float hus[kCellChunk], hvs[kCellChunk], e[4][kCellChunk];
  cell_half_sides(s.cells, u, v, k, s.half_u, s.half_v, n, hus, hvs);
  for (std::uint32_t i = 0; i < n; ++i) {
    const float hu = hus[i], hv = hvs[i];
    e[0][i] = (u[i] - hu) * s.inv_q - 0.5f;
    e[1][i] = (u[i] + hu) * s.inv_q - 0.5f;
    e[2][i] = (v[i] - hv) * s.inv_q - 0.5f;
    e[3][i] = (v[i] + hv) * s.inv_q - 0.5f;
  }
  Footprints fp;
  footprint_ranges(s, e, n, fp);
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t ox = own[i] & 0xFFFFu, oy = own[i] >> 16;
    const std::uint32_t xa = fp.xa[i], xb = fp.xb[i], ya = fp.ya[i], yb = fp.yb[i];
    // (mostly its footprint holds its own pixel)
    if (fp.empty[i] != 0 || ox < xa || ox > xb || oy < ya || oy > yb) {
      s.words[oy * s.stride + (ox >> 6)] |= std::uint64_t{1} << (ox & 63u);
    }
    if (fp.empty[i] == 0) set_block(s, xa, xb, ya, yb);
  }
}

}  // namespace

Status LevelScanner::level_frame(const LevelWindow& w, LevelFrame& f) const {
  const std::int32_t lo = std::max(w.lo_tick, 0), hi = std::min(w.hi_tick, max_tick_);
  const int pad = params_.close_px + params_.open_px + 1;
  if (tick_mode_) {
    // The same frame as the float path: the least pixel of the points is floor(min c / qD).
    std::int32_t pumin = std::numeric_limits<std::int32_t>::max(), pumax = std::numeric_limits<std::int32_t>::min();
    std::int32_t pvmin = pumin, pvmax = pumax;
    for (std::uint32_t b = static_cast<std::uint32_t>(lo) >> bucket_shift_;
         b <= (static_cast<std::uint32_t>(hi) >> bucket_shift_); ++b) {
      if (buckets_[b].count == 0) continue;
      const PixelBox& box = bucket_slots_[b].box;
      pumin = std::min(pumin, box.u_min);
      pumax = std::max(pumax, box.u_max);
      pvmin = std::min(pvmin, box.v_min);
      pvmax = std::max(pvmax, box.v_max);
    }
    if (pumin > pumax) {
      f.width = f.height = 0;
      return Status::kOk;
    }
    const double gu = static_cast<double>(pumin) - pad, gv = static_cast<double>(pvmin) - pad;
    return grid_frame(gu, gv, static_cast<double>(pumax) - gu + 1 + pad,
                      static_cast<double>(pvmax) - gv + 1 + pad, f);
  }
  float umin = std::numeric_limits<float>::infinity(), umax = -umin, vmin = umin, vmax = -umin;
  for (std::uint32_t b = static_cast<std::uint32_t>(lo) >> bucket_shift_;
       b <= (static_cast<std::uint32_t>(hi) >> bucket_shift_); ++b) {
    if (buckets_[b].count == 0) continue;
    umin = std::min(umin, buckets_[b].u_min);
    umax = std::max(umax, buckets_[b].u_max);
    vmin = std::min(vmin, buckets_[b].v_min);
    vmax = std::max(vmax, buckets_[b].v_max);
  }
  if (!(umin <= umax && vmin <= vmax)) {  // no points near this level at all
    f.width = f.height = 0;
    return Status::kOk;
  }
  if (projects(w)) {  // projected points lie up to dL / (dL - lvlS) times further out
    const double level_m = lo_m_ + (w.level_tick + 0.5) * tick_m_;
    const double grow = level_m / (level_m - 2.0 * static_cast<double>(params_.lvlS_m)) - 1.0;
    const auto pu = static_cast<float>(grow * static_cast<double>(std::max(std::fabs(umin), std::fabs(umax))));
    const auto pv = static_cast<float>(grow * static_cast<double>(std::max(std::fabs(vmin), std::fabs(vmax))));
    umin -= pu;
    umax += pu;
    vmin -= pv;
    vmax += pv;
  }
  if (params_.footprint_rad > 0 && projects_footprint(w)) {  // cells reach beyond their points
    const double level_m = lo_m_ + (w.level_tick + 0.5) * tick_m_;
    const auto um = static_cast<double>(std::max(std::fabs(umin), std::fabs(umax)));
    const auto vm = static_cast<double>(std::max(std::fabs(vmin), std::fabs(vmax)));
    const double k = level_m - static_cast<double>(params_.lvlS_m);
    const double rho2 = k * k + um * um;
    const double half_step = 0.5 * static_cast<double>(std::max(params_.footprint_rad, footprint_tilt_step(params_)));
    // (a pinhole's cell grows with the depth of its point: the level's, or within lvlS of it)
    const double k_far = level_m + static_cast<double>(params_.lvlS_m) + tick_m_;
    const double turned = params_.cell_roll_rad != 0 ? std::sqrt(2.0) : 1.0;  // (a turned cell's corner)
    const auto h = static_cast<float>(turned * (params_.cells == CellModel::kPinhole
                                                    ? half_step * k_far
                                                    : half_step * (rho2 + vm * vm) / std::sqrt(rho2) * (1.0 + um / k)));
    umin -= h;
    umax += h;
    vmin -= h;
    vmax += h;
  }
  // Pixels sit on a grid of qD in absolute coordinates (Iphys a multiple of qD): every level image
  // shares one grid, and a plane's edges fall at an arbitrary phase within a pixel, which is
  // what the boundary correction of the area assumes.
  const float inv_q = 1.0f / params_.qD_m;  // the same float expression as the pixel mapping
  const double gu = static_cast<double>(std::floor(umin * inv_q)) - pad;
  const double gv = static_cast<double>(std::floor(vmin * inv_q)) - pad;
  const double wd = static_cast<double>(std::floor(umax * inv_q)) - gu + 1 + pad;
  const double hd = static_cast<double>(std::floor(vmax * inv_q)) - gv + 1 + pad;
  return grid_frame(gu, gv, wd, hd, f);
}

// A frame of wd x hd pixels whose first pixel is grid cell (gu, gv), if the workspace holds it.
Status LevelScanner::grid_frame(double gu, double gv, double wd, double hd, LevelFrame& f) const {
  const auto qd = static_cast<double>(params_.qD_m);
  // A level further out than 2^31 pixels (finite but absurd coordinates, e.g. 1e30 m) cannot be
  // imaged, like one too large: a float there is coarser than 128 pixels, and the float origin
  // u0 may lie that far from its points. Within the bound every in-plane sub-pixel tick of
  // accumulate() stays below 2^31 + 2^24, so its square fits 64 bits.
  constexpr double kMaxGridCells = 2147483648.0;  // 2^31
  if (!(std::fabs(gu) <= kMaxGridCells && std::fabs(gv) <= kMaxGridCells &&
        wd <= caps_.max_image_side && hd <= caps_.max_image_side &&
        static_cast<double>(BitImage::words_for(static_cast<std::uint32_t>(std::min(wd, 1e6)), 1)) * hd <=
            static_cast<double>(image_.size()))) {
    return Status::kResourceExhausted;
  }
  f.grid_u = static_cast<std::int64_t>(gu);
  f.grid_v = static_cast<std::int64_t>(gv);
  f.u0 = static_cast<float>(gu * qd);
  f.v0 = static_cast<float>(gv * qd);
  f.width = static_cast<std::uint32_t>(wd);
  f.height = static_cast<std::uint32_t>(hd);
  return Status::kOk;
}

Status LevelScanner::build_level_image(const LevelWindow& w, const LevelFrame& f,
                                       std::uint32_t& npts) {
  const BitImage img(image_.data(), f.width, f.height);
  img.clear();
  npts = tick_mode_ ? plot_tick_points(w, f, img) : plot_points(w, f, img);
  const BitImage tmp(image_scratch_.data(), f.width, f.height);
  close_open_image(img, tmp, params_.close_px, params_.open_px);
  if (params_.fill_holes_max_m2 > 0) return fill_small_holes(img, tmp);
  return Status::kOk;
}

namespace {

/// Bits 0..63 of a bit image word from 64 bytes of a byte image (bit i set where byte i has its
/// top bit set): four pmovmskb on x86-64.
inline std::uint64_t pack_byte_pixels(const unsigned char* bytes) {
#if defined(__SSE2__)
  typedef char Bytes16 __attribute__((vector_size(16)));
  std::uint64_t word = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    Bytes16 v;
    std::memcpy(&v, bytes + 16 * k, sizeof v);
    word |= std::uint64_t{static_cast<std::uint16_t>(__builtin_ia32_pmovmskb128(v))} << (16 * k);
  }
  return word;
#else
  std::uint64_t word = 0;
  for (unsigned i = 0; i < 64; ++i) word |= static_cast<std::uint64_t>(bytes[i] >> 7u) << i;
  return word;
#endif
}

}  // namespace

// Tick mode: every point of the window's buckets lies inside the frame (it was made from their
// boxes), so the pixel needs no clamp; points of the end buckets outside the window set no bit.
// Branch-free: which end-bucket points are in the window follows input order, not a pattern.
std::uint32_t LevelScanner::plot_tick_points(const LevelWindow& w, const LevelFrame& f,
                                             const BitImage& img) {
  const auto gu = static_cast<std::int32_t>(f.grid_u), gv = static_cast<std::int32_t>(f.grid_v);
  std::uint64_t* const words = img.row(0);
  const std::size_t stride = img.stride();
  const SortedPoint* const pts = pts_.data();
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  std::uint32_t count = 0;
  // Dense windows plot a byte a pixel into the scratch words (free until the label image), rows
  // padded to whole image words, then pack the bytes into the image: a plain store a point instead
  // of a read-modify-write of its word, for one clear and one pack per pixel.
  const std::size_t byte_stride = stride * 64, bytes = byte_stride * f.height;
  const bool dense = bytes <= scratch_.size() * sizeof(std::uint32_t) && range.end - range.begin >= bytes / 16;
  if (dense) {
    auto* const pixels = reinterpret_cast<unsigned char*>(scratch_.data());
    std::memset(pixels, 0, bytes);
    // Byte (x, y) of absolute pixel (pu, pv) is pixels[pv * byte_stride + pu - corner].
    const auto row_bytes = static_cast<std::ptrdiff_t>(byte_stride);
    const std::ptrdiff_t corner = gv * row_bytes + gu;
    for_each_window_point(range, [&](std::uint32_t p, auto checked) {
      const SortedPoint q = pts[p];
      unsigned char& px = pixels[pixel_of(q.sv) * row_bytes + pixel_of(q.su) - corner];
      if (decltype(checked)::value) {
        const std::uint32_t in = range.contains(q.tick) ? 1u : 0u;
        px = static_cast<unsigned char>(px | (0u - in));
        count += in;
      } else {
        px = 0xFF;
        ++count;
      }
    });
    for (std::size_t i = 0, n = stride * f.height; i < n; ++i) words[i] = pack_byte_pixels(pixels + 64 * i);
    return count;
  }
  for_each_window_point(range, [&](std::uint32_t p, auto checked) {
    const SortedPoint q = pts[p];
    const std::uint32_t in = !decltype(checked)::value || range.contains(q.tick) ? 1u : 0u;
    const auto x = static_cast<std::uint32_t>(pixel_of(q.su) - gu);
    const auto y = static_cast<std::uint32_t>(pixel_of(q.sv) - gv);
    words[y * stride + (x >> 6)] |= std::uint64_t{in} << (x & 63u);
    count += in;
  });
  return count;
}

// Float mode: pixel = absolute grid cell floor(c / qD) minus the image's first cell, so that a
// point's pixel never depends on where the image starts; each point's pixel goes to scratch_.
std::uint32_t LevelScanner::plot_points(const LevelWindow& w, const LevelFrame& f,
                                        const BitImage& img) {
  const float inv_q = 1.0f / params_.qD_m;
  const std::int64_t gu = f.grid_u, gv = f.grid_v;
  const std::int64_t wmax = f.width - 1, hmax = f.height - 1;
  const bool project = projects(w);
  const bool footprint = params_.footprint_rad > 0 && projects_footprint(w);
  const double level_m = lo_m_ + (w.level_tick + 0.5) * tick_m_;
  const double lo_m = lo_m_, tick_m = tick_m_;
  std::uint64_t* const words = img.row(0);
  const std::size_t stride = img.stride();
  std::uint32_t* const pixel = scratch_.data();
  const SortedPoint* const pts = pts_.data();
  const SplatFrame sf = splat_frame(words, stride, 0.5f * params_.footprint_rad, 0.5f * footprint_tilt_step(params_),
                                    inv_q, params_.cells, CellRoll(params_.cell_roll_rad), gu, gv, wmax, hmax);
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  // Each tick's projection factor, worked out once a window (the same expression, so the same
  // floats) when it has more than half as many points as ticks: a table load instead of a double
  // division a point. Kept as bytes of the scratch image words, idle until the morphology.
  auto* const factors = reinterpret_cast<unsigned char*>(image_scratch_.data());  // memcpy only
  const bool tabled = project && range.end - range.begin > range.span / 2u &&
                      range.span < image_scratch_.size() * (sizeof(std::uint64_t) / sizeof(float));
  if (tabled) {
    for (std::uint32_t t = 0; t <= range.span; ++t) {
      const std::int32_t tick = range.lo + static_cast<std::int32_t>(t);
      const auto k = static_cast<float>(level_m / (lo_m + (tick + 0.5) * tick_m));
      std::memcpy(factors + t * sizeof(float), &k, sizeof(float));
    }
  }
  std::uint32_t count = 0;
  // Dense windows without footprints plot a byte a pixel (as plot_tick_points does) after the
  // factors, rows padded to whole image words, then pack the bytes into the image: a plain store a
  // point instead of a read-modify-write of a word that the point before mostly wrote too.
  const std::size_t factor_bytes = tabled ? (std::size_t{range.span} + 1u) * sizeof(float) : 0u;
  const std::size_t pixel_offset = (factor_bytes + 63u) / 64u * 64u;
  const std::size_t byte_stride = stride * 64u, bytes = byte_stride * f.height;
  const bool dense = !footprint && pixel_offset + bytes <= image_scratch_.size() * sizeof(std::uint64_t) &&
                     range.end - range.begin >= bytes / 16u;
  unsigned char* const pixel_bytes = factors + pixel_offset;
  // The points go by chunks: their pixels in a vector loop, then a byte or a bit each, or their
  // cells. (One loop, the modes tested a point: copies of it for each would leave the unit too
  // large for GCC to inline the sweep's scatter lambdas.)
  if (dense) std::memset(pixel_bytes, 0, bytes);
  float cu[kCellChunk], cv[kCellChunk], ck[kCellChunk];
  std::uint32_t cp[kCellChunk], own[kCellChunk];
  std::uint32_t n = 0;
  auto plot_chunk = [&] {
    chunk_pixels(sf, cu, cv, n, own);
    for (std::uint32_t i = 0; i < n; ++i) pixel[cp[i]] = own[i];
    count += n;
    if (footprint) {
      splat_chunk(sf, cu, cv, ck, own, n);
    } else {
      for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t x = own[i] & 0xFFFFu, y = own[i] >> 16;
        if (dense) {
          pixel_bytes[y * byte_stride + x] = 0xFF;
        } else {
          words[y * stride + (x >> 6)] |= std::uint64_t{1} << (x & 63u);
        }
      }
    }
    n = 0;
  };
  for (std::uint32_t p = range.begin; p < range.end; ++p) {
    const SortedPoint q = pts[p];
    if (!range.contains(q.tick)) continue;
    float pu = q.u, pv = q.v;
    if (project) {
      float k = 0;
      if (tabled) {
        std::memcpy(&k, factors + static_cast<std::uint32_t>(q.tick - range.lo) * sizeof(float), sizeof(float));
      } else {
        k = static_cast<float>(level_m / (lo_m + (q.tick + 0.5) * tick_m));
      }
      pu *= k;
      pv *= k;
    }
    cp[n] = p;
    cu[n] = pu;
    cv[n] = pv;
    if (footprint) ck[n] = static_cast<float>(project ? level_m : lo_m + (q.tick + 0.5) * tick_m);
    if (++n == kCellChunk) plot_chunk();
  }
  plot_chunk();
  if (dense) {
    for (std::size_t i = 0, m = stride * f.height; i < m; ++i) words[i] = pack_byte_pixels(pixel_bytes + 64 * i);
  }
  return count;
}

Status LevelScanner::fill_small_holes(const BitImage& img, const BitImage& inverted) {
  const auto qd = static_cast<double>(params_.qD_m);
  return fill_enclosed_holes(img, inverted, static_cast<double>(params_.fill_holes_max_m2) / (qd * qd),
                             Span<Run>(runs_), Span<std::uint32_t>(parent_),
                             Span<std::uint32_t>(row_first_run_), Span<ComponentShape>(shapes_));
}

// Byte (x, y) of the frame, in the scratch words, holds the candidate number of its component
// (image_labels_[number] is the component), kNoImageLabel when it is not a candidate. False when
// there are more candidates than a byte numbers.
bool LevelScanner::paint_label_image(const LevelFrame& f) {
  Accum* const accums = accums_.data();
  std::uint32_t candidates = 0;
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    if (accums[c].plane == -2) continue;
    if (candidates == kMaxImageLabels) return false;
    accums[c].image_label = static_cast<std::uint8_t>(candidates);
    image_labels_[candidates++] = c;
  }
  // Bytes of the scratch words: unsigned char may alias them.
  auto* const image = reinterpret_cast<unsigned char*>(scratch_.data());
  const std::size_t width = f.width;
  std::memset(image, kNoImageLabel, width * f.height);
  for (std::uint32_t r = 0; r < labelling_.runs; ++r) {
    const Run& run = runs_[r];
    if (accums[run.label].plane == -2) continue;
    std::memset(image + run.row * width + run.begin, accums[run.label].image_label, run.end - run.begin);
  }
  return true;
}

}  // namespace levelscan
