#include "levelscan/core/bit_image.hpp"

#include <algorithm>
#include <cstring>

namespace levelscan {
namespace {

using Word = std::uint64_t;

// dst |= src shifted towards higher x by s (1 <= s <= 63) over one row of n words.
void or_shift_up(const Word* src, Word* dst, std::uint32_t n, unsigned s) {
  for (std::uint32_t i = n; i-- > 0;) {
    Word w = src[i] << s;
    if (i > 0) w |= src[i - 1] >> (64u - s);
    dst[i] |= w;
  }
}
// dst |= src shifted towards lower x by s.
void or_shift_down(const Word* src, Word* dst, std::uint32_t n, unsigned s) {
  for (std::uint32_t i = 0; i < n; ++i) {
    Word w = src[i] >> s;
    if (i + 1 < n) w |= src[i + 1] << (64u - s);
    dst[i] |= w;
  }
}
void and_shift_up(const Word* src, Word* dst, std::uint32_t n, unsigned s) {
  for (std::uint32_t i = n; i-- > 0;) {
    Word w = src[i] << s;
    if (i > 0) w |= src[i - 1] >> (64u - s);
    dst[i] &= w;
  }
}
// Bits past the width are zero, so past the right edge reads as unset, as erosion needs.
void and_shift_down(const Word* src, Word* dst, std::uint32_t n, unsigned s) {
  for (std::uint32_t i = 0; i < n; ++i) {
    Word w = src[i] >> s;
    if (i + 1 < n) w |= src[i + 1] << (64u - s);
    dst[i] &= w;
  }
}

// One row: dst = dilate-or-erode of src along x by radius r, via doubling shifts (log r steps).
void row_pass(const Word* src, Word* dst, Word* tmp, std::uint32_t n, int r, bool dilate_op,
              Word last_mask) {
  std::memcpy(dst, src, n * sizeof(Word));
  int covered = 0;
  while (covered < r) {
    const int step = std::min(covered + 1, r - covered);
    std::memcpy(tmp, dst, n * sizeof(Word));
    const auto s = static_cast<unsigned>(step);
    if (dilate_op) {
      or_shift_up(tmp, dst, n, s);
      or_shift_down(tmp, dst, n, s);
    } else {
      and_shift_up(tmp, dst, n, s);
      and_shift_down(tmp, dst, n, s);
    }
    dst[n - 1] &= last_mask;
    covered += step;
  }
}

constexpr std::uint32_t kMaxRowWords = 1 + (1u << 15) / 64;

// Radius 1, the common case, in two passes instead of the general doubling: each row's
// horizontal result straight into `out` (one shift each way), then the vertical pass in place,
// keeping the previous row's horizontal result in `prev`. The same set operations as the
// general path, with the same edges: outside the image is unset, bits past the width stay zero.
void morph1(const BitImage& in, const BitImage& out, bool dilate_op) {
  const std::uint32_t h = in.height(), n = in.stride();
  const Word last_mask = in.last_word_mask();
  for (std::uint32_t y = 0; y < h; ++y) {
    const Word* s = in.row(y);
    Word* d = out.row(y);
    Word before = 0, w = s[0];  // the words left of and at i, carried in registers
    for (std::uint32_t i = 0; i < n; ++i) {
      const Word after = i + 1 < n ? s[i + 1] : Word{0};
      const Word up = (w << 1) | (before >> 63);
      const Word down = (w >> 1) | (after << 63);
      d[i] = dilate_op ? (w | up | down) : (w & up & down);
      before = w;
      w = after;
    }
    d[n - 1] &= last_mask;
  }
  Word prev[kMaxRowWords];
  std::memset(prev, 0, n * sizeof(Word));
  for (std::uint32_t y = 0; y < h; ++y) {
    Word* d = out.row(y);
    if (!dilate_op && (y == 0 || y + 1 == h)) {  // the kernel reaches outside: eroded away
      std::memcpy(prev, d, n * sizeof(Word));
      std::memset(d, 0, n * sizeof(Word));
      continue;
    }
    if (y + 1 == h) {  // dilation of the last row: nothing below
      for (std::uint32_t i = 0; i < n; ++i) d[i] |= prev[i];
      continue;
    }
    const Word* next = out.row(y + 1);
    for (std::uint32_t i = 0; i < n; ++i) {
      const Word cur = d[i];
      d[i] = dilate_op ? (prev[i] | cur | next[i]) : (prev[i] & cur & next[i]);
      prev[i] = cur;
    }
  }
}

// Radii 1 and 2 in place, in one pass: per row, the column op of its 2R + 1 rows (the R above
// already overwritten, so read from copies of their originals), then the row op into the row.
// Plain loops over whole words, which the compiler vectorizes. Outside the image is unset and
// bits past the width stay zero, as in morph().
template <unsigned R, bool kDilate>
void morph_in_place(const BitImage& img) {
  const std::uint32_t h = img.height(), n = img.stride();
  if (h == 0 || n == 0) return;
  static constexpr Word kZeroRow[kMaxRowWords] = {};
  Word store[R][kMaxRowWords];
  Word* above[R];  // the originals of rows y - R .. y - 1, zeros above the image
  for (unsigned k = 0; k < R; ++k) {
    above[k] = store[k];
    std::memset(above[k], 0, n * sizeof(Word));
  }
  Word padded[kMaxRowWords + 2];  // the column op's result, a zero word each side
  padded[0] = padded[n + 1] = 0;
  Word* const v = padded + 1;
  const Word last_mask = img.last_word_mask();
  for (std::uint32_t y = 0; y < h; ++y) {
    Word* const row = img.row(y);
    const Word* rows[2 * R + 1];
    for (unsigned k = 0; k < R; ++k) rows[k] = above[k];
    for (unsigned k = 0; k <= R; ++k) rows[R + k] = y + k < h ? img.row(y + k) : kZeroRow;
    const bool eroded_away = !kDilate && (y < R || y + R >= h);  // the kernel reaches outside
    if (!eroded_away) {
      for (std::uint32_t i = 0; i < n; ++i) {
        Word acc = rows[0][i];
        for (unsigned k = 1; k <= 2 * R; ++k) acc = kDilate ? (acc | rows[k][i]) : (acc & rows[k][i]);
        v[i] = acc;
      }
    }
    // Row y's original, for the rows below, in the oldest copy's place.
    Word* const copy = above[0];
    for (unsigned k = 0; k + 1 < R; ++k) above[k] = above[k + 1];
    above[R - 1] = copy;
    std::memcpy(copy, row, n * sizeof(Word));
    if (eroded_away) {
      std::memset(row, 0, n * sizeof(Word));
      continue;
    }
    for (std::uint32_t i = 0; i < n; ++i) {
      const Word w = v[i], left = padded[i], right = padded[i + 2];  // v[i - 1] (lower x), v[i + 1]
      Word acc = w;
      for (unsigned s = 1; s <= R; ++s) {
        const Word up = (w << s) | (left >> (64u - s)), down = (w >> s) | (right << (64u - s));
        acc = kDilate ? (acc | up | down) : (acc & up & down);
      }
      row[i] = acc;
    }
    row[n - 1] &= last_mask;
  }
}

void morph(const BitImage& in, const BitImage& out, int r, bool dilate_op) {
  const std::uint32_t h = in.height(), n = in.stride();
  if (h == 0 || n == 0) return;
  r = std::clamp(r, 0, kMaxKernelRadius);
  if (r == 1) {
    morph1(in, out, dilate_op);
    return;
  }
  const Word last_mask = in.last_word_mask();
  Word tmp_row[kMaxRowWords];
  for (std::uint32_t y = 0; y < h; ++y) row_pass(in.row(y), out.row(y), tmp_row, n, r, dilate_op, last_mask);
  if (r == 0) return;
  // Vertical pass: `in` is not needed any more, so it holds the horizontal result.
  for (std::uint32_t y = 0; y < h; ++y) std::memcpy(in.row(y), out.row(y), n * sizeof(Word));
  const auto ur = static_cast<std::uint32_t>(r);
  for (std::uint32_t y = 0; y < h; ++y) {
    Word* dst = out.row(y);
    const std::uint32_t y0 = y >= ur ? y - ur : 0;
    const std::uint32_t y1 = std::min(h - 1, y + ur);
    const bool clipped = (y < ur) || (y + ur > h - 1);
    for (std::uint32_t i = 0; i < n; ++i) {
      Word acc = dilate_op ? Word{0} : ~Word{0};
      for (std::uint32_t yy = y0; yy <= y1; ++yy) {
        acc = dilate_op ? (acc | in.row(yy)[i]) : (acc & in.row(yy)[i]);
      }
      if (!dilate_op && clipped) acc = 0;  // outside the image is unset
      dst[i] = acc;
    }
  }
}

}  // namespace

void BitImage::clear() const {
  std::memset(words_, 0, static_cast<std::size_t>(stride_) * height_ * sizeof(Word));
}

std::uint32_t BitImage::count() const {
  std::uint32_t c = 0;
  for (std::uint32_t y = 0; y < height_; ++y) c += count_row(y);
  return c;
}

std::uint32_t BitImage::count_row(std::uint32_t y) const {
  std::uint32_t c = 0;
  for (std::uint32_t i = 0; i < stride_; ++i) c += static_cast<std::uint32_t>(__builtin_popcountll(row(y)[i]));
  return c;
}

// `in` is used as scratch by the vertical pass: callers pass a copy they no longer need.
void dilate(const BitImage& in, const BitImage& out, int radius_px) { morph(in, out, radius_px, true); }
void erode(const BitImage& in, const BitImage& out, int radius_px) { morph(in, out, radius_px, false); }

void close_image(const BitImage& img, const BitImage& scratch, int radius_px) {
  if (radius_px <= 0) return;
  if (radius_px == 1) {
    morph_in_place<1, true>(img);
    morph_in_place<1, false>(img);
    return;
  }
  morph(img, scratch, radius_px, true);   // scratch = dilated; img clobbered
  morph(scratch, img, radius_px, false);  // img = eroded(dilated)
}

void open_image(const BitImage& img, const BitImage& scratch, int radius_px) {
  if (radius_px <= 0) return;
  if (radius_px == 1) {
    morph_in_place<1, false>(img);
    morph_in_place<1, true>(img);
    return;
  }
  morph(img, scratch, radius_px, false);
  morph(scratch, img, radius_px, true);
}

void close_open_image(const BitImage& img, const BitImage& scratch, int close_px, int open_px) {
  if (close_px == 1 && open_px == 1) {  // the two erosions of radius 1 are one of radius 2
    morph_in_place<1, true>(img);
    morph_in_place<2, false>(img);
    morph_in_place<1, true>(img);
    return;
  }
  close_image(img, scratch, close_px);
  open_image(img, scratch, open_px);
}

namespace {

std::uint32_t find_root(Span<std::uint32_t> parent, std::uint32_t i) {
  while (parent[i] != i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

void unite(Span<std::uint32_t> parent, std::uint32_t a, std::uint32_t b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a == b) return;
  if (a < b) parent[b] = a; else parent[a] = b;  // smaller index wins: labels stay in raster order
}

// Appends the runs of row y (its words, or their complement within the width when kInvert) to
// runs[nruns...]; false when they do not fit. A run reaching a word's end stays open in a register
// until it ends, so that a full or an empty word costs a compare, not a bit search and a store.
template <bool kInvert>
bool append_row_runs(const Word* row, std::uint32_t n, Word last_mask, std::uint32_t y, Span<Run> runs,
                     Span<std::uint32_t> parent, std::uint32_t& nruns) {
  constexpr std::uint32_t kClosed = ~0u;
  const std::size_t capacity = std::min(runs.size(), parent.size());
  std::uint32_t count = nruns, open = kClosed;  // open: where the run reaching this word began
  auto add = [&](std::uint32_t x0, std::uint32_t x1) {
    if (count >= capacity) return false;
    runs[count] = Run{static_cast<std::uint16_t>(y), static_cast<std::uint16_t>(x0), static_cast<std::uint16_t>(x1), 0};
    parent[count] = count;
    ++count;
    return true;
  };
  const Word flip = kInvert ? ~Word{0} : Word{0};
  for (std::uint32_t i = 0; i < n; ++i) {
    // Words that change nothing (empty ones while no run is open, full ones while one is) go by
    // in a tight loop; the last word is masked below.
    const Word same = open == kClosed ? flip : ~flip;
    while (i + 1 < n && row[i] == same) ++i;
    Word w = row[i] ^ flip;
    if (kInvert && i + 1 == n) w &= last_mask;
    if (w == 0 && open == kClosed) continue;
    if (w == ~Word{0}) {
      if (open == kClosed) open = i * 64u;
      continue;
    }
    if (open != kClosed) {  // it ends at this word's first unset bit
      const auto b1 = static_cast<std::uint32_t>(__builtin_ctzll(~w));
      if (!add(open, i * 64u + b1)) return false;
      open = kClosed;
      w &= ~((Word{1} << b1) - 1u);
    }
    while (w != 0) {
      const auto b0 = static_cast<std::uint32_t>(__builtin_ctzll(w));
      const Word rest = ~(w | ((Word{1} << b0) - 1u));  // the unset bits from b0 up
      if (rest == 0) {  // reaches the word's end
        open = i * 64u + b0;
        break;
      }
      const auto b1 = static_cast<std::uint32_t>(__builtin_ctzll(rest));
      if (!add(i * 64u + b0, i * 64u + b1)) return false;
      w &= ~((Word{1} << b1) - 1u);
    }
  }
  if (open != kClosed && !add(open, n * 64u)) return false;  // (only when the width fills its words)
  nruns = count;
  return true;
}

// label_components() of img's set pixels, or when kBackground of its unset ones without their
// boundary edges (the hole fill needs only sizes and boxes).
template <bool kBackground>
Status label_runs(const BitImage& img, Span<Run> runs, Span<std::uint32_t> parent,
                  Span<std::uint32_t> row_first_run, Span<ComponentShape> shapes, Labelling& out) {
  out = Labelling{};
  const std::uint32_t h = img.height(), n = img.stride();
  // A Run holds rows, columns and labels in 16 bits.
  if (img.width() > kMaxRunCoordinate || h > kMaxRunCoordinate) return Status::kInvalidArgument;
  if (row_first_run.size() < static_cast<std::size_t>(h) + 1) return Status::kResourceExhausted;
  const std::size_t max_components = std::min<std::size_t>(shapes.size(), kMaxRunLabels);
  const Word last_mask = img.last_word_mask();
  std::uint32_t nruns = 0;
  std::uint32_t prev_begin = 0;  // first run of the previous row
  for (std::uint32_t y = 0; y < h; ++y) {
    row_first_run[y] = nruns;
    if (!append_row_runs<kBackground>(img.row(y), n, last_mask, y, runs, parent, nruns)) return Status::kResourceExhausted;
    // Union with 8-connected runs of the previous row (two-pointer sweep).
    if (y > 0) {
      std::uint32_t p = prev_begin;
      const std::uint32_t pend = row_first_run[y];
      for (std::uint32_t c = row_first_run[y]; c < nruns; ++c) {
        while (p < pend && runs[p].end < runs[c].begin) ++p;  // end+1 <= begin: no contact
        for (std::uint32_t q = p; q < pend && runs[q].begin <= runs[c].end; ++q) unite(parent, c, q);
      }
    }
    prev_begin = row_first_run[y];
  }
  row_first_run[h] = nruns;

  // Compact labels in raster order of first run, and gather shapes.
  std::uint32_t ncomp = 0;
  for (std::uint32_t r = 0; r < nruns; ++r) {
    const std::uint32_t root = find_root(parent, r);
    const std::uint32_t begin = runs[r].begin, end = runs[r].end, row_y = runs[r].row;
    if (root == r) {
      if (ncomp >= max_components) return Status::kResourceExhausted;
      ComponentShape& s = shapes[ncomp];
      s = ComponentShape{};
      s.min_x = begin;
      s.max_x = end - 1;
      s.min_y = s.max_y = row_y;
      s.first_run = r;
      runs[r].label = static_cast<std::uint16_t>(ncomp++);
    } else {
      runs[r].label = runs[root].label;
    }
    ComponentShape& s = shapes[runs[r].label];
    const std::uint32_t len = end - begin;
    s.pixels += len;
    if (!kBackground) s.boundary_edges += 2u + 2u * len;
    s.min_x = std::min(s.min_x, begin);
    s.max_x = std::max(s.max_x, end - 1);
    s.min_y = std::min(s.min_y, row_y);
    s.max_y = std::max(s.max_y, row_y);
  }
  // Shared vertical edges between 4-adjacent runs of consecutive rows are not boundary.
  for (std::uint32_t y = 1; y < h && !kBackground; ++y) {
    std::uint32_t p = row_first_run[y - 1];
    const std::uint32_t pend = row_first_run[y];
    for (std::uint32_t c = row_first_run[y]; c < row_first_run[y + 1]; ++c) {
      const std::uint32_t cb = runs[c].begin, ce = runs[c].end;
      while (p < pend && runs[p].end <= cb) ++p;
      for (std::uint32_t q = p; q < pend && runs[q].begin < ce; ++q) {
        const std::uint32_t qb = runs[q].begin, qe = runs[q].end;
        const std::uint32_t overlap = std::min(qe, ce) - std::max(qb, cb);
        shapes[runs[c].label].boundary_edges -= 2u * overlap;
      }
    }
  }
  out.runs = nruns;
  out.components = ncomp;
  return Status::kOk;
}

}  // namespace

Status label_components(const BitImage& img, Span<Run> runs, Span<std::uint32_t> parent,
                        Span<std::uint32_t> row_first_run, Span<ComponentShape> shapes,
                        Labelling& out) {
  return label_runs<false>(img, runs, parent, row_first_run, shapes, out);
}

Status fill_enclosed_holes(const BitImage& img, const BitImage& inverted, double max_pixels,
                           Span<Run> runs, Span<std::uint32_t> parent,
                           Span<std::uint32_t> row_first_run, Span<ComponentShape> shapes) {
  static_cast<void>(inverted);  // the background is labelled straight from img's words
  Labelling bg;
  LEVELSCAN_TRY(label_runs<true>(img, runs, parent, row_first_run, shapes, bg));
  for (std::uint32_t r = 0; r < bg.runs; ++r) {
    const Run& run = runs[r];
    const ComponentShape& sh = shapes[run.label];
    const bool enclosed = sh.min_x > 0 && sh.min_y > 0 && sh.max_x + 1 < img.width() &&
                          sh.max_y + 1 < img.height();
    if (enclosed && static_cast<double>(sh.pixels) <= max_pixels) img.set_span(run.begin, run.end - 1u, run.row);
  }
  return Status::kOk;
}

std::int32_t component_at(Span<const Run> runs, Span<const std::uint32_t> row_first_run,
                          std::uint32_t x, std::uint32_t y) {
  const std::int32_t r = run_at(runs, row_first_run, x, y);
  return r < 0 ? -1 : static_cast<std::int32_t>(runs[static_cast<std::size_t>(r)].label);
}

std::int32_t run_at(Span<const Run> runs, Span<const std::uint32_t> row_first_run,
                    std::uint32_t x, std::uint32_t y) {
  if (static_cast<std::size_t>(y) + 1 >= row_first_run.size()) return -1;
  std::uint32_t lo = row_first_run[y], hi = row_first_run[y + 1];
  // Last run with begin <= x.
  while (lo < hi) {
    const std::uint32_t mid = lo + (hi - lo) / 2;
    if (runs[mid].begin <= x) lo = mid + 1; else hi = mid;
  }
  if (lo == row_first_run[y]) return -1;
  return x < runs[lo - 1].end ? static_cast<std::int32_t>(lo - 1) : -1;
}

}  // namespace levelscan
