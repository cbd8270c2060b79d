#include "levelscan/core/level_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <type_traits>

#include "int_floor.hpp"
#include "sample_cells.hpp"

namespace levelscan {

namespace {

__extension__ typedef __int128 Int128;  // exact sums of squares; GCC and Clang on every target
__extension__ typedef unsigned __int128 UInt128;

constexpr std::uint32_t kInvalid = std::numeric_limits<std::uint32_t>::max();
/// A Run row no image has (sides < 2^15), whatever the width of Run's fields.
constexpr auto kNoRow = static_cast<decltype(Run::row)>(~0u);
constexpr std::int32_t kModeBinTicks = kTicksPerLevelStep / kModeBinsPerLevelStep;
constexpr std::uint32_t kAxisModeBins = 2 * kModeBinsPerLevelStep + 2;
// A level window spans at most 2 kTicksPerLevelStep ticks (ceil(dL - step) .. floor(dL + step)).
static_assert(2 * kTicksPerLevelStep / kModeBinTicks < kAxisModeBins, "a window's k bins fit");
constexpr std::uint32_t kBaseBucketShift = 9;  // 512 ticks = lvlS / 8 per bucket
static_assert((1 << kBaseBucketShift) == kModeBinTicks, "a bucket is one mode bin");
/// Bucket capacity: 128 KB of buckets whatever the level capacity.
constexpr std::size_t kMaxBuckets = 4096;

/// True when all three are finite: x - x is 0 for every finite x and NaN for NaN and +-Inf, so
/// one compare replaces three classifications.
inline bool all_finite(float a, float b, float c) { return (a - a) + (b - b) + (c - c) == 0.0f; }

using detail::ceil_i64;
using detail::floor_i64;
using detail::cell_half_sides;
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

/// Four 32-bit lanes (the GCC/Clang vector extension: SSE2 on x86-64, NEON on arm64). Tick mode
/// keeps the per-component minima and maxima of (k, u, v) in them: in general registers, six
/// running extremes spill in the hot loop.
typedef std::int32_t Lanes4 __attribute__((vector_size(16)));
typedef std::uint32_t ULanes4 __attribute__((vector_size(16)));
typedef float Floats4 __attribute__((vector_size(16)));
inline Lanes4 lanes_min(Lanes4 a, Lanes4 b) {
  const Lanes4 lt = a < b;  // all ones where a < b
  return (a & lt) | (b & ~lt);
}
inline Lanes4 lanes_max(Lanes4 a, Lanes4 b) {
  const Lanes4 gt = a > b;
  return (a & gt) | (b & ~gt);
}

/// The absolute pixel of a tick-mode coordinate: floor(su / 2^16) (an arithmetic shift, as GCC
/// and Clang do on every target; C++20 guarantees it).
inline std::int32_t pixel_of(std::int32_t su) { return su >> 16; }
static_assert(kSubPixelTicks == 1 << 16, "pixel_of shifts by 16");

void other_axes(Axis k, Axis& u, Axis& v) {
  if (k == Axis::kX) {
    u = Axis::kY;
    v = Axis::kZ;
  } else if (k == Axis::kY) {
    u = Axis::kX;
    v = Axis::kZ;
  } else {
    u = Axis::kX;
    v = Axis::kY;
  }
}

/// The scanned coordinates of input point i straight from the view's channels: k the scan axis,
/// u and v the image axes.
struct PlainPoints {
  static constexpr bool kComputed = false;  // reading k again is as cheap as caching it
  const float *kc, *uc, *vc;
  std::size_t st;
  /// The view's x channel when it is one interleaved x y z array (the fast passes load a point's
  /// coordinates as one vector), else null; k, u and v are then lanes ki, ui and vi of a point.
  const float* xyz;
  int ki, ui, vi;
  float k(std::size_t i) const { return kc[i * st]; }
  void uv(std::size_t i, float& u, float& v) const {
    u = uc[i * st];
    v = vc[i * st];
  }
  void kuv(std::size_t i, float& k, float& u, float& v) const {
    k = kc[i * st];
    uv(i, u, v);
  }
};

/// The same of the rotated point R p, computed in every pass instead of stored: each coordinate
/// is one row of R dotted with p, in float, in the order the header documents.
struct RotatedPoints {
  /// Pass 1 leaves each k (NaN for an invalid point) in scratch_ for the count pass, which then
  /// computes no rotation.
  static constexpr bool kComputed = true;
  const float *xc, *yc, *zc;
  std::size_t st;
  float rk[3], ru[3], rv[3];  // the rows of R that give k, u and v
  static float dot(const float* r, float x, float y, float z) { return r[0] * x + r[1] * y + r[2] * z; }
  float k(std::size_t i) const { return dot(rk, xc[i * st], yc[i * st], zc[i * st]); }
  void uv(std::size_t i, float& u, float& v) const {
    const float x = xc[i * st], y = yc[i * st], z = zc[i * st];
    u = dot(ru, x, y, z);
    v = dot(rv, x, y, z);
  }
  void kuv(std::size_t i, float& k, float& u, float& v) const {
    const float x = xc[i * st], y = yc[i * st], z = zc[i * st];
    k = dot(rk, x, y, z);
    u = dot(ru, x, y, z);
    v = dot(rv, x, y, z);
  }
  /// True when the channels are one interleaved array `base` whose point i holds x, y and z at
  /// base[st i + px], [st i + py] and [st i + pz], (px, py, pz) being (0, 1, 2) or (1, 2, 0): the
  /// forward view gives its cloud as (y, z, x), and its alignment every s-th point, st = 3 s. (Each
  /// order is code of its own in three passes; the others take the scalar path.)
  bool layout(const float*& base, int& px, int& py, int& pz) const {
    if (xc == nullptr || st < 3) return false;  // (x is null for an empty view)
    const auto x = reinterpret_cast<std::uintptr_t>(xc), y = reinterpret_cast<std::uintptr_t>(yc),
               z = reinterpret_cast<std::uintptr_t>(zc);
    const std::uintptr_t b = std::min({x, y, z});
    auto offset = [b](std::uintptr_t c) {
      const std::uintptr_t d = c - b;
      return d % sizeof(float) == 0 && d / sizeof(float) <= 2 ? static_cast<int>(d / sizeof(float)) : -1;
    };
    px = offset(x);
    py = offset(y);
    pz = offset(z);
    const bool xyz = px == 0 && py == 1 && pz == 2, yzx = px == 1 && py == 2 && pz == 0;
    if (!xyz && !yzx) return false;
    base = std::min({xc, yc, zc});
    return true;
  }
};

/// Calls f(X, Y, Z) with std::integral_constant<int, px> etc. for a layout RotatedPoints::layout
/// accepts: (0, 1, 2) or (1, 2, 0).
template <class F>
void with_permutation(int px, int py, int pz, F&& f) {
  using I0 = std::integral_constant<int, 0>;
  using I1 = std::integral_constant<int, 1>;
  using I2 = std::integral_constant<int, 2>;
  if (px == 0) {
    f(I0{}, I1{}, I2{});
  } else {
    f(I1{}, I2{}, I0{});
  }
  (void)py;
  (void)pz;
}

/// A computed k kept in the scratch words for the count pass (see RotatedPoints).
inline void store_k(std::uint32_t* cache, std::uint32_t i, float k) { std::memcpy(cache + i, &k, sizeof k); }
inline float load_k(const std::uint32_t* cache, std::uint32_t i) {
  float k;
  std::memcpy(&k, cache + i, sizeof k);
  return k;
}

/// Calls f(i, lane) for every i in [0, n): the input in four consecutive quarters (lane j holds
/// quarter j; the last takes the remainder) visited in lockstep. The bucket sort keeps per-lane
/// counters, so consecutive calls never update the same counter (no store-to-load wait), while
/// each lane, and so each bucket's lanes in order, still holds its points in input order.
template <class F>
inline void for_each_quartered(std::uint32_t n, F&& f) {
  const std::uint32_t q = n / 4;
  for (std::uint32_t k = 0; k < q; ++k) {
    f(k, 0u);
    f(q + k, 1u);
    f(2 * q + k, 2u);
    f(3 * q + k, 3u);
  }
  for (std::uint32_t i = 4 * q; i < n; ++i) f(i, 3u);
}
/// The same, with the last point (always visited last, in lane 3) given to `last` instead of f.
template <class F, class G>
inline void for_each_quartered(std::uint32_t n, F&& f, G&& last) {
  if (n == 0) return;
  const std::uint32_t q = n / 4;
  const std::uint32_t full = n % 4 == 0 ? q - 1 : q;  // lockstep steps that end before n - 1
  for (std::uint32_t k = 0; k < full; ++k) {
    f(k, 0u);
    f(q + k, 1u);
    f(2 * q + k, 2u);
    f(3 * q + k, 3u);
  }
  if (n % 4 == 0) {
    f(q - 1, 0u);
    f(2 * q - 1, 1u);
    f(3 * q - 1, 2u);
  } else {
    for (std::uint32_t i = 4 * q; i + 1 < n; ++i) f(i, 3u);
  }
  last(n - 1, 3u);
}

/// Per-lane minimum and maximum (minps/maxps: for finite lanes the order-free min and max).
inline Floats4 lanes_min(Floats4 a, Floats4 b) { return a < b ? a : b; }
inline Floats4 lanes_max(Floats4 a, Floats4 b) { return a > b ? a : b; }

/// Pass 1 over an interleaved x y z array, four points (three vectors) a step, with no chain
/// longer than one vector operation: per lane the least and largest value and the sum of c * 0
/// (0 while every value is finite, NaN after). It stands for measure_extent only when every value
/// is finite (nothing to reject) and neither k extreme is zero (measure_extent keeps whichever of
/// +0 and -0 comes first); otherwise it returns false and the caller runs measure_extent.
/// Each point's k goes to k_cache (as measure_extent does for computed points).
bool measure_interleaved(const PlainPoints& p, std::uint32_t n, float& kmin, float& kmax, float& reach,
                         std::uint32_t* k_cache) {
  constexpr float kInf = std::numeric_limits<float>::infinity();
  Floats4 lo[3], hi[3], bad[3];
  for (int q = 0; q < 3; ++q) {
    lo[q] = Floats4{kInf, kInf, kInf, kInf};
    hi[q] = -lo[q];
    bad[q] = Floats4{0, 0, 0, 0};
  }
  const std::uint32_t blocks = n / 4;
  const float* const xyz = p.xyz;  // (a local: the k_cache stores cannot make it reload)
  for (std::uint32_t j = 0; j < blocks; ++j) {
    const float* const block = xyz + 12 * static_cast<std::size_t>(j);
    for (std::size_t q = 0; q < 3; ++q) {
      Floats4 a;
      std::memcpy(&a, block + 4 * q, sizeof a);
      // (lo, a) in this order: one minps into lo. Which of +0 and -0 a lane keeps, or whether a
      // NaN sticks, does not matter: either makes the caller run measure_extent.
      lo[q] = lanes_min(lo[q], a);
      hi[q] = lanes_max(hi[q], a);
      bad[q] += a * 0.0f;  // 0 (or -0) for a finite value, NaN for NaN and +-Inf
    }
    const Floats4 k = {block[p.ki], block[3 + p.ki], block[6 + p.ki], block[9 + p.ki]};
    std::memcpy(k_cache + 4 * static_cast<std::size_t>(j), &k, sizeof k);
  }
  // Lane l of vector q holds coordinate (4 q + l) mod 3; the last n mod 4 points one by one.
  float cmin[3] = {kInf, kInf, kInf}, cmax[3] = {-kInf, -kInf, -kInf};
  float sum_bad = 0;
  for (int q = 0; q < 3; ++q) {
    for (int l = 0; l < 4; ++l) {
      const int c = (4 * q + l) % 3;
      cmin[c] = std::min(cmin[c], lo[q][l]);
      cmax[c] = std::max(cmax[c], hi[q][l]);
      sum_bad += bad[q][l];
    }
  }
  for (std::uint32_t i = 4 * blocks; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      const float x = p.xyz[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(c)];
      sum_bad += x * 0.0f;
      cmin[c] = std::min(cmin[c], x);
      cmax[c] = std::max(cmax[c], x);
    }
    store_k(k_cache, i, p.xyz[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(p.ki)]);
  }
  if (sum_bad != 0.0f || cmin[p.ki] == 0.0f || cmax[p.ki] == 0.0f) return false;  // NaN != 0
  kmin = cmin[p.ki];
  kmax = cmax[p.ki];
  reach = std::max({0.0f, std::fabs(cmin[p.ui]), std::fabs(cmax[p.ui]), std::fabs(cmin[p.vi]),
                    std::fabs(cmax[p.vi])});
  return true;
}

/// The fast pass 1 where the points allow it (see measure_interleaved).
template <class Points>
bool fast_extent(const Points&, std::uint32_t, float&, float&, float&, std::uint32_t*) {
  return false;
}
bool fast_extent(const PlainPoints& p, std::uint32_t n, float& kmin, float& kmax, float& reach,
                 std::uint32_t* k_cache) {
  return p.xyz != nullptr && measure_interleaved(p, n, kmin, kmax, reach, k_cache);
}

/// Ticks of points whose k are cached, in place: t = min(floor((k - lo) * inv_tick), max_tick).
/// Every k is in [lo, hi], so the product is in [0, max_tick + 1] and its int32 truncation is the
/// floor; a plain map, so the compiler vectorises it.
void ticks_in_place(std::uint32_t* cache, std::uint32_t n, double lo, double inv_tick, std::int32_t max_tick) {
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto t = static_cast<std::int32_t>((static_cast<double>(load_k(cache, i)) - lo) * inv_tick);
    cache[i] = static_cast<std::uint32_t>(t - (t > max_tick ? 1 : 0));  // = min(t, max_tick): t <= max_tick + 1
  }
}

/// Running extremes of measure_rotated_interleaved: per lane (k, u, v, -) the least and largest
/// value, the largest magnitude and minus the count of non-finite points.
struct RotatedExtremes {
  Floats4 lo, hi, far;
  Lanes4 bad;
};

/// One point of measure_rotated_interleaved: its (k, u, v) in lanes 0-2, each lane summing its
/// row of R (cx, cy, cz hold the rows' x, y and z factors) times (x, y, z) in RotatedPoints::dot's
/// order; its k goes to k_cache[i].
template <bool kReach>
inline void rotated_extremes_add(const float* xyz, Floats4 cx, Floats4 cy, Floats4 cz, std::uint32_t i,
                                 RotatedExtremes& e, std::uint32_t* k_cache) {
  Floats4 a;
  std::memcpy(&a, xyz + 3 * static_cast<std::size_t>(i), sizeof a);
  const Floats4 q = __builtin_shufflevector(a, a, 0, 0, 0, 0) * cx + __builtin_shufflevector(a, a, 1, 1, 1, 1) * cy +
                    __builtin_shufflevector(a, a, 2, 2, 2, 2) * cz;
  const Floats4 d = q - q;  // NOLINT(misc-redundant-expression): 0 when finite, NaN for NaN/Inf
  // (k - k) + (u - u) + (v - v) in every lane: 0 for a finite point, NaN otherwise
  const Floats4 zero = __builtin_shufflevector(d, d, 0, 0, 0, 0) + __builtin_shufflevector(d, d, 1, 1, 1, 1) +
                       __builtin_shufflevector(d, d, 2, 2, 2, 2);
  e.bad -= zero != zero;  // NOLINT(misc-redundant-expression): -1 where NaN
  const Floats4 c = q - zero;
  e.lo = c < e.lo ? c : e.lo;  // std::min(kmin, c): the earlier of equal values stays
  e.hi = e.hi < c ? c : e.hi;  // std::max(kmax, c)
  std::memcpy(k_cache + i, &c, sizeof(float));
  if (kReach) {
    Lanes4 bits;
    std::memcpy(&bits, &c, sizeof bits);
    bits &= Lanes4{0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF};
    Floats4 m;
    std::memcpy(&m, &bits, sizeof m);
    e.far = e.far < m ? m : e.far;  // lanes 1 and 2: the largest |u| and |v| (NaN never wins)
  }
}

/// measure_extent's first n points of an interleaved cloud seen through R, a point a vector: every
/// minimum and maximum taken point after point as the scalar loop does (the same operand order, so
/// the same +-0 ties), so that the results are the same bits.
template <bool kReach>
void measure_rotated_interleaved(const RotatedPoints& p, std::uint32_t n, std::uint32_t& rejected,
                                 float& kmin, float& kmax, float& reach, std::uint32_t* k_cache) {
  const Floats4 cx = {p.rk[0], p.ru[0], p.rv[0], 0}, cy = {p.rk[1], p.ru[1], p.rv[1], 0},
                cz = {p.rk[2], p.ru[2], p.rv[2], 0};
  RotatedExtremes e = {Floats4{kmin, kmin, kmin, kmin}, Floats4{kmax, kmax, kmax, kmax},
                       Floats4{reach, reach, reach, reach}, Lanes4{0, 0, 0, 0}};
  for (std::uint32_t i = 0; i < n; ++i) rotated_extremes_add<kReach>(p.xc, cx, cy, cz, i, e, k_cache);
  rejected += static_cast<std::uint32_t>(e.bad[0]);
  kmin = e.lo[0];
  kmax = e.hi[0];
  if (kReach) reach = std::max({reach, e.far[1], e.far[2]});
}

/// measure_extent's first 4 `blocks` points of a cloud laid out as RotatedPoints::layout finds,
/// four points a step: three loads (st = 3; else four, and a transpose) give the four points'
/// components 0, 1 and 2, of which (PX, PY, PZ) are their x, y and z, and each coordinate is
/// summed as RotatedPoints::dot does. With st > 3 the last point's load would read a float past
/// it, so the caller leaves it out.
/// Lane j's extremes are those of points j, j + 4, ..., merged at the end, which gives the same bits
/// unless an extreme of k is zero (which of +0 and -0 came first is lost): then it returns false
/// and leaves its outputs alone (k_cache is right either way).
template <bool kReach, int PX, int PY, int PZ>
bool measure_rotated_quads(const float* base, const RotatedPoints& p, std::uint32_t blocks, std::uint32_t& rejected,
                           float& kmin, float& kmax, float& reach, std::uint32_t* k_cache) {
  auto splat = [](float a) { return Floats4{a, a, a, a}; };
  const Floats4 kx = splat(p.rk[0]), ky = splat(p.rk[1]), kz = splat(p.rk[2]);
  const Floats4 ux = splat(p.ru[0]), uy = splat(p.ru[1]), uz = splat(p.ru[2]);
  const Floats4 vx = splat(p.rv[0]), vy = splat(p.rv[1]), vz = splat(p.rv[2]);
  const Lanes4 magnitude = {0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF};
  Floats4 lo = splat(kmin), hi = splat(kmax), far = splat(reach);
  Lanes4 bad = {0, 0, 0, 0};
  for (std::uint32_t j = 0; j < blocks; ++j) {
    Floats4 c[3];  // components 0, 1 and 2 of the four points
    if (p.st == 3) {
      const float* const block = base + 12 * static_cast<std::size_t>(j);
      Floats4 a0, a1, a2;  // 00 01 02 10 | 11 12 20 21 | 22 30 31 32 (point, component)
      std::memcpy(&a0, block, sizeof a0);
      std::memcpy(&a1, block + 4, sizeof a1);
      std::memcpy(&a2, block + 8, sizeof a2);
      c[0] = __builtin_shufflevector(__builtin_shufflevector(a0, a1, 0, 3, 6, 6), a2, 0, 1, 2, 5);
      c[1] = __builtin_shufflevector(__builtin_shufflevector(a0, a1, 1, 4, 7, 7), a2, 0, 1, 2, 6);
      c[2] = __builtin_shufflevector(__builtin_shufflevector(a0, a1, 2, 5, 5, 5), a2, 0, 1, 4, 7);
    } else {
      const float* const block = base + 4 * p.st * static_cast<std::size_t>(j);
      Floats4 a0, a1, a2, a3;  // point l's components 0 1 2 (and a float past them) in a_l
      std::memcpy(&a0, block, sizeof a0);
      std::memcpy(&a1, block + p.st, sizeof a1);
      std::memcpy(&a2, block + 2 * p.st, sizeof a2);
      std::memcpy(&a3, block + 3 * p.st, sizeof a3);
      const Floats4 t0 = __builtin_shufflevector(a0, a1, 0, 4, 1, 5), t1 = __builtin_shufflevector(a2, a3, 0, 4, 1, 5);
      const Floats4 t2 = __builtin_shufflevector(a0, a1, 2, 6, 2, 6), t3 = __builtin_shufflevector(a2, a3, 2, 6, 2, 6);
      c[0] = __builtin_shufflevector(t0, t1, 0, 1, 4, 5);
      c[1] = __builtin_shufflevector(t0, t1, 2, 3, 6, 7);
      c[2] = __builtin_shufflevector(t2, t3, 0, 1, 4, 5);
    }
    const Floats4 x = c[PX], y = c[PY], z = c[PZ];
    const Floats4 k = kx * x + ky * y + kz * z;
    const Floats4 u = ux * x + uy * y + uz * z;
    const Floats4 v = vx * x + vy * y + vz * z;
    // NOLINTNEXTLINE(misc-redundant-expression): 0 for a finite point, NaN otherwise
    const Floats4 zero = (k - k) + (u - u) + (v - v);
    bad -= zero != zero;  // NOLINT(misc-redundant-expression): -1 where NaN
    const Floats4 ck = k - zero;
    lo = ck < lo ? ck : lo;
    hi = hi < ck ? ck : hi;
    std::memcpy(k_cache + 4 * static_cast<std::size_t>(j), &ck, sizeof ck);
    if (kReach) {
      auto magnitude_of = [&](Floats4 f) {
        Lanes4 bits;
        std::memcpy(&bits, &f, sizeof bits);
        bits &= magnitude;
        Floats4 m;
        std::memcpy(&m, &bits, sizeof m);
        return m;
      };
      const Floats4 mu = magnitude_of(u - zero), mv = magnitude_of(v - zero);
      far = far < mu ? mu : far;  // NaN never wins
      far = far < mv ? mv : far;
    }
  }
  float lo_k = lo[0], hi_k = hi[0], far_uv = far[0];
  std::uint32_t bad_count = 0;
  for (int l = 0; l < 4; ++l) {
    lo_k = std::min(lo_k, lo[l]);
    hi_k = std::max(hi_k, hi[l]);
    far_uv = std::max(far_uv, far[l]);
    bad_count += static_cast<std::uint32_t>(bad[l]);
  }
  if (lo_k == 0.0f || hi_k == 0.0f) return false;
  rejected += bad_count;
  kmin = lo_k;
  kmax = hi_k;
  if (kReach) reach = far_uv;
  return true;
}

/// Pass 1 without a given range, branch-free: the non-finite points, the least and largest k of
/// the others and, when kReach, their largest |u| or |v| (to choose tick mode).
template <bool kReach, class Points>
void measure_extent(const Points& points, std::uint32_t n, std::uint32_t& rejected, float& kmin,
                    float& kmax, float& reach, std::uint32_t* k_cache, std::uint32_t first = 0) {
  if constexpr (std::is_same_v<Points, RotatedPoints>) {
    const float* base = nullptr;
    int px = 0, py = 0, pz = 0;
    if (first == 0 && n >= 5 && points.layout(base, px, py, pz)) {
      const std::uint32_t blocks = points.st == 3 ? n / 4 : (n - 1) / 4;
      bool done = false;
      with_permutation(px, py, pz, [&](auto x, auto y, auto z) {
        done = measure_rotated_quads<kReach, decltype(x)::value, decltype(y)::value, decltype(z)::value>(
            base, points, blocks, rejected, kmin, kmax, reach, k_cache);
      });
      if (done) first = 4 * blocks;  // the rest point by point
    }
    // (x is null for an empty view: no arithmetic on it then)
    if (first == 0 && n > 1 && points.xc != nullptr && points.st == 3 && points.yc == points.xc + 1 &&
        points.zc == points.xc + 2) {
      measure_rotated_interleaved<kReach>(points, n - 1, rejected, kmin, kmax, reach, k_cache);
      first = n - 1;  // the last point would be loaded past the array's end
    }
  }
  for (std::uint32_t i = first; i < n; ++i) {
    float k, u, v;
    points.kuv(i, k, u, v);
    // 0 for a finite point, NaN otherwise; k - zero is k (also -0) or NaN, which min and max
    // skip: std::min(m, NaN) is m.
    const float zero = (k - k) + (u - u) + (v - v);
    rejected += zero != zero ? 1u : 0u;  // NaN
    kmin = std::min(kmin, k - zero);
    kmax = std::max(kmax, k - zero);
    if (Points::kComputed) store_k(k_cache, i, k - zero);
    if (kReach) {
      reach = std::max(reach, std::fabs(u - zero));
      reach = std::max(reach, std::fabs(v - zero));
    }
  }
}

}  // namespace

Status validate(const ScanParams& p) {
  const bool finite_all = std::isfinite(p.lvlS_m) && std::isfinite(p.lvlRS) &&
                          std::isfinite(p.qD_m) && std::isfinite(p.min_area_m2) &&
                          std::isfinite(p.spacing_m) && std::isfinite(p.fill_holes_max_m2) &&
                          std::isfinite(p.footprint_rad) && std::isfinite(p.footprint_tilt_rad) &&
                          std::isfinite(p.cell_roll_rad);
  if (!finite_all) return Status::kInvalidArgument;
  if (p.lvlS_m <= 0 || p.qD_m <= 0 || p.lvlRS < 1.0f) return Status::kInvalidArgument;
  // Beyond any scene: a pixel of qD > 1 km has an area of up to 1e6 m2, and qD^2 overflows float
  // (area = inf) long before qD reaches FLT_MAX.
  if (p.lvlS_m > kMaxLengthParam_m || p.qD_m > kMaxLengthParam_m || p.spacing_m > kMaxLengthParam_m) {
    return Status::kInvalidArgument;
  }
  if (p.lvlRS > 1000.0f) return Status::kInvalidArgument;
  if (p.close_px < 0 || p.close_px > kMaxKernelRadius || p.open_px < 0 ||
      p.open_px > kMaxKernelRadius) {
    return Status::kInvalidArgument;
  }
  if (p.min_area_m2 < 0 || p.spacing_m < 0 || p.fill_holes_max_m2 < 0 || p.footprint_rad < 0 ||
      p.footprint_rad > kMaxFootprint_rad || p.footprint_tilt_rad < 0 || p.footprint_tilt_rad > kMaxFootprint_rad) {
    return Status::kInvalidArgument;
  }
  if (p.axis != Axis::kX && p.axis != Axis::kY && p.axis != Axis::kZ) return Status::kInvalidArgument;
  if (p.cells != CellModel::kPanTilt && p.cells != CellModel::kPinhole) return Status::kInvalidArgument;
  if (std::fabs(p.cell_roll_rad) > kMaxCellRoll_rad) return Status::kInvalidArgument;
  if (p.has_range && !(std::isfinite(p.range_lo_m) && std::isfinite(p.range_hi_m) &&
                       p.range_lo_m <= p.range_hi_m)) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

/// Per-component exact sums over one level: counts, integer tick sums, min/max, mode bins.
struct LevelScanner::Accum {
  std::uint32_t count = 0;
  std::int64_t sum[3] = {0, 0, 0};  // k ticks from the window's low end; u, v sub-pixel ticks
  UInt128 sq[3] = {0, 0, 0};
  float min_uv[2] = {0, 0}, max_uv[2] = {0, 0};  // float mode
  std::int32_t min_s[2] = {0, 0}, max_s[2] = {0, 0};  // tick mode: frame-relative sub-pixel ticks
  std::int32_t min_k = 0, max_k = 0;
  std::uint32_t k_bins[kAxisModeBins] = {};
  std::uint32_t mode_u = 0, mode_v = 0;  // offsets of the u column and v row bins in mode_bins_
  std::uint32_t col_bin0 = 0, row_bin0 = 0;  // mode_bins_ index of pixel column / row 0
  std::int32_t plane = -1;
  std::uint8_t image_label = 0;  // candidate number in the label image
};

LevelScanner::LevelScanner(const Capacities& caps) : caps_(caps), caps_ok_(caps.valid()) {
  if (!caps_ok_) caps_ = Capacities{1, 64, 8, 1, 1, 1};
  const std::size_t np = caps_.max_points;
  pts_.resize(np);
  scratch_.resize(np);
  labels_.resize(np);
  // lvlS / 8 per bucket for ranges up to kMaxBuckets / 8 level steps (15 m at lvlS 3 cm); longer
  // ranges widen the buckets (bucket_shift_), which costs a little per level, not per point.
  buckets_.resize(std::min<std::size_t>(static_cast<std::size_t>(caps_.max_levels) * kModeBinsPerLevelStep,
                                        kMaxBuckets) +
                  1);
  bucket_slots_.resize(buckets_.size());
  // One spare word per row lets images up to max_image_side wide fit whatever the rounding.
  const std::size_t words = caps_.max_image_pixels / 64u + caps_.max_image_side + 1u;
  image_.resize(words);
  image_scratch_.resize(words);
  const std::size_t max_runs = caps_.max_image_pixels / 8u + caps_.max_image_side;
  runs_.resize(max_runs);
  parent_.resize(max_runs);
  row_first_run_.resize(caps_.max_image_side + 1u);
  shapes_.resize(std::max(caps_.max_components_per_level, kMinHoleComponents));
  accums_.resize(caps_.max_components_per_level);
  mode_bins_.resize(static_cast<std::size_t>(kModeBinsPerImageSide) * caps_.max_image_side);
  planes_.resize(caps_.max_planes);
  plane_windows_.resize(caps_.max_planes);
}

LevelScanner::~LevelScanner() = default;

std::size_t LevelScanner::workspace_bytes() const {
  return pts_.capacity() * sizeof(SortedPoint) + scratch_.capacity() * sizeof(std::uint32_t) +
         labels_.capacity() * sizeof(std::int16_t) + buckets_.capacity() * sizeof(Bucket) +
         bucket_slots_.capacity() * sizeof(BucketSlot) +
         (image_.capacity() + image_scratch_.capacity()) * sizeof(std::uint64_t) +
         runs_.capacity() * sizeof(Run) +
         (parent_.capacity() + row_first_run_.capacity() + mode_bins_.capacity()) *
             sizeof(std::uint32_t) +
         shapes_.capacity() * sizeof(ComponentShape) + accums_.capacity() * sizeof(Accum) +
         planes_.capacity() * sizeof(PlaneStats) +
         plane_windows_.capacity() * sizeof(LevelWindow) + sizeof(*this);
}

bool LevelScanner::projects_footprint(const LevelWindow& w) const {
  const double level_m = lo_m_ + (w.level_tick + 0.5) * tick_m_;
  return level_m > 4.0 * static_cast<double>(params_.lvlS_m);
}

namespace {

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
  float gu[kCellChunk], gv[kCellChunk], hus[kCellChunk], hvs[kCellChunk];
  s.roll.to_grid(u, v, n, gu, gv);
  cell_half_sides(s.cells, gu, gv, k, s.half_u, s.half_v, n, hus, hvs);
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

bool LevelScanner::projects(const LevelWindow& w) const {
  // Only for levels well beyond the origin, where every point of the window has c_k > 0.
  const double level_m = lo_m_ + (w.level_tick + 0.5) * tick_m_;
  return params_.project_from_origin && level_m > 4.0 * static_cast<double>(params_.lvlS_m);
}

float LevelScanner::to_axis_m(double tick) const {
  // +0.5: a tick holds [t, t+1) ticks of the axis, so its centre is the unbiased value.
  return static_cast<float>(lo_m_ + (tick + 0.5) * tick_m_);
}

Status LevelScanner::scan(const CloudView& cloud, const ScanParams& params) {
  params_ = params;
  return scan_points(cloud, nullptr);
}

Status LevelScanner::scan(const CloudView& cloud, const ScanParams& params,
                          const Eigen::Matrix3f& rotation) {
  params_ = params;
  return scan_points(cloud, &rotation);
}

LevelScanner::LabelScratch LevelScanner::label_scratch() {
  return LabelScratch{Span<Run>(runs_), Span<std::uint32_t>(parent_),
                      Span<std::uint32_t>(row_first_run_), level_shapes(), Span<ComponentShape>(shapes_),
                      Span<std::uint64_t>(image_scratch_)};
}

Status LevelScanner::scan_points(const CloudView& cloud, const Eigen::Matrix3f* rotation) {
  summary_ = ScanSummary{};
  label_count_ = 0;
  sorted_ = false;
  kept_ = false;
  kept_area_m2_ = 0;
  if (!caps_ok_) return summary_.status = Status::kInvalidArgument;
  if (const Status s = validate(params_); s != Status::kOk) return summary_.status = s;
  other_axes(params_.axis, ua_, va_);
  Status prepared = Status::kOk;
  if (rotation == nullptr) {
    const float* const x = cloud.channel(Axis::kX);
    // (x is null for an empty view: no arithmetic on it then)
    const bool interleaved = x != nullptr && cloud.stride() == 3 &&
                             cloud.channel(Axis::kY) == x + 1 && cloud.channel(Axis::kZ) == x + 2;
    prepared = prepare(PlainPoints{cloud.channel(params_.axis), cloud.channel(ua_),
                                   cloud.channel(va_), cloud.stride(), interleaved ? x : nullptr,
                                   static_cast<int>(params_.axis), static_cast<int>(ua_),
                                   static_cast<int>(va_)},
                       cloud.size());
  } else {
    const Eigen::Matrix3f& r = *rotation;
    const auto ki = static_cast<Eigen::Index>(params_.axis), ui = static_cast<Eigen::Index>(ua_),
               vi = static_cast<Eigen::Index>(va_);
    prepared = prepare(RotatedPoints{cloud.channel(Axis::kX), cloud.channel(Axis::kY),
                                     cloud.channel(Axis::kZ), cloud.stride(),
                                     {r(ki, 0), r(ki, 1), r(ki, 2)},
                                     {r(ui, 0), r(ui, 1), r(ui, 2)},
                                     {r(vi, 0), r(vi, 1), r(vi, 2)}},
                       cloud.size());
  }
  if (prepared != Status::kOk) {
    summary_.planes = 0;
    return summary_.status = prepared;
  }
  sorted_ = true;
  return sweep_prepared();
}

bool LevelScanner::same_levels(const ScanParams& trial) const {
  const ScanParams& p = params_;
  return trial.axis == p.axis && trial.lvlS_m == p.lvlS_m && trial.lvlRS == p.lvlRS &&
         trial.has_range == p.has_range &&
         (!p.has_range || (trial.range_lo_m == p.range_lo_m && trial.range_hi_m == p.range_hi_m));
}

Status LevelScanner::rescan(const ScanParams& params) {
  // Float mode both times: tick mode (and the pass-1 variant that prepares it) depends on qD.
  if (!caps_ok_ || !sorted_ || tick_mode_ || may_tick(params_) || may_tick(params) || !same_levels(params) ||
      validate(params) != Status::kOk) {
    return Status::kInvalidArgument;
  }
  const ScanSummary last = summary_;
  params_ = params;
  summary_ = ScanSummary{};
  summary_.points_in = last.points_in;
  summary_.points_over_capacity = last.points_over_capacity;
  summary_.points_rejected = last.points_rejected;
  summary_.points_outside_range = last.points_outside_range;
  summary_.range_lo_m = last.range_lo_m;
  summary_.range_hi_m = last.range_hi_m;
  kept_ = false;
  kept_area_m2_ = 0;
  std::fill(labels_.begin(), labels_.begin() + label_count_, kNoLabel);
  labelled_ = 0;
  labelled_hi_tick_ = -1;
  return sweep_prepared();
}

Status LevelScanner::sweep_prepared() {
  const Status s = sweep();
  if (s != Status::kOk && s != Status::kResourceExhausted) {
    summary_.planes = 0;
    return summary_.status = s;
  }
  if (summary_.points_unscanned > 0 || summary_.planes_dropped > 0 ||
      summary_.points_over_capacity > 0) {
    summary_.status = Status::kResourceExhausted;
  }
  if (params_.label_points) summary_.points_in_planes = labelled_;
  return summary_.status;
}

template <class Points>
Status LevelScanner::prepare(const Points& points, std::size_t n_in) {
  summary_.points_in = static_cast<std::uint32_t>(std::min<std::size_t>(n_in, 0xFFFFFFFFu));
  const std::uint32_t n = static_cast<std::uint32_t>(std::min<std::size_t>(n_in, caps_.max_points));
  summary_.points_over_capacity = summary_.points_in - n;
  label_count_ = n;
  std::fill(labels_.begin(), labels_.begin() + n, kNoLabel);
  labelled_ = 0;
  labelled_hi_tick_ = -1;

  // Pass 1: validity and range, branch-free.
  float kmin = std::numeric_limits<float>::infinity(), kmax = -kmin;
  float reach = 0;  // the largest |u| or |v| of the valid points, to choose tick mode
  std::uint32_t rejected = 0, outside = 0;
  const bool ranged = params_.has_range;
  const float rlo = params_.range_lo_m, rhi = params_.range_hi_m;
  const bool tickable = may_tick(params_);
  bool k_cached = Points::kComputed;  // scratch_ holds each point's k (NaN when invalid)
  if (ranged) {
    count_outside(points, n, rejected, outside, reach);  // the range is given: no min or max
  } else if (fast_extent(points, n, kmin, kmax, reach, scratch_.data())) {
    // clean interleaved input: nothing rejected, every k cached
    k_cached = true;
  } else if (tickable) {
    measure_extent<true>(points, n, rejected, kmin, kmax, reach, scratch_.data());
  } else {
    measure_extent<false>(points, n, rejected, kmin, kmax, reach, scratch_.data());
  }
  summary_.points_rejected = rejected;
  summary_.points_outside_range = outside;
  const std::uint32_t valid = n - rejected - outside;
  npoints_ = 0;
  nbuckets_ = 0;
  if (valid == 0) {
    if (ranged) {
      summary_.range_lo_m = rlo;
      summary_.range_hi_m = rhi;
    }
    return Status::kOk;
  }
  const double lo = static_cast<double>(ranged ? rlo : kmin);
  const double hi = static_cast<double>(ranged ? rhi : kmax);
  summary_.range_lo_m = static_cast<float>(lo);
  summary_.range_hi_m = static_cast<float>(hi);
  lo_m_ = lo;
  tick_m_ = static_cast<double>(params_.lvlS_m) / kTicksPerLevelStep;
  const double span_ticks = std::floor((hi - lo) / tick_m_);
  constexpr std::int32_t kMaxSpanTicks = std::numeric_limits<std::int32_t>::max() / 2;
  if (!(span_ticks < static_cast<double>(kMaxSpanTicks))) {
    return Status::kOutOfRange;  // the range spans more than ~2^18 level steps
  }
  max_tick_ = static_cast<std::int32_t>(span_ticks);
  // Buckets of lvlS/8, widened by powers of two when the range needs more than the capacity.
  bucket_shift_ = kBaseBucketShift;
  while ((static_cast<std::size_t>(max_tick_) >> bucket_shift_) + 1 > buckets_.size() - 1) ++bucket_shift_;
  nbuckets_ = static_cast<std::uint32_t>(max_tick_ >> bucket_shift_) + 1;
  std::fill(buckets_.begin(), buckets_.begin() + nbuckets_ + 1, Bucket{});
  std::fill(bucket_slots_.begin(), bucket_slots_.begin() + nbuckets_ + 1, BucketSlot{});

  // A two-pass counting sort (count, then scatter), then per-bucket sums and boxes from the sorted
  // points. Clean input (no NaN, nothing outside the range) skips every per-point validity test.
  const bool all_valid = valid == n;
  inv_q_ = 1.0f / params_.qD_m;
  // Tick mode when every su = floor(fl(c * inv_q) * 2^16) fits int32 with room to spare:
  // |fl(c * inv_q)| <= fl(reach * inv_q), float products being monotonic.
  tick_mode_ = tickable && reach * inv_q_ < 32767.0f;
  if (all_valid && k_cached) {
    ticks_in_place(scratch_.data(), n, lo, 1.0 / tick_m_, max_tick_);
    count_ticks();
  } else {
    count_buckets(points, lo, all_valid);
  }
  // Tick mode's scatter keeps its fill positions in bytes (at most 2^22 * 16): one shift less a point.
  bucket_starts(tick_mode_ ? sizeof(SortedPoint) : 1);
  if (tick_mode_) {
    scatter_sub_pixel_ticks(points, all_valid);
    bucket_pixel_boxes();
  } else {
    scatter_into_buckets(points, all_valid);
    bucket_sums_and_boxes();
  }
  npoints_ = valid;
  return Status::kOk;
}

// The bucket lane counts of the ticks in scratch_ (every point valid).
void LevelScanner::count_ticks() {
  const std::uint32_t shift = bucket_shift_;
  BucketSlot* const slots = bucket_slots_.data();
  const std::uint32_t* const ticks = scratch_.data();
  const std::uint32_t n = label_count_;
  if (nbuckets_ > pts_.size()) {
    for_each_quartered(n, [=](std::uint32_t i, std::uint32_t lane) { ++slots[ticks[i] >> shift].lane[lane]; });
    return;
  }
  // Consecutive points of a quarter mostly fall in one bucket, so each lane's count would wait for
  // its last store every step: every second point of a quarter counts in a second set of lanes,
  // kept in the sorted points' words (16 bytes a bucket, free until the scatter), then added.
  auto* const more = reinterpret_cast<unsigned char*>(pts_.data());
  std::fill(more, more + std::size_t{nbuckets_} * sizeof(SortedPoint), static_cast<unsigned char>(0));
  auto count_more = [more](std::uint32_t b, std::uint32_t lane) {
    unsigned char* const at = more + std::size_t{b} * sizeof(SortedPoint) + lane * sizeof(std::uint32_t);
    std::uint32_t c;
    std::memcpy(&c, at, sizeof c);
    ++c;
    std::memcpy(at, &c, sizeof c);
  };
  const std::uint32_t q = n / 4;
  const std::uint32_t* const t0 = ticks;
  const std::uint32_t *const t1 = ticks + q, *const t2 = ticks + std::size_t{2} * q, *const t3 = ticks + std::size_t{3} * q;
  std::uint32_t k = 0;
  for (; k + 1 < q; k += 2) {
    ++slots[t0[k] >> shift].lane[0];
    count_more(t0[k + 1] >> shift, 0);
    ++slots[t1[k] >> shift].lane[1];
    count_more(t1[k + 1] >> shift, 1);
    ++slots[t2[k] >> shift].lane[2];
    count_more(t2[k + 1] >> shift, 2);
    ++slots[t3[k] >> shift].lane[3];
    count_more(t3[k + 1] >> shift, 3);
  }
  for (; k < q; ++k) {
    ++slots[t0[k] >> shift].lane[0];
    ++slots[t1[k] >> shift].lane[1];
    ++slots[t2[k] >> shift].lane[2];
    ++slots[t3[k] >> shift].lane[3];
  }
  for (std::uint32_t i = 4 * q; i < n; ++i) ++slots[ticks[i] >> shift].lane[3];
  for (std::uint32_t b = 0; b < nbuckets_; ++b) {
    std::uint32_t c[4];
    std::memcpy(c, more + std::size_t{b} * sizeof(SortedPoint), sizeof c);
    for (std::uint32_t j = 0; j < 4; ++j) slots[b].lane[j] += c[j];
  }
}

// Bucket counts and starts from the four lane counts; each lane's count becomes the position its
// next point goes to (lane j's range follows lane j - 1's, so a bucket is in input order), in
// units of 1 / `scale` point.
void LevelScanner::bucket_starts(std::uint32_t scale) {
  static_assert(std::uint64_t{kMaxPointsLimit} * sizeof(SortedPoint) <= 0xFFFFFFFFu, "byte positions fit");
  std::uint32_t end = 0;
  for (std::uint32_t b = 0; b < nbuckets_; ++b) {
    BucketSlot& slot = bucket_slots_[b];
    buckets_[b].begin = end;
    for (std::uint32_t& lane : slot.lane) {
      const std::uint32_t c = lane;
      lane = end * scale;
      end += c;
    }
    buckets_[b].count = end - buckets_[b].begin;
  }
  buckets_[nbuckets_].begin = end;
}

// Pass 1 for a given range: counts of the non-finite points and of the finite ones outside it.
template <class Points>
void LevelScanner::count_outside(const Points& points, std::uint32_t n, std::uint32_t& rejected,
                                 std::uint32_t& outside, float& reach) {
  const float rlo = params_.range_lo_m, rhi = params_.range_hi_m;
  for (std::uint32_t i = 0; i < n; ++i) {
    float k, u, v;
    points.kuv(i, k, u, v);
    const bool finite = all_finite(k, u, v);
    const bool inside = k >= rlo && k <= rhi;
    rejected += finite ? 0u : 1u;
    outside += finite && !inside ? 1u : 0u;
    if (finite && inside) reach = std::max({reach, std::fabs(u), std::fabs(v)});
    if (Points::kComputed) {
      store_k(scratch_.data(), i, finite ? k : std::numeric_limits<float>::quiet_NaN());
    }
  }
}

// Ticks of the valid points into scratch_ (kInvalid for the others), and the bucket lane counts.
template <class Points>
void LevelScanner::count_buckets(const Points& points, double lo, bool all_valid) {
  const std::uint32_t n = label_count_;
  const bool ranged = params_.has_range;
  const float rlo = params_.range_lo_m, rhi = params_.range_hi_m;
  const double inv_tick = 1.0 / tick_m_;
  const auto max_tick = static_cast<std::int64_t>(max_tick_);
  const std::uint32_t shift = bucket_shift_;
  BucketSlot* const slots = bucket_slots_.data();
  std::uint32_t* const scratch = scratch_.data();
  // A valid k is >= lo (the range's minimum, or a given low end it passed), so the tick's floor is
  // a truncation; the clamp catches the last ulp of (hi - lo) * inv_tick.
  auto tick_of = [&](float k) {
    const auto t = static_cast<std::int64_t>((static_cast<double>(k) - lo) * inv_tick);
    return static_cast<std::uint32_t>(std::min(t, max_tick));
  };
  // k of point i: cached by pass 1 when computing it costs (then NaN marks a non-finite point).
  auto k_of = [&](std::uint32_t i) { return Points::kComputed ? load_k(scratch, i) : points.k(i); };
  if (all_valid) {
    for_each_quartered(n, [&](std::uint32_t i, std::uint32_t lane) {
      const std::uint32_t t = tick_of(k_of(i));
      scratch[i] = t;
      ++slots[t >> shift].lane[lane];
    });
    return;
  }
  auto valid = [&](std::uint32_t i, float& k) {
    if (Points::kComputed) {
      k = load_k(scratch, i);
      return !std::isnan(k) && !(ranged && (k < rlo || k > rhi));
    }
    float u, v;
    points.kuv(i, k, u, v);
    return all_finite(k, u, v) && !(ranged && (k < rlo || k > rhi));
  };
  for_each_quartered(n, [&](std::uint32_t i, std::uint32_t lane) {
    float k;
    if (!valid(i, k)) {
      scratch[i] = kInvalid;
      return;
    }
    const std::uint32_t t = tick_of(k);
    scratch[i] = t;
    ++slots[t >> shift].lane[lane];
  });
}

// Stable scatter into bucket order (each bucket in input order, see for_each_quartered), which
// keeps min/max ties (+0 vs -0) as one forward pass would see them; every other statistic is an
// exact integer sum.
template <class Points>
void LevelScanner::scatter_into_buckets(const Points& points, bool all_valid) {
  const std::uint32_t shift = bucket_shift_;
  BucketSlot* const slots = bucket_slots_.data();
  SortedPoint* const pts = pts_.data();
  const std::uint32_t* const scratch = scratch_.data();
  if constexpr (std::is_same_v<Points, RotatedPoints>) {
    const float* base = nullptr;
    int px = 0, py = 0, pz = 0;
    if (label_count_ > 0 && points.layout(base, px, py, pz)) {
      // u and v of a point in lanes 1 and 2 at once, as scatter_sub_pixel_ticks does them; the
      // last point would be loaded past the array's end: uv().
      const Floats4 cx = {0, points.ru[0], points.rv[0], 0};
      const Floats4 cy = {0, points.ru[1], points.rv[1], 0};
      const Floats4 cz = {0, points.ru[2], points.rv[2], 0};
      const std::uint32_t last = label_count_ - 1;
      with_permutation(px, py, pz, [&](auto x, auto y, auto z) {
        using X = decltype(x);
        using Y = decltype(y);
        using Z = decltype(z);
        for_each_quartered(label_count_, [&](std::uint32_t i, std::uint32_t lane) {
          const std::uint32_t t = scratch[i];
          if (!all_valid && t == kInvalid) return;
          const std::uint32_t pos = slots[t >> shift].lane[lane]++;
          float u, v;
          if (i == last) {
            points.uv(i, u, v);
          } else {
            Floats4 a;
            std::memcpy(&a, base + points.st * static_cast<std::size_t>(i), sizeof a);
            const Floats4 uv = __builtin_shufflevector(a, a, X::value, X::value, X::value, X::value) * cx +
                               __builtin_shufflevector(a, a, Y::value, Y::value, Y::value, Y::value) * cy +
                               __builtin_shufflevector(a, a, Z::value, Z::value, Z::value, Z::value) * cz;
            u = uv[1];
            v = uv[2];
          }
          SortedPoint& q = pts[pos];
          q.tick = static_cast<std::int32_t>(t);
          q.u = u;
          q.v = v;
          q.index = i;
        });
      });
      return;
    }
  }
  for_each_quartered(label_count_, [&](std::uint32_t i, std::uint32_t lane) {
    const std::uint32_t t = scratch[i];
    if (!all_valid && t == kInvalid) return;
    const std::uint32_t pos = slots[t >> shift].lane[lane]++;
    float u, v;
    points.uv(i, u, v);
    SortedPoint& q = pts[pos];
    q.tick = static_cast<std::int32_t>(t);
    q.u = u;
    q.v = v;
    q.index = i;
  });
}

// The same scatter in tick mode: each in-plane coordinate becomes floor(fl(c / qD) * 2^16) (the
// second product is exact), so its pixel is the float mapping's floor(c / qD) exactly.
template <class Points>
void LevelScanner::scatter_sub_pixel_ticks(const Points& points, bool all_valid) {
  const std::uint32_t shift = bucket_shift_;
  BucketSlot* const slots = bucket_slots_.data();
  SortedPoint* const pts = pts_.data();
  const std::uint32_t* const scratch = scratch_.data();
  const std::uint32_t n = label_count_;
  // The record (tick, su, sv, index) is built in four lanes, u and v converted side by side.
  const Floats4 to_px = {0, inv_q_, inv_q_, 0};
  constexpr auto kSub = static_cast<float>(kSubPixelTicks);
  const Floats4 to_sub = {0, kSub, kSub, 0};
  static_assert(sizeof(SortedPoint) == sizeof(Lanes4) && offsetof(SortedPoint, su) == 4 &&
                    offsetof(SortedPoint, sv) == 8 && offsetof(SortedPoint, index) == 12,
                "a sorted point is the lanes (tick, su, sv, index)");
  // x holds (0, u, v, 0): |x| < 2^31 (prepare checked), so the conversion truncates exactly.
  // `index` is (0, 0, 0, i). Captures by value: the stores to pts_ cannot then make the compiler
  // reload them. The lanes' fill positions are in bytes (bucket_starts).
  auto store_indexed = [=](Lanes4 index, std::uint32_t lane, std::uint32_t t, Floats4 x) {
    std::uint32_t& at = slots[t >> shift].lane[lane];
    const std::uint32_t pos = at;
    at = pos + sizeof(SortedPoint);
    Lanes4 r = __builtin_convertvector(x, Lanes4);  // truncation
    r += x < __builtin_convertvector(r, Floats4);   // -1 where it rounded up: floor
    // Lanes 0 and 3 are 0 (so are x's): the tick and the index go there, and the record is one
    // store instead of three.
    r |= Lanes4{static_cast<std::int32_t>(t), 0, 0, 0} | index;
    std::memcpy(reinterpret_cast<unsigned char*>(pts) + pos, &r, sizeof r);
    // The next line of this bucket lane: each lane of each bucket is a stream of its own, too
    // many for the hardware prefetcher, and without it every fourth store waits for its line.
    __builtin_prefetch(reinterpret_cast<unsigned char*>(pts) + pos + 64, 1, 3);
  };
  auto store = [=](std::uint32_t i, std::uint32_t lane, std::uint32_t t, Floats4 x) {
    store_indexed(Lanes4{0, 0, 0, static_cast<std::int32_t>(i)}, lane, t, x);
  };
  auto put = [&](std::uint32_t i, std::uint32_t lane, std::uint32_t t) {
    float u, v;
    points.uv(i, u, v);
    store(i, lane, t, Floats4{0, u, v, 0} * to_px * to_sub);
  };
  if constexpr (std::is_same_v<Points, PlainPoints>) {
    if (points.xyz != nullptr) {
      // One interleaved point is one unaligned load (x, y, z, next x); the lanes of u and v go to
      // 1 and 2 and the others are cleared. The last point would read past the array: put().
      const float* const xyz = points.xyz;
      const Lanes4 keep_uv = {0, -1, -1, 0};
      auto each = [&](auto clean, auto lanes_of_uv) {
        // Per lane the record's index lane (0, 0, 0, i) of its next point, stepped in a register
        // (for_each_quartered visits each lane's points in order, lane j's from j * (n / 4)).
        const auto quarter = static_cast<std::int32_t>(n / 4);
        Lanes4 next[4] = {{0, 0, 0, 0}, {0, 0, 0, quarter}, {0, 0, 0, 2 * quarter}, {0, 0, 0, 3 * quarter}};
        const Lanes4 step = {0, 0, 0, 1};
        // By value (mutable: its own `next`), so that the stores to pts_ make no capture reload.
        auto one = [=](std::uint32_t i, std::uint32_t lane) mutable {
          const Lanes4 index = next[lane];
          next[lane] += step;
          const std::uint32_t t = scratch[i];
          if (!decltype(clean)::value && t == kInvalid) return;
          Lanes4 bits;
          std::memcpy(&bits, xyz + 3 * static_cast<std::size_t>(i), sizeof bits);
          // Clean input: lanes 0 and 3 are finite coordinates, which to_px's zeros make +-0 and
          // the floor 0, so they need no clearing; otherwise they may be NaN or Inf.
          bits = decltype(clean)::value ? lanes_of_uv(bits) : lanes_of_uv(bits) & keep_uv;
          Floats4 a;
          std::memcpy(&a, &bits, sizeof a);
          store_indexed(index, lane, t, a * to_px * to_sub);
        };
        for_each_quartered(n, one, [&](std::uint32_t i, std::uint32_t lane) {
          if (scratch[i] != kInvalid) put(i, lane, scratch[i]);
        });
      };
      auto each_axis = [&](auto clean) {
        if (points.ui == 1 && points.vi == 2) {
          each(clean, [](Lanes4 b) { return b; });
        } else if (points.ui == 0 && points.vi == 2) {
          each(clean, [](Lanes4 b) { return __builtin_shufflevector(b, b, 3, 0, 2, 3); });
        } else {
          each(clean, [](Lanes4 b) { return __builtin_shufflevector(b, b, 3, 0, 1, 3); });
        }
      };
      if (all_valid) {
        each_axis(std::true_type{});
      } else {
        each_axis(std::false_type{});
      }
      return;
    }
  }
  if constexpr (std::is_same_v<Points, RotatedPoints>) {
    const float* base = nullptr;
    int px = 0, py = 0, pz = 0;
    if (n > 0 && points.layout(base, px, py, pz)) {
      // Interleaved (in any order, see layout): u and v of a point in lanes 1 and 2 at once, each
      // lane summing its row of R times (x, y, z) in the order RotatedPoints::dot does, so the
      // floats are the same; lanes 0 and 3 are 0 * finite = +-0 (the scatter only sees valid
      // points). The last point: put().
      const Floats4 cx = {0, points.ru[0], points.rv[0], 0};
      const Floats4 cy = {0, points.ru[1], points.rv[1], 0};
      const Floats4 cz = {0, points.ru[2], points.rv[2], 0};
      auto each = [&](auto clean, auto x, auto y, auto z) {
        auto one = [=](std::uint32_t i, std::uint32_t lane) {
          const std::uint32_t t = scratch[i];
          if (!decltype(clean)::value && t == kInvalid) return;
          Floats4 a;
          std::memcpy(&a, base + points.st * static_cast<std::size_t>(i), sizeof a);
          using X = decltype(x);
          using Y = decltype(y);
          using Z = decltype(z);
          const Floats4 uv = __builtin_shufflevector(a, a, X::value, X::value, X::value, X::value) * cx +
                             __builtin_shufflevector(a, a, Y::value, Y::value, Y::value, Y::value) * cy +
                             __builtin_shufflevector(a, a, Z::value, Z::value, Z::value, Z::value) * cz;
          store(i, lane, t, uv * to_px * to_sub);
        };
        for_each_quartered(n, one, [&](std::uint32_t i, std::uint32_t lane) {
          if (scratch[i] != kInvalid) put(i, lane, scratch[i]);
        });
      };
      with_permutation(px, py, pz, [&](auto x, auto y, auto z) {
        if (all_valid) {
          each(std::true_type{}, x, y, z);
        } else {
          each(std::false_type{}, x, y, z);
        }
      });
      return;
    }
  }
  if (all_valid) {
    for_each_quartered(n, [&](std::uint32_t i, std::uint32_t lane) { put(i, lane, scratch[i]); });
    return;
  }
  for_each_quartered(n, [&](std::uint32_t i, std::uint32_t lane) {
    if (scratch[i] != kInvalid) put(i, lane, scratch[i]);
  });
}

// Tick mode: per bucket the sum of its ticks and the box of absolute pixels. A pixel is the high
// half of its sub-pixel tick (pixel_of), so the boxes are 16-bit minima and maxima over the records
// seen as eight 16-bit lanes (pminsw / pmaxsw on SSE2), of which the pixels' lanes are kept.
void LevelScanner::bucket_pixel_boxes() {
  typedef std::int16_t Shorts8 __attribute__((vector_size(16)));
  constexpr bool kLittle = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  constexpr int kPixelU = kLittle ? 3 : 2, kPixelV = kLittle ? 5 : 4;  // su's and sv's high halves
  static_assert(offsetof(SortedPoint, su) == 4 && offsetof(SortedPoint, sv) == 8, "su and sv lanes");
  const SortedPoint* const pts = pts_.data();
  for (std::uint32_t b = 0; b < nbuckets_; ++b) {
    Bucket& bk = buckets_[b];
    Shorts8 lo = {0x7FFF, 0x7FFF, 0x7FFF, 0x7FFF, 0x7FFF, 0x7FFF, 0x7FFF, 0x7FFF}, hi = -lo - 1;
    std::int64_t tick_sum = 0;
    for (std::uint32_t p = bk.begin, e = bk.begin + bk.count; p < e; ++p) {
      Shorts8 r;
      std::memcpy(&r, &pts[p], sizeof r);
      lo = r < lo ? r : lo;
      hi = r > hi ? r : hi;
      tick_sum += pts[p].tick;
    }
    bk.tick_sum = tick_sum;
    // An empty bucket keeps (32767, -32768), the pixels of INT32_MAX and INT32_MIN.
    bucket_slots_[b].box = PixelBox{lo[kPixelU], hi[kPixelU], lo[kPixelV], hi[kPixelV]};
  }
}

// Float mode: per bucket the sum of its ticks and the in-plane box (level image frames), from the
// sorted points, in input order, with the accumulators in registers.
void LevelScanner::bucket_sums_and_boxes() {
  const SortedPoint* const pts = pts_.data();
  for (std::uint32_t b = 0; b < nbuckets_; ++b) {
    Bucket& bk = buckets_[b];
    float umin = std::numeric_limits<float>::infinity(), umax = -umin, vmin = umin, vmax = -umin;
    std::int64_t tick_sum = 0;
    for (std::uint32_t p = bk.begin, e = bk.begin + bk.count; p < e; ++p) {
      const SortedPoint& q = pts[p];
      tick_sum += q.tick;
      umin = std::min(umin, q.u);
      umax = std::max(umax, q.u);
      vmin = std::min(vmin, q.v);
      vmax = std::max(vmax, q.v);
    }
    bk.tick_sum = tick_sum;
    bk.u_min = umin;
    bk.u_max = umax;
    bk.v_min = vmin;
    bk.v_max = vmax;
  }
}

LevelScanner::PointRange LevelScanner::window_range(std::int32_t lo, std::int32_t hi) const {
  lo = std::max(lo, 0);
  hi = std::min(hi, max_tick_);
  if (lo > hi) return PointRange{};
  const std::uint32_t bl = static_cast<std::uint32_t>(lo) >> bucket_shift_;
  const std::uint32_t bh = static_cast<std::uint32_t>(hi) >> bucket_shift_;
  const std::uint32_t end = buckets_[bh].begin + buckets_[bh].count;
  PointRange r{buckets_[bl].begin, end, lo, static_cast<std::uint32_t>(hi - lo), end, end};
  if (bl < bh) {  // the buckets between the two ends lie wholly inside the window
    r.inner_begin = buckets_[bl + 1].begin;
    r.inner_end = buckets_[bh].begin;
  }
  return r;
}

void LevelScanner::window_sum(std::int32_t lo, std::int32_t hi, std::uint32_t& count,
                              std::int64_t& sum) const {
  count = 0;
  sum = 0;
  lo = std::max(lo, 0);
  hi = std::min(hi, max_tick_);
  if (lo > hi) return;
  const std::uint32_t bl = static_cast<std::uint32_t>(lo) >> bucket_shift_;
  const std::uint32_t bh = static_cast<std::uint32_t>(hi) >> bucket_shift_;
  for (std::uint32_t b = bl; b <= bh; ++b) {
    if (b != bl && b != bh) {
      count += buckets_[b].count;
      sum += buckets_[b].tick_sum;
      continue;
    }
    const std::uint32_t p0 = buckets_[b].begin, p1 = p0 + buckets_[b].count;
    for (std::uint32_t p = p0; p < p1; ++p) {
      if (pts_[p].tick >= lo && pts_[p].tick <= hi) {
        ++count;
        sum += pts_[p].tick;
      }
    }
  }
}

bool LevelScanner::next_tick_after(std::int32_t t, std::int32_t& next) const {
  if (t >= max_tick_) return false;
  std::uint32_t b = static_cast<std::uint32_t>(std::max(t, 0)) >> bucket_shift_;
  std::int32_t best = std::numeric_limits<std::int32_t>::max();
  for (; b < nbuckets_; ++b) {
    const std::uint32_t p0 = buckets_[b].begin, p1 = p0 + buckets_[b].count;
    for (std::uint32_t p = p0; p < p1; ++p) {
      if (pts_[p].tick > t && pts_[p].tick < best) best = pts_[p].tick;
    }
    if (best != std::numeric_limits<std::int32_t>::max()) {
      next = best;
      return true;
    }
  }
  return false;
}

template <class F>
void LevelScanner::for_each_level_window(F&& f) const {
  const double step = kTicksPerLevelStep;
  const double range_ticks = static_cast<double>(params_.lvlRS) * step;
  double drl = 0;  // DRL in ticks
  while (drl <= max_tick_) {
    const auto a = static_cast<std::int32_t>(std::ceil(drl));
    const double drh = std::min(drl + range_ticks, static_cast<double>(max_tick_));
    const auto b = static_cast<std::int32_t>(std::floor(drh));
    std::uint32_t cnt = 0;
    std::int64_t sum = 0;
    window_sum(a, b, cnt, sum);
    if (cnt == 0) {  // empty window: move DRL to the next point beyond it
      std::int32_t next = 0;
      if (!next_tick_after(b, next)) return;
      drl = next;
      continue;
    }
    LevelWindow w;
    w.level_tick = static_cast<double>(sum) / cnt;  // Eq. 7, exact
    w.lo_tick = static_cast<std::int32_t>(std::ceil(w.level_tick - step));
    w.hi_tick = static_cast<std::int32_t>(std::floor(w.level_tick + step));
    if (!f(w)) return;
    drl = w.level_tick + step;  // Eq. 8
  }
}

Status LevelScanner::sweep() {
  if (npoints_ == 0) return Status::kOk;
  std::uint32_t level_index = 0;
  Status worst = Status::kOk;
  for_each_level_window([&](const LevelWindow& w) {
    if (level_index >= caps_.max_levels) {
      // Out of level capacity: everything from here on is counted as unscanned.
      std::uint32_t rest = 0;
      std::int64_t ignored = 0;
      window_sum(w.lo_tick, max_tick_, rest, ignored);
      summary_.points_unscanned += rest;
      worst = Status::kResourceExhausted;
      return false;
    }
    const Status s = scan_level(w, level_index);
    if (s != Status::kOk) worst = s;
    ++level_index;
    return true;
  });
  summary_.levels = level_index;
  return worst;
}

Status LevelScanner::levels_fit(const ScanParams& trial, bool& fit) {
  fit = false;
  if (tick_mode_ || !same_levels(trial) || validate(trial) != Status::kOk) return Status::kInvalidArgument;
  if (npoints_ == 0) {
    fit = true;
    return Status::kOk;
  }
  // level_frame reads the frame's parameters from params_: the trial's for the replay, then back.
  const ScanParams scanned = params_;
  params_ = trial;
  fit = true;
  std::uint32_t levels = 0;
  for_each_level_window([&](const LevelWindow& w) {
    LevelFrame f;
    if (levels++ >= caps_.max_levels) return false;  // scan() would stop here too
    fit = level_frame(w, f) == Status::kOk;
    return fit;
  });
  params_ = scanned;
  return Status::kOk;
}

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

Status LevelScanner::scan_level(const LevelWindow& w, std::uint32_t level_index) {
  LevelFrame f;
  if (level_frame(w, f) != Status::kOk) {
    std::uint32_t c = 0;
    std::int64_t ignored = 0;
    window_sum(w.lo_tick, w.hi_tick, c, ignored);
    summary_.points_unscanned += c;
    return Status::kResourceExhausted;
  }
  if (f.width == 0) return Status::kOk;
  std::uint32_t npts = 0;
  if (const Status b = build_level_image(w, f, npts); b != Status::kOk) {
    summary_.points_unscanned += npts;  // its holes overflowed the labelling: counted, not lost
    return b;
  }
  summary_.points_scanned += npts;
  const BitImage img(image_.data(), f.width, f.height);
  const Status ls = label_components(img, Span<Run>(runs_), Span<std::uint32_t>(parent_),
                                     Span<std::uint32_t>(row_first_run_),
                                     level_shapes(), labelling_);
  if (ls != Status::kOk) {
    summary_.points_unscanned += npts;
    return ls;
  }
  summary_.components += labelling_.components;

  // Candidates: components big enough in raster area to possibly pass the area minimum.
  const auto qd = static_cast<double>(params_.qD_m);
  const double px_area = qd * qd;
  std::uint32_t mode_used = 0;
  bool any = false;
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    const ComponentShape& sh = shapes_[c];
    Accum& a = accums_[c];
    a = Accum{};
    a.plane = -2;  // not a candidate
    if (static_cast<double>(sh.pixels) * px_area < 0.5 * static_cast<double>(params_.min_area_m2)) continue;
    const std::uint32_t need = (sh.max_x - sh.min_x + 1) + (sh.max_y - sh.min_y + 1);
    if (mode_used + need > mode_bins_.size()) {
      summary_.points_unscanned += 0;  // statistics would not fit: counted as a dropped plane
      ++summary_.planes_dropped;
      continue;
    }
    a.plane = -1;
    a.mode_u = mode_used;
    a.mode_v = mode_used + (sh.max_x - sh.min_x + 1);
    a.col_bin0 = a.mode_u - sh.min_x;  // modulo 2^32: col_bin0 + x = mode_u + (x - min_x)
    a.row_bin0 = a.mode_v - sh.min_y;
    std::fill(mode_bins_.begin() + mode_used, mode_bins_.begin() + mode_used + need, 0u);
    mode_used += need;
    a.min_k = std::numeric_limits<std::int32_t>::max();
    a.max_k = std::numeric_limits<std::int32_t>::min();
    a.min_uv[0] = a.min_uv[1] = std::numeric_limits<float>::infinity();
    a.max_uv[0] = a.max_uv[1] = -std::numeric_limits<float>::infinity();
    a.min_s[0] = a.min_s[1] = std::numeric_limits<std::int32_t>::max();
    a.max_s[0] = a.max_s[1] = std::numeric_limits<std::int32_t>::min();
    any = true;
  }
  if (!any) return Status::kOk;

  // Tick mode looks each point's component up in a label image painted from the runs (a byte a
  // pixel, small enough to stay in L1 for typical levels) when the scratch words hold one and
  // there are at most kMaxImageLabels candidates; otherwise in the runs, keeping the component
  // per point.
  const std::uint64_t scratch_bytes = scratch_.size() * sizeof(std::uint32_t);
  const std::uint64_t image_bytes = static_cast<std::uint64_t>(f.width) * f.height;
  label_image_ = tick_mode_ && image_bytes <= scratch_bytes;
  if (label_image_) label_image_ = paint_label_image(f);
  // After the image, when they fit, the accumulation leaves each window point's candidate number
  // (kNoImageLabel when it has none) for label_points.
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  point_labels_ = label_image_ && image_bytes + (range.end - range.begin) <= scratch_bytes;
  if (tick_mode_) {
    accumulate_ticks(w, f);
  } else {
    accumulate(w, f);
  }

  // Accept planes (area, points, std along the axis <= lvlS) into the table.
  bool accepted_any = false;
  float largest_m2 = 0;  // of this level's planes
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    Accum& a = accums_[c];
    if (a.plane == -2 || a.count == 0) {
      a.plane = -2;
      continue;
    }
    PlaneStats ps;
    finish_plane(a, shapes_[c], w, f, level_index, ps);
    const int ki = static_cast<int>(params_.axis);
    const bool accept = ps.area_m2 >= params_.min_area_m2 && a.count >= params_.min_points &&
                        ps.std_m[ki] <= params_.lvlS_m;
    if (!accept) {
      a.plane = -2;
      continue;
    }
    if (summary_.planes >= caps_.max_planes) {
      ++summary_.planes_dropped;
      a.plane = -2;
      continue;
    }
    ps.id = static_cast<std::uint16_t>(summary_.planes);
    a.plane = static_cast<std::int32_t>(ps.id);
    plane_windows_[summary_.planes] = w;
    planes_[summary_.planes++] = ps;
    accepted_any = true;
    largest_m2 = std::max(largest_m2, ps.area_m2);
  }
  if (accepted_any) keep_level(w, f, largest_m2);
  if (!accepted_any || !params_.label_points) return Status::kOk;
  label_points(w, f);
  return Status::kOk;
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

// Most squares of in-plane sub-pixel ticks a 64-bit partial sum can take without overflow. The
// bound is the window's largest |c - origin| in ticks, computed with the same double operations
// as the ticks themselves (so it is exact: truncation only shrinks them).
std::uint32_t LevelScanner::partial_sum_limit(const LevelWindow& w, const LevelFrame& f) const {
  const std::int32_t lo = std::max(w.lo_tick, 0), hi = std::min(w.hi_tick, max_tick_);
  const double sub = kSubPixelTicks / static_cast<double>(params_.qD_m);
  const auto u0 = static_cast<double>(f.u0), v0 = static_cast<double>(f.v0);
  double reach = 1;
  for (std::uint32_t b = static_cast<std::uint32_t>(lo) >> bucket_shift_;
       b <= (static_cast<std::uint32_t>(hi) >> bucket_shift_); ++b) {
    const Bucket& bk = buckets_[b];
    if (bk.count == 0) continue;
    reach = std::max({reach, std::fabs((static_cast<double>(bk.u_min) - u0) * sub),
                      std::fabs((static_cast<double>(bk.u_max) - u0) * sub),
                      std::fabs((static_cast<double>(bk.v_min) - v0) * sub),
                      std::fabs((static_cast<double>(bk.v_max) - v0) * sub)});
  }
  const double limit = 0.99 * 18446744073709551615.0 / (reach * reach);  // 1 % for rounding
  return static_cast<std::uint32_t>(std::clamp(limit, 1.0, 1073741824.0));
}

/// Sums over consecutive points of one component, in registers; added to the component's 128-bit
/// totals when the component changes or the 64-bit square sums could overflow.
struct LevelScanner::PartialSums {
  std::uint32_t count = 0;
  std::int64_t sum_k = 0, sum_u = 0, sum_v = 0;
  std::uint64_t sq_k = 0, sq_u = 0, sq_v = 0;
  std::int32_t min_k = std::numeric_limits<std::int32_t>::max();
  std::int32_t max_k = std::numeric_limits<std::int32_t>::min();
  float min_u = std::numeric_limits<float>::infinity(), max_u = -min_u;
  float min_v = min_u, max_v = -min_u;
};

// Min/max merge so that the first of equal values (+0 and -0) wins, as in one sequential pass.
// `part` is taken by value so that the caller's copy never has its address taken and can live in
// registers.
void LevelScanner::add_partial(Accum& a, PartialSums part) {
  a.count += part.count;
  a.sum[0] += part.sum_k;
  a.sum[1] += part.sum_u;
  a.sum[2] += part.sum_v;
  a.sq[0] += part.sq_k;
  a.sq[1] += part.sq_u;
  a.sq[2] += part.sq_v;
  a.min_k = std::min(a.min_k, part.min_k);
  a.max_k = std::max(a.max_k, part.max_k);
  a.min_uv[0] = std::min(a.min_uv[0], part.min_u);
  a.max_uv[0] = std::max(a.max_uv[0], part.max_u);
  a.min_uv[1] = std::min(a.min_uv[1], part.min_v);
  a.max_uv[1] = std::max(a.max_uv[1], part.max_v);
}

// Per word of the level image (frame f) the first run of its row that reaches into it, in the
// union-find words (idle once the level is labelled; an image has fewer words than a labelling
// has runs but for the tiniest capacities, which keep the search). The runs are in raster order
// and maximal, so a set pixel's run is the word's first or one of the few after it.
LevelScanner::RunIndex LevelScanner::index_runs(const LevelFrame& f) {
  const std::size_t stride = BitImage::words_for(f.width, 1);
  if (BitImage::words_for(f.width, f.height) > parent_.size()) return RunIndex{};
  std::uint32_t* const first = parent_.data();
  const Run* const runs = runs_.data();
  std::uint32_t row = kNoRow, next = 0;  // next: the first word of `row` no run has reached yet
  for (std::uint32_t r = 0; r < labelling_.runs; ++r) {
    const Run& run = runs[r];
    if (run.row != row) {
      row = run.row;
      next = 0;
    }
    std::uint32_t* const words = first + std::size_t{run.row} * stride;
    const std::uint32_t last = (run.end - 1u) >> 6;
    for (std::uint32_t j = std::max(next, std::uint32_t{run.begin} >> 6); j <= last; ++j) words[j] = r;
    next = last + 1;
  }
  return RunIndex{image_.data(), first, runs, stride};
}

// The run of the level image holding pixel (x, y); false when the pixel is unset.
inline bool LevelScanner::find_run(const RunIndex& index, std::uint32_t x, std::uint32_t y, std::uint32_t height,
                            Run& run) const {
  if (index.first != nullptr) {
    const std::size_t word = y * index.stride + (x >> 6);
    if (((index.words[word] >> (x & 63u)) & 1u) == 0) return false;
    auto i = index.first[word];
    while (index.runs[i].end <= x) ++i;  // within the row: it holds the set pixel x
    run = index.runs[i];
    return true;
  }
  const Span<const Run> runs(runs_.data(), labelling_.runs);
  const Span<const std::uint32_t> rows(row_first_run_.data(), height + 1u);
  const std::int32_t r = run_at(runs, rows, x, y);
  if (r < 0) return false;
  run = runs[static_cast<std::uint32_t>(r)];
  return true;
}

// When the level has exactly one candidate component: the image of its pixels (the level image
// itself when it is the only component, else painted into the idle morphology scratch words), and
// the component in `only`. Null otherwise.
const std::uint64_t* LevelScanner::single_candidate_mask(const LevelFrame& f, std::uint32_t& only) {
  only = kInvalid;
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    if (accums_[c].plane == -2) continue;
    if (only != kInvalid) return nullptr;
    only = c;
  }
  if (only == kInvalid) return nullptr;
  if (labelling_.components == 1) return image_.data();
  const BitImage mask(image_scratch_.data(), f.width, f.height);
  mask.clear();
  for (std::uint32_t r = 0; r < labelling_.runs; ++r) {
    const Run& run = runs_[r];
    if (run.label == only) mask.set_span(run.begin, run.end - 1u, run.row);
  }
  return mask.row(0);
}

// Exact sums per candidate component over the level's points; each point's component (or
// kInvalid) goes to scratch_ for labelling. With one candidate a point's pixel in its mask says
// whether it counts, without a run lookup (a chain of dependent loads a point).
void LevelScanner::accumulate(const LevelWindow& w, const LevelFrame& f) {
  const std::int32_t base = std::max(w.lo_tick, 0);
  const double sub = kSubPixelTicks / static_cast<double>(params_.qD_m);
  const auto u0 = static_cast<double>(f.u0), v0 = static_cast<double>(f.v0);
  const std::uint32_t limit = partial_sum_limit(w, f);
  std::uint32_t* const bins = mode_bins_.data();
  std::uint32_t* const component = scratch_.data();
  Accum* const accums = accums_.data();
  const SortedPoint* const pts = pts_.data();
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  Accum* cur = nullptr;  // the component `part` belongs to
  PartialSums part;
  auto add_point = [&](const SortedPoint& q, std::uint32_t x, std::uint32_t y) {
    const std::int32_t tk = q.tick - base;  // >= 0: the window starts at base or later
    const auto su = static_cast<std::int64_t>((static_cast<double>(q.u) - u0) * sub);
    const auto sv = static_cast<std::int64_t>((static_cast<double>(q.v) - v0) * sub);
    ++part.count;
    part.sum_k += tk;
    part.sum_u += su;
    part.sum_v += sv;
    part.sq_k += static_cast<std::uint64_t>(static_cast<std::int64_t>(tk) * tk);
    part.sq_u += static_cast<std::uint64_t>(su) * static_cast<std::uint64_t>(su);  // = su^2 mod 2^64
    part.sq_v += static_cast<std::uint64_t>(sv) * static_cast<std::uint64_t>(sv);
    part.min_k = std::min(part.min_k, q.tick);
    part.max_k = std::max(part.max_k, q.tick);
    part.min_u = std::min(part.min_u, q.u);
    part.max_u = std::max(part.max_u, q.u);
    part.min_v = std::min(part.min_v, q.v);
    part.max_v = std::max(part.max_v, q.v);
    ++cur->k_bins[std::min(static_cast<std::uint32_t>(tk) / kModeBinTicks, kAxisModeBins - 1)];
    ++bins[cur->col_bin0 + x];
    ++bins[cur->row_bin0 + y];
  };
  std::uint32_t only = kInvalid;
  if (const std::uint64_t* const mask = single_candidate_mask(f, only); mask != nullptr) {
    const std::size_t stride = BitImage::words_for(f.width, 1);
    cur = &accums[only];
    for (std::uint32_t p = range.begin; p < range.end; ++p) {
      const SortedPoint q = pts[p];
      if (!range.contains(q.tick)) continue;
      const std::uint32_t pix = component[p];
      const std::uint32_t x = pix & 0xFFFFu, y = pix >> 16;
      if (((mask[y * stride + (x >> 6)] >> (x & 63u)) & 1u) == 0) {  // unset, or another component's
        component[p] = kInvalid;
        continue;
      }
      component[p] = only;
      if (part.count == limit) {
        add_partial(*cur, part);
        part = PartialSums{};
      }
      add_point(q, x, y);
    }
    add_partial(*cur, part);
    return;
  }
  const RunIndex index = index_runs(f);
  // Points of a bucket come in input order, which for a scanner is scan order: most points fall
  // in the pixel run of the point before, so without the index the last run found is tried
  // first (with it, a lookup costs less than the test's mispredictions).
  Run run{};
  run.row = kNoRow;
  Accum* run_accum = nullptr;  // null when the run's component is not a candidate
  for (std::uint32_t p = range.begin; p < range.end; ++p) {
    const SortedPoint q = pts[p];
    if (!range.contains(q.tick)) continue;
    const std::uint32_t pix = component[p];
    const std::uint32_t x = pix & 0xFFFFu, y = pix >> 16;
    if (index.first != nullptr || y != run.row || x < run.begin || x >= run.end) {
      if (!find_run(index, x, y, f.height, run)) {  // unset pixel (morphology removed it)
        run.row = kNoRow;
        component[p] = kInvalid;
        continue;
      }
      run_accum = accums[run.label].plane == -2 ? nullptr : &accums[run.label];
    }
    if (run_accum == nullptr) {
      component[p] = kInvalid;
      continue;
    }
    component[p] = run.label;
    if (run_accum != cur || part.count == limit) {
      if (cur != nullptr) add_partial(*cur, part);
      part = PartialSums{};
      cur = run_accum;
    }
    add_point(q, x, y);
  }
  if (cur != nullptr) add_partial(*cur, part);
}

/// Tick mode's partial sums: every value is a non-negative integer from the frame's corner (k
/// from the window's base).
struct LevelScanner::PartialTicks {
  std::uint32_t count = 0;
  std::uint64_t sum_k = 0, sum_u = 0, sum_v = 0;
  std::uint64_t sq_k = 0, sq_u = 0, sq_v = 0;
  /// Lanes (k, u, v, unused): every value is in [0, 2^31), so signed lanes order them.
  Lanes4 lo = {0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF};
  Lanes4 hi = {0, 0, 0, 0};
};

void LevelScanner::add_partial_ticks(Accum& a, std::int32_t base, PartialTicks part) {
  a.count += part.count;
  a.sum[0] += static_cast<std::int64_t>(part.sum_k);
  a.sum[1] += static_cast<std::int64_t>(part.sum_u);
  a.sum[2] += static_cast<std::int64_t>(part.sum_v);
  a.sq[0] += part.sq_k;
  a.sq[1] += part.sq_u;
  a.sq[2] += part.sq_v;
  // part holds at least one point; its values are below 2^31.
  a.min_k = std::min(a.min_k, base + part.lo[0]);
  a.max_k = std::max(a.max_k, base + part.hi[0]);
  a.min_s[0] = std::min(a.min_s[0], part.lo[1]);
  a.max_s[0] = std::max(a.max_s[0], part.hi[1]);
  a.min_s[1] = std::min(a.min_s[1], part.lo[2]);
  a.max_s[1] = std::max(a.max_s[1], part.hi[2]);
}

// Tick mode: a frame-relative sub-pixel tick is below side * 2^16 <= 2^31, so this many squares
// (at least 4) fit a 64-bit sum.
std::uint32_t LevelScanner::partial_tick_limit(const LevelFrame& f) {
  const double reach = static_cast<double>(std::max(f.width, f.height)) * kSubPixelTicks;
  const double limit = 0.99 * 18446744073709551615.0 / (reach * reach);
  return static_cast<std::uint32_t>(std::clamp(limit, 1.0, 1073741824.0));
}

// accumulate() in tick mode: the pixel and the sub-pixel position come from the point's ticks,
// so the loop is integer work only.
void LevelScanner::accumulate_ticks(const LevelWindow& w, const LevelFrame& f) {
  if (label_image_) {
    accumulate_ticks_by_image(w, f);
    return;
  }
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  const std::int32_t base = range.lo;  // max(w.lo_tick, 0)
  const auto su0 = static_cast<std::uint32_t>(f.grid_u * kSubPixelTicks);  // modulo 2^32
  const auto sv0 = static_cast<std::uint32_t>(f.grid_v * kSubPixelTicks);
  const std::uint32_t limit = partial_tick_limit(f);
  std::uint32_t* const bins = mode_bins_.data();
  std::uint32_t* const component = scratch_.data();
  Accum* const accums = accums_.data();
  const SortedPoint* const pts = pts_.data();
  const RunIndex index = index_runs(f);
  // Points of a bucket come in input order, which for a scanner is scan order: most points fall
  // in the pixel run of the point before, so the last run found is tried first.
  Run run{};
  run.row = kNoRow;
  std::uint32_t label = kInvalid;  // the run's component, kInvalid when it is not a candidate
  std::uint32_t cur = kInvalid;    // the component `part` belongs to
  std::uint32_t* k_bins = nullptr;
  std::uint32_t col_base = 0, row_base = 0;  // mode_bins_[col_base + x], x in the frame
  static_assert(sizeof(SortedPoint) == sizeof(ULanes4) && offsetof(SortedPoint, su) == 4 &&
                    offsetof(SortedPoint, sv) == 8,
                "a sorted point loads as the lanes (tick, su, sv, index)");
  const ULanes4 origin = {static_cast<std::uint32_t>(base), su0, sv0, 0};
  PartialTicks part;
  for (std::uint32_t p = range.begin; p < range.end; ++p) {
    const SortedPoint q = pts[p];
    // Window- and frame-relative values, all in [0, 2^31) for the window's points (modulo-2^32
    // differences are exact); the pixel is then the sub-pixel tick's high half.
    const auto tk = static_cast<std::uint32_t>(q.tick - base);
    if (tk > range.span) continue;
    const std::uint32_t su = static_cast<std::uint32_t>(q.su) - su0;
    const std::uint32_t sv = static_cast<std::uint32_t>(q.sv) - sv0;
    const std::uint32_t x = su >> 16, y = sv >> 16;
    if (y != run.row || x < run.begin || x >= run.end) {
      if (!find_run(index, x, y, f.height, run)) {  // unset pixel (morphology removed it)
        run.row = kNoRow;
        component[p] = kInvalid;
        continue;
      }
      label = accums[run.label].plane == -2 ? kInvalid : static_cast<std::uint32_t>(run.label);
    }
    component[p] = label;
    if (label == kInvalid) continue;
    if (label != cur || part.count == limit) {
      if (cur != kInvalid) add_partial_ticks(accums[cur], base, part);
      part = PartialTicks{};
      cur = label;
      k_bins = accums[cur].k_bins;
      col_base = accums[cur].col_bin0;
      row_base = accums[cur].row_bin0;
    }
    ++part.count;
    part.sum_k += tk;
    part.sum_u += su;
    part.sum_v += sv;
    part.sq_k += std::uint64_t{tk} * tk;
    part.sq_u += std::uint64_t{su} * su;
    part.sq_v += std::uint64_t{sv} * sv;
    ULanes4 lanes;
    std::memcpy(&lanes, &q, sizeof lanes);
    lanes -= origin;  // (tk, su, sv, index), modulo 2^32
    Lanes4 d;
    std::memcpy(&d, &lanes, sizeof d);
    part.lo = lanes_min(part.lo, d);
    part.hi = lanes_max(part.hi, d);
    ++k_bins[tk / kModeBinTicks];  // tk <= span <= 2 kTicksPerLevelStep: bin <= 16
    ++bins[col_base + x];
    ++bins[row_base + y];
  }
  if (cur != kInvalid) add_partial_ticks(accums[cur], base, part);
}

namespace {

typedef std::uint64_t U64x2 __attribute__((vector_size(16)));

/// Lanes 0 and 2 squared as 64-bit lanes (one pmuludq on x86-64).
inline U64x2 square_even(ULanes4 a) {
#if defined(__SSE2__)
  typedef int I4 __attribute__((vector_size(16)));
  I4 ai;
  std::memcpy(&ai, &a, sizeof ai);
  return reinterpret_cast<U64x2>(__builtin_ia32_pmuludq128(ai, ai));
#else
  return U64x2{std::uint64_t{a[0]} * a[0], std::uint64_t{a[2]} * a[2]};
#endif
}

/// A lane below 0x7F800000 - 2^23, plus 2^23 (kLeastNormalBits), is the bits of a normal, finite,
/// positive float, and such floats order as their bits do: their float minimum and maximum
/// (whatever the MXCSR's denormal modes) are the integers'. In accumulate_ticks_by_image a lane
/// is a frame-relative sub-pixel tick (below max(width, height) * 2^16), a tick from the window's
/// base (below 2^14) or an index (below 2^22): frames up to kFloatOrderMaxSide qualify.
constexpr std::uint32_t kLeastNormalBits = 0x00800000u, kGreatestFiniteBits = 0x7F7FFFFFu;
constexpr std::uint32_t kFloatOrderMaxSide = (0x7F800000u - kLeastNormalBits) / kSubPixelTicks;
inline Floats4 float_bits(ULanes4 a) {
  Floats4 f;
  std::memcpy(&f, &a, sizeof f);
  return f;
}
inline Lanes4 int_bits(Floats4 a) {
  Lanes4 i;
  std::memcpy(&i, &a, sizeof i);
  return i;
}

}  // namespace

// accumulate_ticks() with components from the label image: no run state, and the sums and squares
// of (tk, su, sv) in vector lanes, so that the loop's running values all stay in registers.
void LevelScanner::accumulate_ticks_by_image(const LevelWindow& w, const LevelFrame& f) {
  if (std::max(f.width, f.height) > kFloatOrderMaxSide) {
    if (point_labels_) {
      accumulate_ticks_by_image<true, false>(w, f);
    } else {
      accumulate_ticks_by_image<false, false>(w, f);
    }
  } else if (point_labels_) {
    accumulate_ticks_by_image<true, true>(w, f);
  } else {
    accumulate_ticks_by_image<false, true>(w, f);
  }
}

template <bool kPointLabels, bool kFloatOrder>
void LevelScanner::accumulate_ticks_by_image(const LevelWindow& w, const LevelFrame& f) {
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  const std::int32_t base = range.lo;
  const auto su0 = static_cast<std::uint32_t>(f.grid_u * kSubPixelTicks);  // modulo 2^32
  const auto sv0 = static_cast<std::uint32_t>(f.grid_v * kSubPixelTicks);
  // The sums of (tk, su, sv) run in 32-bit lanes: a value is below max(width, height) * 2^16
  // (tk <= 2 kTicksPerLevelStep is less), so this many fit before a partial must be flushed.
  const std::uint32_t lane_limit = static_cast<std::uint32_t>(
      0xFFFFFFFFu / (std::uint64_t{std::max(f.width, f.height)} * kSubPixelTicks));
  const std::uint32_t limit = std::max(1u, std::min(partial_tick_limit(f), lane_limit));
  std::uint32_t* const bins = mode_bins_.data();
  Accum* const accums = accums_.data();
  const SortedPoint* const pts = pts_.data();
  auto* const label_image = reinterpret_cast<unsigned char*>(scratch_.data());
  const std::size_t width = f.width;
  // Window point p's candidate number goes to point_labels[p - range.begin].
  unsigned char* const point_labels = label_image + width * f.height;
  const ULanes4 origin = {static_cast<std::uint32_t>(base), su0, sv0, 0};
  // cur: the candidate number the partial sums belong to. Their point count is not kept: each
  // point adds one to a k bin of its candidate, whose count is the sum of those bins.
  std::uint32_t cur = kNoImageLabel;
  std::uint32_t* k_bins = nullptr;
  // The addresses of mode_bins_[col_bin0] and [row_bin0], bin "0" of the candidate's columns and
  // rows: frame column x counts in the word at col0 + 4 x, one addressing mode and no add a point.
  // Integers, not pointers: for a component right of the frame's first column bin 0 lies before
  // its bins (possibly before mode_bins_); every bin a point counts in is one of its own.
  std::uintptr_t col0 = 0, row0 = 0;
  auto bin_address = [bins](std::uint32_t bin0) {  // bin0 is an index modulo 2^32
    const auto offset = static_cast<std::intptr_t>(static_cast<std::int32_t>(bin0)) * 4;
    return reinterpret_cast<std::uintptr_t>(bins) + static_cast<std::uintptr_t>(offset);
  };
  auto count_in = [](std::uintptr_t bin0, std::uint32_t i) {
    // NOLINTNEXTLINE(performance-no-int-to-ptr): an element of mode_bins_ (see col0)
    ++*reinterpret_cast<std::uint32_t*>(bin0 + std::uintptr_t{i} * sizeof(std::uint32_t));
  };
  // Lanes (tk, su, sv, index - 0): the index lane's sums and squares are never read.
  ULanes4 sum = {0, 0, 0, 0};
  U64x2 sq_kv = {0, 0}, sq_u = {0, 0};
  Lanes4 lo = {0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF}, hi = {0, 0, 0, 0};
  // kFloatOrder: the extremes of d + 2^23 seen as floats (see kFloatOrderMaxSide), one minps and
  // one maxps a point instead of SSE2's four operations each.
  constexpr std::uint32_t kLeast = kLeastNormalBits, kGreatest = kGreatestFiniteBits;
  const ULanes4 to_normal = {kLeast, kLeast, kLeast, kLeast};
  const Floats4 greatest = float_bits(ULanes4{kGreatest, kGreatest, kGreatest, kGreatest});
  Floats4 lo_f = greatest, hi_f = float_bits(to_normal);
  auto restart = [&] {
    sum = ULanes4{0, 0, 0, 0};
    sq_kv = sq_u = U64x2{0, 0};
    lo = Lanes4{0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF, 0x7FFFFFFF};
    hi = Lanes4{0, 0, 0, 0};
    lo_f = greatest;
    hi_f = float_bits(to_normal);
  };
  // The partial sums hold a point when the least tk (lane 0, below 2^14) is not the initial value.
  auto holds_points = [&] { return kFloatOrder ? lo_f[0] != greatest[0] : lo[0] != 0x7FFFFFFF; };
  auto flush = [&] {  // adds the partial sums (of at least one point) to candidate cur's
    if (kFloatOrder) {
      lo = int_bits(lo_f) - Lanes4{kLeast, kLeast, kLeast, kLeast};
      hi = int_bits(hi_f) - Lanes4{kLeast, kLeast, kLeast, kLeast};
    }
    PartialTicks part;
    part.count = 0;  // see cur
    part.sum_k = sum[0];
    part.sum_u = sum[1];
    part.sum_v = sum[2];
    part.sq_k = sq_kv[0];
    part.sq_v = sq_kv[1];
    part.sq_u = sq_u[0];
    part.lo = lo;
    part.hi = hi;
    add_partial_ticks(accums[image_labels_[cur]], base, part);
    restart();
  };
  typedef std::uint16_t UShorts8 __attribute__((vector_size(16)));
  constexpr bool kLittle = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;
  constexpr int kPixelU = kLittle ? 3 : 2, kPixelV = kLittle ? 5 : 4;  // su's and sv's high halves
  // Point q's candidate number goes to *out.
  auto one = [&](const SortedPoint* q, unsigned char* out, auto checked) {
    ULanes4 d;
    std::memcpy(&d, q, sizeof d);
    d -= origin;  // (tk, su, sv, index): window- and frame-relative, in [0, 2^31) (modulo 2^32)
    const std::uint32_t tk = d[0];
    if (decltype(checked)::value && tk > range.span) {
      if (kPointLabels) *out = kNoImageLabel;
      return;
    }
    // The pixel is the high half of a frame-relative sub-pixel tick (one pextrw each).
    UShorts8 halves;
    std::memcpy(&halves, &d, sizeof halves);
    const std::uint32_t x = halves[kPixelU], y = halves[kPixelV];
    // NOLINTNEXTLINE(clang-analyzer-core.NullDereference): scratch_ has max_points >= 1 words
    const std::uint32_t label = label_image[y * width + x];
    if (kPointLabels) *out = static_cast<unsigned char>(label);
    if (label == kNoImageLabel) return;
    if (label != cur) {
      if (holds_points()) flush();
      cur = label;
      Accum& a = accums[image_labels_[cur]];
      k_bins = a.k_bins;
      col0 = bin_address(a.col_bin0);  // mode_u - min_x, modulo 2^32
      row0 = bin_address(a.row_bin0);
    }
    sum += d;
    sq_kv += square_even(d);
    sq_u += square_even(__builtin_shufflevector(d, d, 1, 3, 3, 3));
    if (kFloatOrder) {
      const Floats4 o = float_bits(d + to_normal);
      lo_f = lanes_min(lo_f, o);  // (this operand order: one minps into lo_f)
      hi_f = lanes_max(hi_f, o);
    } else {
      Lanes4 sd;
      std::memcpy(&sd, &d, sizeof sd);
      lo = lanes_min(lo, sd);
      hi = lanes_max(hi, sd);
    }
    ++k_bins[tk / kModeBinTicks];  // tk <= span <= 2 kTicksPerLevelStep: bin <= 16
    count_in(col0, x);
    count_in(row0, y);
  };
  // Each segment in chunks of at most `limit` points, the partial sums flushed after each: the
  // loop then tests no count against the limit.
  // The window backwards: plot_tick_points has just read it forwards, so its last points are the
  // ones still in the cache (and label_points, forwards again, finds its first ones there).
  auto segment = [&](std::uint32_t b, std::uint32_t e, auto checked) {
    while (b < e) {
      const std::uint32_t chunk_begin = e - b > limit ? e - limit : b;
      unsigned char* out = kPointLabels ? point_labels + (e - range.begin) : nullptr;
      for (const SortedPoint *q = pts + e, *qb = pts + chunk_begin; q != qb;) {
        --q;
        if (kPointLabels) --out;
        one(q, out, checked);
      }
      if (holds_points()) flush();
      e = chunk_begin;
    }
  };
  segment(range.inner_end, range.end, std::true_type{});
  segment(range.inner_begin, range.inner_end, std::false_type{});
  segment(range.begin, range.inner_begin, std::true_type{});
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    Accum& a = accums[c];
    if (a.plane == -2) continue;
    for (const std::uint32_t k : a.k_bins) a.count += k;
  }
}

// Eq. 10: a point keeps the label of the largest plane it was part of.
void LevelScanner::label_points(const LevelWindow& w, const LevelFrame& f) {
  if (label_image_) {
    label_points_by_image(w, f);
  } else {
    label_points_by_runs(w);
  }
  labelled_hi_tick_ = std::max(labelled_hi_tick_, w.hi_tick);
}

std::uint32_t LevelScanner::first_unlabelled(const PointRange& range) const {
  if (labelled_hi_tick_ < 0) return range.begin;
  const std::uint32_t b = static_cast<std::uint32_t>(std::min(labelled_hi_tick_, max_tick_)) >> bucket_shift_;
  return std::clamp(buckets_[b + 1].begin, range.begin, range.end);
}

// label_points() with each point's component from the runs (kept per point by the accumulation).
void LevelScanner::label_points_by_runs(const LevelWindow& w) {
  const Accum* const accums = accums_.data();
  const std::uint32_t* const component = scratch_.data();
  std::int16_t* const labels = labels_.data();
  const PlaneStats* const planes = planes_.data();
  const SortedPoint* const pts = pts_.data();
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  // Consecutive points mostly share a component: its plane and area are looked up once a run.
  std::uint32_t last = kInvalid;
  std::int16_t id = kNoLabel;
  float area = 0;
  // A point beyond every window labelled so far has no label yet: its plane's id is stored unread.
  const std::uint32_t fresh = first_unlabelled(range);
  std::uint32_t labelled = 0;  // in a register, not the member's memory
  for (std::uint32_t p = range.begin; p < range.end; ++p) {
    const SortedPoint& q = pts[p];
    if (!range.contains(q.tick)) continue;
    const std::uint32_t c = component[p];
    if (c == kInvalid) continue;
    if (c != last) {
      last = c;
      id = accums[c].plane < 0 ? kNoLabel : static_cast<std::int16_t>(accums[c].plane);
      area = id == kNoLabel ? 0.0f : planes[static_cast<std::size_t>(id)].area_m2;
    }
    if (id == kNoLabel) continue;
    std::int16_t& lab = labels[q.index];
    if (p >= fresh) {
      lab = id;
      ++labelled;
      continue;
    }
    labelled += lab == kNoLabel ? 1u : 0u;
    if (lab == kNoLabel || planes[static_cast<std::size_t>(lab)].area_m2 < area) lab = id;
  }
  labelled_ += labelled;
}

// label_points() with each point's component from the label image.
void LevelScanner::label_points_by_image(const LevelWindow& w, const LevelFrame& f) {
  const Accum* const accums = accums_.data();
  const auto* const label_image = reinterpret_cast<const unsigned char*>(scratch_.data());
  const std::size_t width = f.width;
  std::int16_t* const labels = labels_.data();
  const PlaneStats* const planes = planes_.data();
  const SortedPoint* const pts = pts_.data();
  const PointRange range = window_range(w.lo_tick, w.hi_tick);
  const auto su0 = static_cast<std::uint32_t>(f.grid_u * kSubPixelTicks);  // modulo 2^32
  const auto sv0 = static_cast<std::uint32_t>(f.grid_v * kSubPixelTicks);
  // Per candidate number its plane (kNoLabel when it is none, as for kNoImageLabel) and area, so
  // that a point's label is two lookups and no branch.
  std::int16_t ids[kMaxImageLabels + 1];
  float areas[kMaxImageLabels + 1];
  std::fill(ids, ids + kMaxImageLabels + 1, kNoLabel);
  std::fill(areas, areas + kMaxImageLabels + 1, 0.0f);
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    const Accum& a = accums[c];
    if (a.plane < 0) continue;  // (every plane is a candidate, numbered by paint_label_image)
    ids[a.image_label] = static_cast<std::int16_t>(a.plane);
    areas[a.image_label] = planes[static_cast<std::size_t>(a.plane)].area_m2;
  }
  const unsigned char* const point_labels = point_labels_ ? label_image + width * f.height : nullptr;
  auto number_of = [&](std::uint32_t p) -> std::uint32_t {
    if (point_labels != nullptr) return point_labels[p - range.begin];  // as the accumulation found it
    const SortedPoint& q = pts[p];
    if (!range.contains(q.tick)) return kNoImageLabel;
    const std::uint32_t x = (static_cast<std::uint32_t>(q.su) - su0) >> 16;
    const std::uint32_t y = (static_cast<std::uint32_t>(q.sv) - sv0) >> 16;
    return label_image[y * width + x];
  };
  // A point beyond every window labelled so far has no label yet: its own (kNoLabel too) is
  // stored unread.
  const std::uint32_t fresh = first_unlabelled(range);
  std::uint32_t labelled = 0;
  for (std::uint32_t p = range.begin; p < fresh; ++p) {
    const std::uint32_t c = number_of(p);
    const std::int16_t id = ids[c];
    if (id == kNoLabel) continue;
    std::int16_t& lab = labels[pts[p].index];
    labelled += lab == kNoLabel ? 1u : 0u;
    if (lab == kNoLabel || planes[static_cast<std::size_t>(lab)].area_m2 < areas[c]) lab = id;
  }
  if (point_labels != nullptr) {
    const SortedPoint* const window = pts + range.begin;
    for (std::uint32_t i = fresh - range.begin; i < range.end - range.begin; ++i) {
      const std::int16_t id = ids[point_labels[i]];
      labels[window[i].index] = id;
      labelled += id >= 0 ? 1u : 0u;
    }
  } else {
    for (std::uint32_t p = fresh; p < range.end; ++p) {
      const std::int16_t id = ids[number_of(p)];
      labels[pts[p].index] = id;
      labelled += id >= 0 ? 1u : 0u;
    }
  }
  labelled_ += labelled;
}

void LevelScanner::finish_plane(const Accum& a, const ComponentShape& sh, const LevelWindow& w,
                                const LevelFrame& f, std::uint32_t level_index,
                                PlaneStats& ps) const {
  const double n = a.count;
  const auto qd = static_cast<double>(params_.qD_m);
  const double base = std::max(w.lo_tick, 0);
  const double sub_m = qd / kSubPixelTicks;
  // Exact integer variance: (n * sum(x^2) - sum(x)^2) / n^2.
  auto var_of = [&](int i) {
    const Int128 num = static_cast<Int128>(a.count) * static_cast<Int128>(a.sq[i]) -
                       static_cast<Int128>(a.sum[i]) * a.sum[i];
    return static_cast<double>(num) / (n * n);
  };
  const double mk = static_cast<double>(a.sum[0]) / n;
  const double mu = static_cast<double>(a.sum[1]) / n;
  const double mv = static_cast<double>(a.sum[2]) / n;
  Eigen::Vector3f mean, var, mode, bmin, bmax;
  const int ki = static_cast<int>(params_.axis), ui = static_cast<int>(ua_), vi = static_cast<int>(va_);
  mean[ki] = to_axis_m(base + mk);
  if (tick_mode_) {
    // Ticks of 1 / (2^16 fl(1 / qD)) metres from the frame's corner, grid cell (grid_u, grid_v).
    const double tick_uv_m = 1.0 / (static_cast<double>(inv_q_) * kSubPixelTicks);
    const auto su0 = static_cast<double>(f.grid_u * kSubPixelTicks);
    const auto sv0 = static_cast<double>(f.grid_v * kSubPixelTicks);
    mean[ui] = static_cast<float>((su0 + mu + 0.5) * tick_uv_m);
    mean[vi] = static_cast<float>((sv0 + mv + 0.5) * tick_uv_m);
    var[ui] = static_cast<float>(var_of(1) * tick_uv_m * tick_uv_m);
    var[vi] = static_cast<float>(var_of(2) * tick_uv_m * tick_uv_m);
    // The box of the ticks' cells: it holds every point to within one tick or one float ulp.
    bmin[ui] = static_cast<float>((su0 + a.min_s[0]) * tick_uv_m);
    bmax[ui] = static_cast<float>((su0 + a.max_s[0] + 1) * tick_uv_m);
    bmin[vi] = static_cast<float>((sv0 + a.min_s[1]) * tick_uv_m);
    bmax[vi] = static_cast<float>((sv0 + a.max_s[1] + 1) * tick_uv_m);
  } else {
    mean[ui] = static_cast<float>(static_cast<double>(f.u0) + (mu + 0.5) * sub_m);
    mean[vi] = static_cast<float>(static_cast<double>(f.v0) + (mv + 0.5) * sub_m);
    var[ui] = static_cast<float>(var_of(1) * sub_m * sub_m);
    var[vi] = static_cast<float>(var_of(2) * sub_m * sub_m);
    bmin[ui] = a.min_uv[0];
    bmax[ui] = a.max_uv[0];
    bmin[vi] = a.min_uv[1];
    bmax[vi] = a.max_uv[1];
  }
  var[ki] = static_cast<float>(var_of(0) * tick_m_ * tick_m_);
  // Modes: centre of the most populated bin (lvlS/8 along the axis, one pixel in the image);
  // ties go to the lowest bin.
  std::uint32_t kb = 0;
  for (std::uint32_t i = 1; i < kAxisModeBins; ++i) {
    if (a.k_bins[i] > a.k_bins[kb]) kb = i;
  }
  mode[ki] = to_axis_m(base + (kb + 0.5) * kModeBinTicks - 0.5);
  auto best_bin = [&](std::uint32_t off, std::uint32_t len) {
    std::uint32_t best = 0;
    for (std::uint32_t i = 1; i < len; ++i) {
      if (mode_bins_[off + i] > mode_bins_[off + best]) best = i;
    }
    return best;
  };
  const std::uint32_t wu = sh.max_x - sh.min_x + 1, hv = sh.max_y - sh.min_y + 1;
  mode[ui] = static_cast<float>(static_cast<double>(f.u0) + (sh.min_x + best_bin(a.mode_u, wu) + 0.5) * qd);
  mode[vi] = static_cast<float>(static_cast<double>(f.v0) + (sh.min_y + best_bin(a.mode_v, hv) + 0.5) * qd);
  bmin[ki] = to_axis_m(a.min_k);
  bmax[ki] = to_axis_m(a.max_k);

  ps.level_index = level_index;
  ps.axis = params_.axis;
  ps.level_m = to_axis_m(w.level_tick);
  ps.mean_m = mean;
  ps.var_m2 = var;
  ps.std_m = var.cwiseMax(0.0f).cwiseSqrt();
  ps.mode_m = mode;
  ps.bbox_min_m = bmin;
  ps.bbox_max_m = bmax;
  ps.origin_m = Eigen::Vector2f(f.u0, f.v0);
  ps.points = a.count;
  ps.pixels = sh.pixels;
  ps.px_min_u = static_cast<std::uint16_t>(sh.min_x);
  ps.px_max_u = static_cast<std::uint16_t>(sh.max_x);
  ps.px_min_v = static_cast<std::uint16_t>(sh.min_y);
  ps.px_max_v = static_cast<std::uint16_t>(sh.max_y);
  ps.image_width = static_cast<std::uint16_t>(f.width);
  ps.image_height = static_cast<std::uint16_t>(f.height);

  // Area. A raster of occupied pixels overshoots the sampled region by about qD/2 along its
  // boundary, while the true surface reaches about s/2 beyond its outermost samples (s the
  // sample spacing). So area = pixels*qD^2 - (qD - s)/2 * perimeter, with s given or estimated
  // self-consistently from the plane's point density (s^2 = area / points).
  const double raster = sh.pixels * qd * qd;
  const double perim = sh.boundary_edges * qd;
  double area = raster;
  auto s = static_cast<double>(params_.spacing_m);
  if (params_.footprint_rad > 0) {
    // Footprints already reach half a spacing past the outermost samples, and pixels are set by
    // their centres: the raster itself is the unbiased area.
    s = std::sqrt(raster / n);
    ps.raster_area_m2 = static_cast<float>(raster);
    ps.perimeter_m = static_cast<float>(perim);
    ps.spacing_m = static_cast<float>(s);
    ps.area_m2 = static_cast<float>(raster);
    return;
  }
  if (s <= 0) {
    for (int it = 0; it < 3; ++it) {
      s = std::sqrt(std::max(area, 0.0) / n);
      area = raster - 0.5 * (qd - s) * perim;
    }
  }
  area = std::max(raster - 0.5 * (qd - s) * perim, 0.0);
  ps.raster_area_m2 = static_cast<float>(raster);
  ps.perimeter_m = static_cast<float>(perim);
  ps.spacing_m = static_cast<float>(s);
  ps.area_m2 = static_cast<float>(area);
}

// The level image just built (image_ is not written after build_level_image), into the lent
// words when this level holds the scan's largest plane so far: the first of equal areas, as a
// caller looking for the largest plane finds it.
void LevelScanner::keep_level(const LevelWindow& w, const LevelFrame& f, float area_m2) {
  if (keep_words_.empty() || !(area_m2 > kept_area_m2_)) return;
  kept_area_m2_ = area_m2;
  const std::size_t n = BitImage::words_for(f.width, f.height);
  if (n > keep_words_.size()) return;  // an earlier level's image stays right for that level
  std::memcpy(keep_words_.data(), image_.data(), n * sizeof(std::uint64_t));
  kept_ = true;
  kept_window_ = w;
}

bool LevelScanner::kept(const LevelWindow& w) const {
  return kept_ && w.lo_tick == kept_window_.lo_tick && w.hi_tick == kept_window_.hi_tick &&
         w.level_tick == kept_window_.level_tick;
}

Status LevelScanner::render_level(std::uint16_t id, Span<std::uint64_t> words, BitImage& out) {
  if (id >= summary_.planes) return Status::kNotFound;
  const PlaneStats& ps = planes_[id];
  const std::uint32_t w = ps.image_width, h = ps.image_height;
  if (words.size() < BitImage::words_for(w, h)) return Status::kResourceExhausted;
  const LevelWindow& lw = plane_windows_[id];
  const bool into_kept = !keep_words_.empty() && words.data() == keep_words_.data();
  if (kept(lw)) {
    out = BitImage(words.data(), w, h);
    if (!into_kept) std::memcpy(words.data(), keep_words_.data(), BitImage::words_for(w, h) * sizeof(std::uint64_t));
    kept_ = !into_kept;  // the caller may now write its image
    return Status::kOk;
  }
  if (into_kept) kept_ = false;
  LevelFrame f;
  LEVELSCAN_TRY(level_frame(lw, f));
  std::uint32_t npts = 0;
  LEVELSCAN_TRY(build_level_image(lw, f, npts));
  out = BitImage(words.data(), w, h);
  const BitImage src(image_.data(), w, h);
  for (std::uint32_t y = 0; y < h; ++y) std::memcpy(out.row(y), src.row(y), out.stride() * sizeof(std::uint64_t));
  return Status::kOk;
}

Status LevelScanner::render_plane(std::uint16_t id, Span<std::uint64_t> words, BitImage& out) {
  LEVELSCAN_TRY(render_level(id, words, out));
  const PlaneStats& ps = planes_[id];
  LEVELSCAN_TRY(label_components(out, Span<Run>(runs_), Span<std::uint32_t>(parent_),
                                 Span<std::uint32_t>(row_first_run_), level_shapes(),
                                 labelling_));
  // The plane's component is the one whose box and pixel count match.
  std::int64_t comp = -1;
  for (std::uint32_t c = 0; c < labelling_.components; ++c) {
    const ComponentShape& s = shapes_[c];
    if (s.pixels == ps.pixels && s.min_x == ps.px_min_u && s.min_y == ps.px_min_v &&
        s.max_x == ps.px_max_u && s.max_y == ps.px_max_v) {
      comp = c;
      break;
    }
  }
  if (comp < 0) return Status::kDataLoss;
  out.clear();
  for (std::uint32_t r = 0; r < labelling_.runs; ++r) {
    const Run& run = runs_[r];
    if (run.label == static_cast<std::uint32_t>(comp)) out.set_span(run.begin, run.end - 1u, run.row);
  }
  return Status::kOk;
}

std::uint32_t LevelScanner::plane_points(std::uint16_t id, Span<std::uint32_t> out) const {
  std::uint32_t n = 0;
  for (std::uint32_t i = 0; i < label_count_; ++i) {
    if (labels_[i] == static_cast<std::int16_t>(id)) {
      if (n < out.size()) out[n] = i;
      ++n;
    }
  }
  return n;
}

}  // namespace levelscan
