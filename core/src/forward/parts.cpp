// The wall's mask cut into parts: the body, and a flush leaf ringed by its frame gap's slits.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// Frame-gap completion: a part counts as enclosed when slits run along this share of its left,
/// right and top sides.
constexpr float kMinGapSupport = 0.6f;

/// A slit is at most this many samples thick: one sample that falls into the gap leaves a hole a
/// sample wide. When slits are carried over breaks, also two (a gap wider than the spacing), and
/// only holes with wall on both sides (not a strip along the image's border).
constexpr float kMaxSlitSamples = 1.5f;

constexpr float kMaxCarriedSlitSamples = 2.5f;

/// Where a row or a column of samples misses the gap, the cells bridge it; at a spacing near the
/// gap's width the rays drift in and out of it along its length, and the bridges run tens of
/// centimetres. A slit is carried on along its line over a break up to this long to the next
/// slit (or the floor band).
constexpr float kMaxGapBreak_m = 0.5f;


/// A part holding another within its box on the left, right and top is the wall around a leaf
/// when it has at least this share of the other's pixels.
constexpr float kMinEnclosingShare = 0.1f;

/// The wall's body among labelled parts: the largest, unless others hold it within their boxes
/// (kMinEnclosingShare), then the largest of those. A flush leaf in a narrow wall can be larger
/// than what a box's shadow leaves of the wall around it.
std::uint32_t body_part(Span<const ComponentShape> shapes) {
  const auto n = static_cast<std::uint32_t>(shapes.size());
  const std::uint32_t largest = largest_part(shapes);
  const ComponentShape& l = shapes[largest];
  std::uint32_t body = largest;
  for (std::uint32_t c = 0; c < n; ++c) {
    const ComponentShape& sh = shapes[c];
    if (c == largest || static_cast<float>(sh.pixels) < kMinEnclosingShare * static_cast<float>(l.pixels)) continue;
    if (sh.min_x >= l.min_x || sh.max_x <= l.max_x || sh.max_y <= l.max_y) continue;
    if (body == largest || sh.pixels > shapes[body].pixels) body = c;
  }
  return body;
}

}  // namespace

// The parts in sep (other_words_), labelled in lent_, the body's pixels in body_; the wall's
// area, width and height from them.
Status ForwardView::separate_parts(const PlaneStats& wall, const Corners& wc, const DoorLimits& lim,
                                   bool carry_slits, ForwardResult& out, Parts& parts) {
  parts = Parts{};
  // Rays through a door's frame gap meet the floor behind the wall; projected onto the wall's
  // plane those points rise a little above the floor line and bridge the gap's foot. Parts are
  // therefore told apart above a band along the floor line, and the band's pixels are then given
  // to the part right above them.
  const BitImage sep(other_words_.data(), mask_.width(), mask_.height());
  for (std::uint32_t y = 0; y < mask_.height(); ++y) {
    for (std::uint32_t i = 0; i < mask_.stride(); ++i) sep.row(y)[i] = mask_.row(y)[i];
  }
  std::uint32_t band0 = 0, band1 = 0;  // rows [band0, band1) cleared in sep
  band_px_ = 0;
  if (out.wall_corners & kCornerBottom) {
    const float rise_m = std::fabs(out.corner_line_m[0]) * 1.5f * lvls_ / std::max(wall.mean_m.x(), lvls_) +
                         out.spacing_m;
    const float line_px = (out.corner_line_m[0] - wall.origin_m.y()) / qd_;
    band0 = static_cast<std::uint32_t>(std::clamp(line_px, 0.0f, static_cast<float>(mask_.height())));
    band1 = static_cast<std::uint32_t>(std::clamp(line_px + rise_m / qd_ + 1.0f, 0.0f, static_cast<float>(mask_.height())));
    for (std::uint32_t y = band0; y < band1; ++y) {
      for (std::uint32_t i = 0; i < sep.stride(); ++i) sep.row(y)[i] = 0;
    }
    band_px_ = band1 - band0;
  }
  const std::uint32_t moat_px = complete_frame_gaps(sep, lim, out.spacing_m, band0, carry_slits);
  parts.moat_px = moat_px;
  std::uint32_t regions = 0;
  LEVELSCAN_TRY(label(sep, regions));
  if (regions == 0) return Status::kOk;
  parts.any = true;
  if (band1 > band0 && band1 < mask_.height()) {
    const Span<const Run> runs(lent_.runs.data(), lent_.row_first_run[mask_.height()]);
    const Span<const std::uint32_t> rows(lent_.row_first_run.data(), mask_.height() + 1u);
    for (std::uint32_t x = 0; x < mask_.width(); ++x) {
      const std::int32_t c = component_at(runs, rows, x, band1);
      if (c < 0) continue;
      ComponentShape& sh = lent_.shapes[static_cast<std::uint32_t>(c)];
      for (std::uint32_t y = band0; y < band1; ++y) {
        if (!mask_.get(x, y)) continue;
        ++sh.pixels;
        sh.min_y = std::min(sh.min_y, y);
      }
    }
  }
  // The body is the largest part; the rest (a flush leaf cut off by its frame gap, wall pieces
  // split off by shadows) are leaf candidates first and wall otherwise.
  const std::uint32_t body_id = body_part(Span<const ComponentShape>(lent_.shapes.data(), regions));
  body_ = BitImage(body_words_.data(), mask_.width(), mask_.height());
  body_.clear();
  mask_regions_ = regions;
  const std::uint32_t nruns = lent_.row_first_run[mask_.height()];
  for (std::uint32_t r = 0; r < nruns; ++r) {
    const Run& run = lent_.runs[r];
    if (run.label == body_id) body_.set_span(run.begin, run.end - 1u, run.row);
  }
  if (band1 > band0 && band1 < mask_.height()) {  // the body's share of the band
    for (std::uint32_t x = 0; x < mask_.width(); ++x) {
      if (!body_.get(x, band1)) continue;
      for (std::uint32_t y = band0; y < band1; ++y) {
        if (mask_.get(x, y)) body_.set(x, y);
      }
    }
  }
  const ComponentShape& bs = lent_.shapes[body_id];
  parts.body = Region{bs.pixels, bs.boundary_edges, bs.min_x, bs.min_y, bs.max_x, bs.max_y,
                      corner_share_px(body_, wall, wc, wc.sides)};
  const Region& body = parts.body;
  double wall_px = 0;
  for (std::uint32_t c = 0; c < regions; ++c) wall_px += lent_.shapes[c].pixels;
  wall_px += moat_px;
  out.wall.area_m2 = region_area(body, out.spacing_m) +
                     static_cast<float>((wall_px - body.pixels) * qd2());
  out.wall.width_m = static_cast<float>(body.max_x - body.min_x + 1) * qd_;
  out.wall.height_m = static_cast<float>(body.max_y - body.min_y + 1) * qd_;
  return Status::kOk;
}

namespace {

/// The first pixel at or after x of row `r` (width w) whose value is `set`; w when there is none.
std::uint32_t next_pixel(const std::uint64_t* r, std::uint32_t x, std::uint32_t w, bool set) {
  const std::uint32_t words = (w + 63u) / 64u;
  std::uint32_t i = x >> 6;
  if (i >= words) return w;
  std::uint64_t word = (set ? r[i] : ~r[i]) & (~std::uint64_t{0} << (x & 63u));
  while (word == 0) {
    if (++i == words) return w;
    word = set ? r[i] : ~r[i];
  }
  return std::min(w, i * 64u + static_cast<std::uint32_t>(__builtin_ctzll(word)));
}

/// Marks the unset pixels of `in` lying in a run of unset pixels along a row whose length is
/// within [min_len, max_len] (and, when `bounded`, with set pixels at both ends: no run along the
/// image's border). Without a gate `out` is cleared first; with one, marks are added to `out`
/// only where the gate is set.
void mark_row_hole_runs(const BitImage& in, const BitImage& out, std::uint32_t min_len,
                        std::uint32_t max_len, const BitImage* gate, bool bounded) {
  if (gate == nullptr) out.clear();
  const std::uint32_t w = in.width();
  for (std::uint32_t y = 0; y < in.height(); ++y) {
    const std::uint64_t* r = in.row(y);
    std::uint32_t i = next_pixel(r, 0, w, false);
    while (i < w) {
      const std::uint32_t e = next_pixel(r, i, w, true);
      if (e - i >= min_len && e - i <= max_len && (!bounded || (i > 0 && e < w))) {
        if (gate == nullptr) {
          out.set_span(i, e - 1u, y);
        } else {
          // The run's words, each masked to the run and the gate.
          for (std::uint32_t k = i >> 6; k <= (e - 1u) >> 6; ++k) {
            const std::uint64_t lo = k == (i >> 6) ? ~std::uint64_t{0} << (i & 63u) : ~std::uint64_t{0};
            const std::uint64_t hi = k == ((e - 1u) >> 6) ? ~std::uint64_t{0} >> (63u - ((e - 1u) & 63u)) : ~std::uint64_t{0};
            out.row(y)[k] |= lo & hi & gate->row(y)[k];
          }
        }
      }
      i = next_pixel(r, e, w, false);
    }
  }
}

/// f(x, y0, y1) for every run [y0, y1) of pixels of value `set` down each column of `img`, 64
/// columns a word: a run's first row is kept per column in `start` (one entry per column).
template <class F>
void for_column_runs(const BitImage& img, bool set, Span<std::uint32_t> start, F&& f) {
  const std::uint32_t h = img.height();
  for (std::uint32_t i = 0; i < img.stride(); ++i) {
    const std::uint64_t valid = i + 1u == img.stride() ? img.last_word_mask() : ~std::uint64_t{0};
    std::uint64_t prev = 0;  // columns inside a run
    for (std::uint32_t y = 0; y <= h; ++y) {
      const std::uint64_t cur = y < h ? (set ? img.row(y)[i] : ~img.row(y)[i]) & valid : 0;
      for (std::uint64_t ends = prev & ~cur; ends != 0; ends &= ends - 1u) {
        const std::uint32_t x = i * 64u + static_cast<std::uint32_t>(__builtin_ctzll(ends));
        f(x, start[x], y);
      }
      for (std::uint64_t begins = cur & ~prev; begins != 0; begins &= begins - 1u) {
        start[i * 64u + static_cast<std::uint32_t>(__builtin_ctzll(begins))] = y;
      }
      prev = cur;
    }
  }
}

/// f(y, x0, x1) for every run [x0, x1) of set pixels along each row of `img` from row `y0` up.
template <class F>
void for_row_runs(const BitImage& img, std::uint32_t y0, F&& f) {
  const std::uint32_t w = img.width();
  for (std::uint32_t y = y0; y < img.height(); ++y) {
    std::uint32_t x = next_pixel(img.row(y), 0, w, true);
    while (x < w) {
      const std::uint32_t e = next_pixel(img.row(y), x, w, false);
      f(y, x, e);
      x = next_pixel(img.row(y), e, w, true);
    }
  }
}

/// The same down the columns (no gate; `out` is cleared first); only qualifying runs are visited
/// pixel by pixel.
void mark_column_hole_runs(const BitImage& in, const BitImage& out, std::uint32_t min_len,
                           std::uint32_t max_len, Span<std::uint32_t> start, bool bounded) {
  out.clear();
  const std::uint32_t h = in.height();
  for_column_runs(in, false, start, [&](std::uint32_t x, std::uint32_t y0, std::uint32_t y) {
    if (y - y0 < min_len || y - y0 > max_len || (bounded && (y0 == 0 || y == h))) return;
    for (std::uint32_t k = y0; k < y; ++k) out.set(x, k);
  });
}

void and_into(const BitImage& a, const BitImage& b) {  // a &= b
  for (std::uint32_t y = 0; y < a.height(); ++y) {
    for (std::uint32_t i = 0; i < a.stride(); ++i) a.row(y)[i] &= b.row(y)[i];
  }
}


/// True when one of columns [x - 2, x + 2] of row y holds a slit pixel.
bool slit_near_column(const BitImage& slit, std::uint32_t x, std::uint32_t y) {
  const std::uint32_t x0 = x >= 2u ? x - 2u : 0u, x1 = std::min(x + 2u, slit.width() - 1u);
  for (std::uint32_t k = x0; k <= x1; ++k) {
    if (slit.get(k, y)) return true;
  }
  return false;
}

bool slit_near_row(const BitImage& slit, std::uint32_t x, std::uint32_t y) {
  const std::uint32_t y0 = y >= 2u ? y - 2u : 0u, y1 = std::min(y + 2u, slit.height() - 1u);
  for (std::uint32_t k = y0; k <= y1; ++k) {
    if (slit.get(x, k)) return true;
  }
  return false;
}

/// A slit carried on over a break: pixels [from, to) of column (or row) `line`.
struct SlitCarry {  // (no initialisers: a call's buffer is filled only as far as it is used)
  std::uint32_t line, from, to;
  bool column;
};
/// Carries one frame gap needs are a few per side; a wall riddled with slits keeps the first.
constexpr std::uint32_t kMaxSlitCarries = 1024;

// Each slit segment longer than a slit is thick (a side of the gap, not a crossing) is carried
// on from its ends along its own line, within two pixels of it, to the first slit pixel at most
// `max_break` pixels on; a column's lower end also to the floor band's top row `floor_top`
// (cleared in the separation image). Returns how many carries went into `carries` (the slits
// are read undilated; the cut they are painted into afterwards is the slits' dilation, which
// reaches the carries' ends).
std::uint32_t find_slit_breaks(const BitImage& slit, std::uint32_t tmax, std::uint32_t max_break,
                               std::uint32_t floor_top, Span<std::uint32_t> start, Span<SlitCarry> carries) {
  const std::uint32_t w = slit.width(), h = slit.height();
  std::uint32_t n = 0;
  auto add = [&](std::uint32_t line, std::uint32_t from, std::uint32_t to, bool column) {
    if (from < to && n < carries.size()) carries[n++] = SlitCarry{line, from, to, column};
  };
  if (max_break == 0) return 0;
  // Columns (a run's first row per column in `start`), then rows.
  auto carry_column = [&](std::uint32_t x, std::uint32_t y0, std::uint32_t y1) {  // run [y0, y1)
    for (std::uint32_t d = 1; d <= max_break && d <= y0; ++d) {  // down, towards the floor
      const std::uint32_t yy = y0 - d;
      if (yy < floor_top || slit_near_column(slit, x, yy)) {
        add(x, yy + 1u, y0, true);
        break;
      }
    }
    for (std::uint32_t d = 1; d <= max_break && y1 - 1u + d < h; ++d) {  // up
      const std::uint32_t yy = y1 - 1u + d;
      if (slit_near_column(slit, x, yy)) {
        add(x, y1, yy, true);
        break;
      }
    }
  };
  for_column_runs(slit, true, start, [&](std::uint32_t x, std::uint32_t y0, std::uint32_t y1) {
    if (y1 - y0 > tmax) carry_column(x, y0, y1);
  });
  // Rows, the same along x.
  for_row_runs(slit, 0, [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x) {
    if (x - x0 <= tmax) return;
    for (std::uint32_t d = 1; d <= max_break && d <= x0; ++d) {
      if (slit_near_row(slit, x0 - d, y)) {
        add(y, x0 - d + 1u, x0, false);
        break;
      }
    }
    for (std::uint32_t d = 1; d <= max_break && x - 1u + d < w; ++d) {
      if (slit_near_row(slit, x - 1u + d, y)) {
        add(y, x, x - 1u + d, false);
        break;
      }
    }
  });
  return n;
}

/// A flush leaf's top gap can be bridged from end to end (the scan's rows run along it and miss
/// it, at a spacing near its width), and a side's for most of its length or all of it; the
/// slits that show still outline the frame. A side is a band of columns holding vertical slit
/// runs, up to kMaxFrameBandCells samples across (a side's slit steps sideways where the rays
/// drift across the gap), from its lowest run up to a break of more than kMaxFrameBreaks
/// carries; a lintel is a band of rows holding horizontal runs. A frame is two sides a door's
/// width apart, or a side and a lintel from its top (the far side then lies at the lintel's far
/// end); one side reaches down to within a carry of the floor band, the lintel lies at the
/// higher side's top, and slits run along kMinFrameSupport of its outline and
/// kMinFrameSideSupport of each side found. (Of 1,460 generated scenes without a door, blank or
/// with boxes, windows or shadows, none shows even a door-sized frame.)
constexpr std::uint32_t kMaxFrameBands = 64;
constexpr float kMaxFrameBandCells = 4.0f;
constexpr std::uint32_t kMaxFrameBreaks = 4;
constexpr float kMinFrameSupport = 0.5f;
constexpr float kMinFrameSideSupport = 0.25f;

/// A door frame in pixels: side columns `left` < `right`, lintel row `top` (found false: none).
struct Frame {
  std::uint32_t left, right, top;
  bool found;
};

/// Bands of entries of `mass` that are set (a single unset entry joins), at most `max_band`
/// entries across: f(first, last, mass-weighted centre) for each.
template <class F>
void for_mass_bands(Span<const std::uint32_t> mass, std::uint32_t max_band, F&& f) {
  const auto n = static_cast<std::uint32_t>(mass.size());
  std::uint32_t x = 0;
  while (x < n) {
    if (mass[x] == 0) {
      ++x;
      continue;
    }
    const std::uint32_t x0 = x;
    std::uint32_t x1 = x;
    double m = 0, mx = 0;
    for (; x < n && (mass[x] > 0 || (x + 1u < n && mass[x + 1u] > 0)); ++x) {
      m += mass[x];
      mx += static_cast<double>(mass[x]) * x;
      if (mass[x] > 0) x1 = x;
    }
    if (x1 - x0 + 1u <= max_band) f(x0, x1, static_cast<std::uint32_t>(std::lround(mx / m)));
  }
}

// The best-supported frame of the (undilated) slits above the floor band's top row `floor_top`;
// `mass` (one entry per column and one per row) and `start` are scratch. A lintel's support is
// read within `reach` rows of it.
Frame find_door_frame(const BitImage& slit, const BitImage& vertical, std::uint32_t tmax, std::uint32_t floor_top,
                      std::uint32_t max_break, std::uint32_t reach, float cell_px, float qd, const DoorLimits& lim,
                      Span<std::uint32_t> start,
                      Span<std::uint32_t> mass) {
  const std::uint32_t w = slit.width(), h = slit.height();
  Frame best{0, 0, 0, false};
  if (floor_top >= h) return best;
  const auto max_band = static_cast<std::uint32_t>(std::ceil(kMaxFrameBandCells * cell_px)) + 2u;
  // Sides: vertical slit runs per column.
  for (std::uint32_t x = 0; x < w + h; ++x) mass[x] = 0;
  vertical.clear();
  for_column_runs(slit, true, start, [&](std::uint32_t x, std::uint32_t y0, std::uint32_t y1) {
    if (y1 - y0 <= tmax || y1 <= floor_top) return;
    mass[x] += y1 - std::max(y0, floor_top);
    for (std::uint32_t y = std::max(y0, floor_top); y < y1; ++y) vertical.set(x, y);
  });
  struct Side {
    std::uint32_t centre, top, covered;
    bool floor;  // reaches down to within a break of the floor band
  };
  Side sides[kMaxFrameBands];
  std::uint32_t ns = 0;
  const Span<const std::uint32_t> column_mass(mass.data(), w);
  for_mass_bands(column_mass, max_band, [&](std::uint32_t x0, std::uint32_t x1, std::uint32_t c) {
    // Its extent from its vertical runs (a stray hole along the wall's top edge is none); its
    // support: the rows there with any slit.
    std::uint32_t bottom = kNone, top = 0, covered = 0;
    for (std::uint32_t y = floor_top; y < h; ++y) {
      if (!span_any(vertical, x0, x1, y)) continue;
      if (bottom != kNone && y - top > kMaxFrameBreaks * max_break) break;
      bottom = std::min(bottom, y);
      top = y;
    }
    for (std::uint32_t y = bottom; y <= top && bottom != kNone; ++y) covered += span_any(slit, x0, x1, y) ? 1u : 0u;
    if (bottom != kNone && ns < kMaxFrameBands) sides[ns++] = Side{c, top, covered, bottom - floor_top <= max_break};
  });
  // Lintels: horizontal slit runs per row (mass from entry w on, by row).
  for_row_runs(slit, floor_top, [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) {
    if (x1 - x0 > tmax) mass[w + y] += x1 - x0;
  });
  struct Lintel {
    std::uint32_t row, y0, y1;  // its centre row and its rows [y0, y1]
  };
  Lintel lintels[kMaxFrameBands];
  std::uint32_t nl = 0;
  const Span<const std::uint32_t> row_mass(mass.data() + w, h);
  for_mass_bands(row_mass, max_band, [&](std::uint32_t y0, std::uint32_t y1, std::uint32_t c) {
    if (nl < kMaxFrameBands) lintels[nl++] = Lintel{c, y0, y1};
  });
  // How far a lintel's slits go on from column x (dir +1 right, -1 left) over breaks of at most
  // a carry: its last column with a slit.
  auto lintel_end = [&](const Lintel& l, std::uint32_t x, int dir) {
    std::uint32_t end = x, gap = 0;
    const auto wi = static_cast<std::int64_t>(w);
    for (std::int64_t c = static_cast<std::int64_t>(x) + dir; c >= 0 && c < wi && gap <= max_break; c += dir) {
      bool t = false;
      for (std::uint32_t y = l.y0; y <= l.y1 && !t; ++y) t = slit.get(static_cast<std::uint32_t>(c), y);
      gap = t ? 0u : gap + 1u;
      if (t) end = static_cast<std::uint32_t>(c);
    }
    return end;
  };
  // A frame's support: its sides' covered rows (`covered_l`, `covered_r`; 0 for a side inferred
  // from a lintel's end) and its lintel's columns with a slit within `reach` rows of it.
  float best_score = 0;
  auto consider = [&](std::uint32_t left, std::uint32_t right, std::uint32_t top, std::uint32_t covered_l,
                      std::uint32_t covered_r, bool inferred) {
    if (right <= left + 1u || top < floor_top) return;
    const float width_m = static_cast<float>(right - left) * qd, height_m = static_cast<float>(top + 1u - floor_top) * qd;
    if (width_m < lim.min_width_m || width_m > lim.max_width_m || height_m < lim.min_height_m ||
        height_m > lim.max_height_m) {
      return;
    }
    std::uint32_t lintel = 0;
    const std::uint32_t y0 = top >= reach ? top - reach : 0u, y1 = std::min(top + reach, h - 1u);
    for (std::uint32_t c = left + 1u; c < right; ++c) {
      bool t = false;
      for (std::uint32_t y = y0; y <= y1 && !t; ++y) t = slit.get(c, y);
      lintel += t ? 1u : 0u;
    }
    const auto rows = static_cast<float>(top + 1u - floor_top), cols = static_cast<float>(right - left - 1u);
    const std::uint32_t weaker = inferred ? std::max(covered_l, covered_r) : std::min(covered_l, covered_r);
    const float side = static_cast<float>(weaker) / rows;
    const float score = static_cast<float>(covered_l + covered_r + lintel) / (2.0f * rows + cols);
    if (side < kMinFrameSideSupport || score < kMinFrameSupport || score <= best_score) return;
    best_score = score;
    best = Frame{left, right, top, true};
  };
  for (std::uint32_t i = 0; i < ns; ++i) {
    const Side& a = sides[i];
    for (std::uint32_t j = i + 1u; j < ns; ++j) {
      const Side& b = sides[j];
      if (a.floor || b.floor) consider(a.centre, b.centre, std::max(a.top, b.top), a.covered, b.covered, false);
    }
    if (!a.floor) continue;
    for (std::uint32_t k = 0; k < nl; ++k) {  // a lintel from the side's top on, either way
      const Lintel& l = lintels[k];
      if (l.row + reach < a.top || l.row > a.top + reach) continue;
      const std::uint32_t top = std::max(a.top, l.row);
      consider(a.centre, lintel_end(l, a.centre, 1), top, a.covered, 0, true);
      consider(lintel_end(l, a.centre, -1), a.centre, top, 0, a.covered, true);
    }
  }
  return best;
}

}  // namespace

// A flush leaf's frame gap narrower than the sample spacing shows in the wall's mask as thin
// slits broken where no ray passed through it, and the breaks join leaf and wall. Slits (holes
// at most 2.5 samples thick and at least 3 long) are widened by a sample to cut the short
// breaks and carried on along their lines over longer ones (up to kMaxGapBreak_m, to the next
// slit or the floor band); a door-sized part on the floor that they then enclose, with real
// slits along most of its left, right and top sides (kMinGapSupport), is the
// leaf, grown back to its pixels and ringed by a one-pixel moat in `sep`. Returns the mask
// pixels the moat took (wall area all the same).
std::uint32_t ForwardView::complete_frame_gaps(const BitImage& sep, const DoorLimits& lim,
                                               float spacing_m, std::uint32_t floor_row, bool carry_slits) {
  const std::uint32_t w = sep.width(), h = sep.height();
  const float cell = spacing_m / qd_;
  // A slit is at least 3 samples long: with samples a third of the image apart there is none
  // (and the pixel counts below stay far inside uint32 whatever qD).
  if (!(cell > 0) || w == 0 || h == 0 || 3.0f * cell > static_cast<float>(std::max(w, h))) return 0;
  const auto tmax = static_cast<std::uint32_t>(std::ceil((carry_slits ? kMaxCarriedSlitSamples : kMaxSlitSamples) * cell)) + 1u;
  const auto lmin = static_cast<std::uint32_t>(std::ceil(3.0f * cell));
  const int r = std::min(kMaxKernelRadius, static_cast<int>(std::ceil(cell)) + 1);
  // Two images: the slits in body_words_ (the body is built after this), the rest in the lent
  // morphology image.
  const BitImage slit(body_words_.data(), w, h), tmp(lent_.image_words.data(), w, h);
  // Vertical slits: thin along the rows, long down the columns; horizontal ones the other way.
  const Span<std::uint32_t> starts(heights_.data(), w);  // free until find_notches
  mark_row_hole_runs(sep, slit, 1, tmax, nullptr, carry_slits);
  mark_column_hole_runs(sep, tmp, lmin, h, starts, false);
  and_into(slit, tmp);
  mark_column_hole_runs(sep, tmp, 1, tmax, starts, carry_slits);
  mark_row_hole_runs(sep, slit, lmin, w, &tmp, false);
  // No slit, no support: no part can be ringed (and labelling would find sep's own parts).
  if (slit.count() == 0) return 0;
  const auto max_break = static_cast<std::uint32_t>(std::min(kMaxGapBreak_m / qd_, static_cast<float>(w + h)));
  const std::uint32_t floor_top = floor_row + band_px_;  // the floor band's top row, cleared in sep
  SlitCarry carries[kMaxSlitCarries];
  const std::uint32_t ncarries = carry_slits ? find_slit_breaks(slit, tmax, max_break, floor_top, starts,
                                                                 Span<SlitCarry>(carries, kMaxSlitCarries))
                                            : 0u;
  // (Read before the dilation below, which leaves slit dilated along its rows.)
  const auto reach = static_cast<std::uint32_t>(r) + tmax + 2u;
  const Frame frame = carry_slits ? find_door_frame(slit, tmp, tmax, floor_top, max_break, reach, cell, qd_, lim,
                                                    starts, Span<std::uint32_t>(profile_n_.data(), w + h))
                                  : Frame{0, 0, 0, false};
  dilate(slit, tmp, r);  // (slit keeps only its row pass: dilated along the rows)
  for (std::uint32_t k = 0; k < ncarries; ++k) {
    const SlitCarry& c = carries[k];
    if (!c.column) {
      tmp.set_span(c.from, c.to - 1u, c.line);
      continue;
    }
    for (std::uint32_t y = c.from; y < c.to; ++y) tmp.set(c.line, y);
  }
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t i = 0; i < sep.stride(); ++i) tmp.row(y)[i] = sep.row(y)[i] & ~tmp.row(y)[i];
  }
  std::uint32_t n = 0, body = 0;
  auto label_parts = [&] {
    if (label(tmp, n) != Status::kOk || n < 2) return false;
    body = body_part(Span<const ComponentShape>(lent_.shapes.data(), n));
    return true;
  };
  const bool parts = label_parts();
  if (!parts && !frame.found) return 0;
  // The slits must lie along the part's left, right and top sides, just beyond the cut.
  auto support = [&](const ComponentShape& sh) {
    std::uint32_t left = 0, right = 0, top = 0;
    for (std::uint32_t y = sh.min_y; y <= sh.max_y; ++y) {
      bool l = false, rr = false;
      for (std::uint32_t k = 1; k <= reach; ++k) {
        if (sh.min_x >= k && slit.get(sh.min_x - k, y)) l = true;
        if (sh.max_x + k < w && slit.get(sh.max_x + k, y)) rr = true;
      }
      left += l ? 1u : 0u;
      right += rr ? 1u : 0u;
    }
    for (std::uint32_t x = sh.min_x; x <= sh.max_x; ++x) {
      bool t = false;
      for (std::uint32_t k = 1; k <= reach && !t; ++k) t = sh.max_y + k < h && slit.get(x, sh.max_y + k);
      top += t ? 1u : 0u;
    }
    const float rows = static_cast<float>(sh.max_y - sh.min_y + 1), cols = static_cast<float>(sh.max_x - sh.min_x + 1);
    return std::min({static_cast<float>(left) / rows, static_cast<float>(right) / rows, static_cast<float>(top) / cols});
  };
  // The largest door-sized part on the floor, ringed by slits or (`framed`) inside the frame.
  const float grow_m = static_cast<float>(2 * r) * qd_;
  auto pick = [&](bool framed) {
    std::uint32_t best = kNone;
    for (std::uint32_t c = 0; c < n; ++c) {
      const ComponentShape& sh = lent_.shapes[c];
      if (c == body) continue;
      const float wm = static_cast<float>(sh.max_x - sh.min_x + 1) * qd_ + grow_m;
      const float hm = static_cast<float>(sh.max_y - sh.min_y + 1) * qd_ + grow_m;
      if (wm < lim.min_width_m || wm > lim.max_width_m || hm < lim.min_height_m || hm > lim.max_height_m) continue;
      if (static_cast<float>(sh.min_y) * qd_ > static_cast<float>(floor_row) * qd_ + lim.floor_tolerance_m + grow_m) continue;
      if (framed ? sh.min_x < frame.left || sh.max_x > frame.right || sh.max_y > frame.top
                 : support(sh) < kMinGapSupport) {
        continue;
      }
      if (best == kNone || sh.pixels > lent_.shapes[best].pixels) best = c;
    }
    return best;
  };
  std::uint32_t best = parts ? pick(false) : kNone;
  if (best == kNone && frame.found) {
    // The frame's lines cut too, as wide as the slits' cut, so that the leaf grown back ends on them.
    const auto ru = static_cast<std::uint32_t>(r);
    const std::uint32_t x0 = frame.left >= ru ? frame.left - ru : 0u, x1 = std::min(frame.right + ru, w - 1u);
    const std::uint32_t y0 = frame.top >= ru ? frame.top - ru : 0u, y1 = std::min(frame.top + ru, h - 1u);
    const std::uint32_t left_end = std::min(frame.left + ru, x1), right_begin = std::max(frame.right, ru) - ru;
    for (std::uint32_t y = floor_top; y <= y1; ++y) {
      if (y >= y0) {  // the lintel's rows
        reset_span(tmp, x0, x1, y);
        continue;
      }
      reset_span(tmp, x0, left_end, y);
      reset_span(tmp, std::max(right_begin, x0), x1, y);
    }
    if (!label_parts()) return 0;
    best = pick(true);
  }
  if (best == kNone) return 0;
  // The leaf: the part grown back by the cut's width within `sep`; the moat: sep's pixels
  // touching it from outside.
  tmp.clear();
  for (std::uint32_t k = 0; k < labelled_runs_; ++k) {
    const Run& run = lent_.runs[k];
    if (run.label == best) tmp.set_span(run.begin, run.end - 1u, run.row);
  }
  dilate(tmp, slit, r);  // the leaf, in slit's image
  and_into(slit, sep);
  dilate(slit, tmp, 1);  // the leaf and its moat
  std::uint32_t moat = 0;
  for (std::uint32_t y = 0; y < h; ++y) {
    for (std::uint32_t i = 0; i < sep.stride(); ++i) {
      const std::uint64_t m = tmp.row(y)[i] & ~slit.row(y)[i] & sep.row(y)[i];
      moat += static_cast<std::uint32_t>(__builtin_popcountll(m));
      sep.row(y)[i] &= ~m;
    }
  }
  return moat;
}

}  // namespace levelscan
