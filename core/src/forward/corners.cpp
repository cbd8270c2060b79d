// Where the wall meets the floor, ceiling and side walls: the corner lines it is clipped to.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// Corner lines: the mean of the surface's points taken again this many times, each in a window
/// about the last mean, from this many bins of the points near the side.
constexpr int kCornerRecentrings = 2;

constexpr std::uint32_t kCornerBins = 384;

}  // namespace

// Where a plane meets a perpendicular surface, that surface shows as points just in front of
// the plane along that side (the floor in front of the wall's foot, a jamb in front of a
// recessed leaf): their mean is the corner line. Points with x in [x_near, x_far] are looked at.
// `recentre` for a plane whose box range noise pushes beyond the surfaces (see below).
ForwardView::Corners ForwardView::find_corners(const Points& cloud, const PlaneStats& p, float spacing_m,
                                               float x_near, float x_far, bool recentre) const {
  Corners c;
  const float s = spacing_m > 0 ? spacing_m : p.spacing_m;
  if (!(x_near < x_far) || s <= 0) return c;
  const float tol = std::max(3.0f * qd_, s) + 0.01f;
  const float y0 = p.bbox_min_m.y(), y1 = p.bbox_max_m.y(), z0 = p.bbox_min_m.z(), z1 = p.bbox_max_m.z();
  // The window about each side starts at the plane's box edge. The wall's, range noise pushes
  // beyond the surface (its points at the wall's level, projected along their rays); a window
  // about a point off the surface cuts its noise on one side and pulls the mean outwards. So for
  // it the mean is taken again in windows about the last mean, from bins of the points within a
  // wider reach of the edge (each window moves by at most tol). Not for a recessed leaf: its
  // box ends at its jambs, and a window moved inwards takes in more of the recess's floor and
  // lintel, which then pull it further in.
  const float edge[4] = {z0, z1, y0, y1};
  const float reach = static_cast<float>(kCornerRecentrings + 1) * tol;
  const float bin_m = 2.0f * reach / static_cast<float>(kCornerBins);
  std::uint32_t count[4] = {0, 0, 0, 0};
  double sum[4] = {0, 0, 0, 0};
  std::uint32_t bin_count[4][kCornerBins] = {};
  double bin_sum[4][kCornerBins] = {};
  for_points_in_depth(cloud, x_near, x_far, [&](std::size_t, float, float y, float z) {
    const bool in_y = y >= y0 && y <= y1, in_z = z >= z0 && z <= z1;
    for (std::uint32_t k = 0; k < 4; ++k) {
      if (!(k < 2 ? in_y : in_z)) continue;
      const float v = k < 2 ? z : y, d = v - edge[k];
      if (std::fabs(d) <= tol) {
        ++count[k];
        sum[k] += static_cast<double>(v);
      }
      if (!recentre || !(std::fabs(d) < reach)) continue;  // (the bins only serve the recentring)
      const auto b = std::min(static_cast<std::uint32_t>((d + reach) / bin_m), kCornerBins - 1u);
      ++bin_count[k][b];
      bin_sum[k][b] += static_cast<double>(v);
    }
  });
  // A real surface along the side: at least a fifth of a sample per spacing of its length.
  const float len[4] = {y1 - y0, y1 - y0, z1 - z0, z1 - z0};
  for (std::uint32_t k = 0; k < 4; ++k) {
    if (!(count[k] > 0 && len[k] > 0 && static_cast<float>(count[k]) >= 0.2f * len[k] / s)) continue;
    c.sides |= 1u << k;
    double centre = sum[k] / count[k];
    for (int pass = 0; recentre && pass < kCornerRecentrings; ++pass) {
      std::uint32_t n = 0;
      double m = 0;
      for (std::uint32_t b = 0; b < kCornerBins; ++b) {
        const double mid = static_cast<double>(edge[k] - reach + (static_cast<float>(b) + 0.5f) * bin_m);
        if (std::fabs(mid - centre) > static_cast<double>(tol)) continue;
        n += bin_count[k][b];
        m += bin_sum[k][b];
      }
      if (n == 0) break;
      centre = m / n;
    }
    c.line_m[k] = static_cast<float>(centre);
  }
  return c;
}

namespace {

// Pixel i's centre is at origin + (i + 0.5) qD; pixels whose centre lies beyond a corner line
// are not wall. The first and the last pixel inside a line, along one axis:
std::int64_t first_inside(float line, float origin, float inv_q) {
  return static_cast<std::int64_t>(std::ceil((line - origin) * inv_q - 0.5f));
}
std::int64_t last_inside(float line, float origin, float inv_q) {
  return static_cast<std::int64_t>(std::floor((line - origin) * inv_q - 0.5f));
}

}  // namespace

void ForwardView::clip_to_corners(const BitImage& img, const PlaneStats& frame,
                                  const Corners& r, std::uint32_t sides) const {
  const float inv_q = 1.0f / qd_;
  const auto w = static_cast<std::int64_t>(img.width()), h = static_cast<std::int64_t>(img.height());
  const float u0 = frame.origin_m.x(), v0 = frame.origin_m.y();
  std::int64_t ya = 0, yb = h - 1, xa = 0, xb = w - 1;
  if (sides & kCornerBottom) ya = std::max<std::int64_t>(ya, first_inside(r.line_m[0], v0, inv_q));
  if (sides & kCornerTop) yb = std::min<std::int64_t>(yb, last_inside(r.line_m[1], v0, inv_q));
  if (sides & kCornerLeft) xa = std::max<std::int64_t>(xa, first_inside(r.line_m[2], u0, inv_q));
  if (sides & kCornerRight) xb = std::min<std::int64_t>(xb, last_inside(r.line_m[3], u0, inv_q));
  if (w == 0) return;
  for (std::int64_t y = 0; y < h; ++y) {
    const auto row = static_cast<std::uint32_t>(y);
    if (y < ya || y > yb || xa > xb) {
      reset_span(img, 0, img.width() - 1u, row);
      continue;
    }
    if (xa > 0) reset_span(img, 0, static_cast<std::uint32_t>(std::min(xa, w) - 1), row);
    if (xb < w - 1) reset_span(img, static_cast<std::uint32_t>(std::max<std::int64_t>(xb + 1, 0)), img.width() - 1u, row);
  }
}

// The clip keeps whole pixels, but the surface ends at the line: the part of a pixel between
// the kept edge row (or column) and the line, positive when the line lies beyond it, times the
// region's pixels in that row (row_px(y)) or column (column_px(x)). Summed over the clipped
// sides, in pixels; without it each side's area is off by up to half a pixel along its length
// (at the coarse pixels of a sparse scan, 0.2-0.3% of a wall).
template <class RowPx, class ColumnPx>
double ForwardView::corner_share(const BitImage& img, const PlaneStats& frame, const Corners& r,
                                 std::uint32_t sides, RowPx row_px, ColumnPx column_px) const {
  const float inv_q = 1.0f / qd_;
  const auto w = static_cast<std::int64_t>(img.width()), h = static_cast<std::int64_t>(img.height());
  const float u0 = frame.origin_m.x(), v0 = frame.origin_m.y();
  auto at = [&](float line, float origin) { return static_cast<double>((line - origin) * inv_q); };
  double share = 0;
  if (sides & kCornerBottom) {
    const std::int64_t y = first_inside(r.line_m[0], v0, inv_q);  // its lower edge: pixel y
    if (y >= 0 && y < h) share += (static_cast<double>(y) - at(r.line_m[0], v0)) * row_px(static_cast<std::uint32_t>(y));
  }
  if (sides & kCornerTop) {
    const std::int64_t y = last_inside(r.line_m[1], v0, inv_q);  // its upper edge: pixel y + 1
    if (y >= 0 && y < h) share += (at(r.line_m[1], v0) - static_cast<double>(y + 1)) * row_px(static_cast<std::uint32_t>(y));
  }
  if (sides & kCornerLeft) {
    const std::int64_t x = first_inside(r.line_m[2], u0, inv_q);
    if (x >= 0 && x < w) share += (static_cast<double>(x) - at(r.line_m[2], u0)) * column_px(static_cast<std::uint32_t>(x));
  }
  if (sides & kCornerRight) {
    const std::int64_t x = last_inside(r.line_m[3], u0, inv_q);
    if (x >= 0 && x < w) share += (at(r.line_m[3], u0) - static_cast<double>(x + 1)) * column_px(static_cast<std::uint32_t>(x));
  }
  return share;
}

// ... of the set pixels of `img`.
double ForwardView::corner_share_px(const BitImage& img, const PlaneStats& frame, const Corners& r,
                                    std::uint32_t sides) const {
  auto row_px = [&](std::uint32_t y) { return static_cast<double>(img.count_row(y)); };
  auto column_px = [&](std::uint32_t x) {
    std::uint32_t n = 0;
    for (std::uint32_t y = 0; y < img.height(); ++y) n += img.get(x, y) ? 1u : 0u;
    return static_cast<double>(n);
  };
  return corner_share(img, frame, r, sides, row_px, column_px);
}

// ... of part `label` of `img`'s labelling (label()'s runs).
double ForwardView::corner_share_px(std::uint32_t label, const BitImage& img, const PlaneStats& frame,
                                    const Corners& r, std::uint32_t sides) const {
  auto count = [&](auto&& px_in) {
    std::uint32_t n = 0;
    for (std::uint32_t k = 0; k < labelled_runs_; ++k) {
      const Run& run = lent_.runs[k];
      if (run.label == label) n += px_in(run);
    }
    return static_cast<double>(n);
  };
  auto row_px = [&](std::uint32_t y) { return count([&](const Run& run) { return run.row == y ? run.end - run.begin : 0u; }); };
  auto column_px = [&](std::uint32_t x) {
    return count([&](const Run& run) { return run.begin <= x && x < run.end ? 1u : 0u; });
  };
  return corner_share(img, frame, r, sides, row_px, column_px);
}

}  // namespace levelscan
