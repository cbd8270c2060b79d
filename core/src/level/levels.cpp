// Points into levels: their extent along the axis, their ticks counted and sorted into buckets,
// and the level windows swept over them (Eqs. 1-5).
#include "levelscan/core/level_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <type_traits>

#include "level/internal.hpp"

namespace levelscan {
using namespace level_detail;  // NOLINT(google-build-using-namespace): the scanner's shared internals

namespace {

constexpr std::uint32_t kBaseBucketShift = 9;  // 512 ticks = lvlS / 8 per bucket

static_assert((1 << kBaseBucketShift) == kModeBinTicks, "a bucket is one mode bin");

/// True when all three are finite: x - x is 0 for every finite x and NaN for NaN and +-Inf, so
/// one compare replaces three classifications.
inline bool all_finite(float a, float b, float c) { return (a - a) + (b - b) + (c - c) == 0.0f; }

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

}  // namespace levelscan
