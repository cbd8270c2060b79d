// Per-plane statistics: exact sums over each component's points (counts, means, variances,
// modes, boxes), the points labelled with their plane, and a plane's row of the table.
#include "levelscan/core/level_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#include "level/internal.hpp"

namespace levelscan {
using namespace level_detail;  // NOLINT(google-build-using-namespace): the scanner's shared internals

namespace {

__extension__ typedef __int128 Int128;  // exact sums of squares; GCC and Clang on every target

/// A Run row no image has (sides < 2^15), whatever the width of Run's fields.
constexpr auto kNoRow = static_cast<decltype(Run::row)>(~0u);

typedef std::uint32_t ULanes4 __attribute__((vector_size(16)));

}  // namespace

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
    // NOLINTNEXTLINE(clang-analyzer-core.NullDereference): scratch_ has max_points >= 1 words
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

}  // namespace levelscan
