// How the scanner sampled the wall: the fine pass's parameters from the coarse pass (spacing,
// angular step, the grid's aspect, its cell model and roll), and the tiling probe's patch.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <optional>

#include "forward/internal.hpp"
#include "sample_tiling.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// The finest pixels the fine pass gets (the coarsest: kMaxQd_m).
constexpr float kMinQd_m = 0.0025f;

/// Pixels of a third of the sample spacing: a frame gap of one missing sample column leaves
/// three empty pixels between the sample cells, which the 3 x 3 close (there for rounding
/// cracks between cells) does not bridge.
constexpr float kQdPerSpacing = 0.33f;

/// A grid's rows (or columns) are found in bins of this share of its mean angular step, when at
/// least kMinGridRows of them lie on the wall; a ratio of the two steps within kSquareGrid of 1
/// counts as a square grid.
constexpr double kGridBinsPerStep = 8.0;

constexpr std::uint32_t kMinGridRows = 8;

constexpr double kSquareGrid = 1.1;

constexpr std::size_t kGridSamplePoints = 16384;

/// Rings of squares the tiling probe tries about the wall plane's mean.
constexpr std::int32_t kTilingProbeRings = 8;

/// Cells that tile less than this are tried turned by the roll of the grid the probe's points lie
/// on, when that grid is clear (the nearest neighbours' mean direction at least
/// kMinGridRollStrength long) and rolled by at least kMinCellRoll_rad (a grid's cells tile to
/// 0.95-1; a grid rolled 30-40 deg gives 0.84-0.90).
constexpr float kTurnedGridShare = 0.98f;

constexpr float kMinGridRollStrength = 0.6f;

constexpr float kMinCellRoll_rad = 0.035f;  // 2 deg

/// Gaps between rows longer than this many bins are missing rows (kept out of the mean gap).
constexpr std::uint32_t kMaxGridGapBins = 256;

/// The step of a grid's rows along one angle, from bits of bins of width bin_rad (bit b: some
/// point's angle lies in bin b): the mean gap between the starts of consecutive runs of set bins,
/// gaps beyond 1.5 times their median being missing rows, then the span of all runs divided
/// evenly. 0 when the runs are not separate rows (longer than 1.5 bins on average, gaps under 2
/// bins, or fewer than kMinGridRows), as for a scan without a grid.
double grid_step_rad(const std::uint64_t* bits, std::uint32_t nbins, double bin_rad) {
  std::uint32_t gaps[kMaxGridGapBins] = {};
  std::uint32_t runs = 0, set = 0, first = 0, prev = 0;
  bool in = false;
  for (std::uint32_t b = 0; b < nbins; ++b) {
    const bool on = ((bits[b >> 6] >> (b & 63u)) & 1u) != 0;
    set += on ? 1u : 0u;
    if (on && !in) {
      if (runs == 0) first = b;
      if (runs > 0 && b - prev < kMaxGridGapBins) ++gaps[b - prev];
      prev = b;
      ++runs;
    }
    in = on;
  }
  if (runs < kMinGridRows || 2 * set > 3 * runs) return 0;
  std::uint32_t counted = 0, median = 0;
  for (std::uint32_t g = 0; g < kMaxGridGapBins; ++g) counted += gaps[g];
  for (std::uint32_t g = 0, acc = 0; g < kMaxGridGapBins; ++g) {
    acc += gaps[g];
    if (2 * acc > counted) {
      median = g;
      break;
    }
  }
  if (median < 2) return 0;
  double sum = 0;
  std::uint32_t n = 0;
  for (std::uint32_t g = median / 2; g < kMaxGridGapBins && 2 * g <= 3 * median; ++g) {
    sum += static_cast<double>(g) * gaps[g];
    n += gaps[g];
  }
  const double span = static_cast<double>(prev - first);
  const double steps = std::round(span / (sum / n));
  return steps >= 1 ? span / steps * bin_rad : 0;
}

/// grid_aspect's sample of a cloud of n points: about kGridSamplePoints of them, chosen by a hash
/// of their coordinates as the scanner measured them (any order of the same points makes the
/// same choice, and a sample cannot alias with the grid as a stride could).
class GridSample {
 public:
  explicit GridSample(std::size_t n)
      : keep_(n <= kGridSamplePoints ? ~std::uint64_t{0} : (std::uint64_t{kGridSamplePoints} << 32) / n) {}
  bool has(float rx, float ry, float rz) const {
    std::uint32_t bx, by, bz;
    std::memcpy(&bx, &rx, 4);
    std::memcpy(&by, &ry, 4);
    std::memcpy(&bz, &rz, 4);
    const std::uint64_t h = (((bx * 0x9E3779B97F4A7C15ull) ^ by) * 0xC2B2AE3D27D4EB4Full ^ bz) * 0x165667B19E3779F9ull;
    return (h >> 32) <= keep_;
  }

 private:
  std::uint64_t keep_;
};

/// The bins bin_grid set: how many along the columns and the rows, and their width.
struct GridBins {
  std::uint32_t cols = 0, rows = 0;
  double bin = 0;
};

/// Bits of bins of width step / kGridBinsPerStep of the sampled points' columns and rows in a grid
/// of `cells`, into the words given; false when the bins do not fit them (or nothing is sampled).
/// each(f) calls f(x, y, z) for the sampled points near the wall, in the scanner's frame, x > 0.
template <class Each>
bool bin_grid(Each&& each, CellModel cells, double step, Span<std::uint64_t> col_words, Span<std::uint64_t> row_words,
              GridBins& g) {
  // The extents first (from the angles' tangents, which grow with them), then the bins.
  const double inf = std::numeric_limits<double>::infinity();
  double tan_col[2] = {inf, -inf}, tan_row[2] = {inf, -inf};
  const bool pinhole = cells == CellModel::kPinhole;
  each([&](float xf, float yf, float zf) {
    const auto x = static_cast<double>(xf), y = static_cast<double>(yf), z = static_cast<double>(zf);
    const double tc = y / x, tr = pinhole ? z / x : z / std::sqrt(x * x + y * y);
    tan_col[0] = std::min(tan_col[0], tc);
    tan_col[1] = std::max(tan_col[1], tc);
    tan_row[0] = std::min(tan_row[0], tr);
    tan_row[1] = std::max(tan_row[1], tr);
  });
  if (!(tan_col[0] <= tan_col[1]) || !(tan_row[0] <= tan_row[1]) || !(step > 0)) return false;
  auto coordinate = [&](double t) { return pinhole ? t : std::atan(t); };
  const double col0 = coordinate(tan_col[0]), row0 = coordinate(tan_row[0]);
  GridBins r;
  r.bin = step / kGridBinsPerStep;
  const double col_bins = (coordinate(tan_col[1]) - col0) / r.bin + 2, row_bins = (coordinate(tan_row[1]) - row0) / r.bin + 2;
  if (!(col_bins < 64.0 * static_cast<double>(col_words.size())) ||
      !(row_bins < 64.0 * static_cast<double>(row_words.size()))) {
    return false;
  }
  r.cols = static_cast<std::uint32_t>(col_bins);
  r.rows = static_cast<std::uint32_t>(row_bins);
  std::uint64_t* const cb = col_words.data();
  std::uint64_t* const rb = row_words.data();
  std::fill(cb, cb + r.cols / 64 + 1, 0);
  std::fill(rb, rb + r.rows / 64 + 1, 0);
  const double inv_bin = 1.0 / r.bin;
  each([&](float x, float y, float z) {
    double col = static_cast<double>(y) / static_cast<double>(x), row = static_cast<double>(z) / static_cast<double>(x);
    if (!pinhole) {  // float angles: their error is far below a bin
      col = static_cast<double>(std::atan2(y, x));
      row = static_cast<double>(std::atan2(z, std::sqrt(x * x + y * y)));
    }
    const auto ic = static_cast<std::uint32_t>(std::clamp((col - col0) * inv_bin, 0.0, col_bins - 1));
    const auto ir = static_cast<std::uint32_t>(std::clamp((row - row0) * inv_bin, 0.0, row_bins - 1));
    cb[ic >> 6] |= std::uint64_t{1} << (ic & 63u);
    rb[ir >> 6] |= std::uint64_t{1} << (ir & 63u);
  });
  g = r;
  return true;
}

// The ratio of the scanner's tilt step to its pan step (or a pinhole's row step to its column
// step), 1 for a square grid or none found: the rows and columns of the grid, read from the
// points near the wall as the scanner measured them (a turned cloud's own coordinates; range
// noise moves a point along its ray, not off its row), binned in g (bin_grid; g.bin 0: none).
// step_rad: the mean step (the square root of their product).
float grid_aspect(const GridBins& g, double step_rad, Span<const std::uint64_t> pan_words,
                  Span<const std::uint64_t> tilt_words) {
  if (!(g.bin > 0)) return 1;
  const double pan = grid_step_rad(pan_words.data(), g.cols, g.bin), tilt = grid_step_rad(tilt_words.data(), g.rows, g.bin);
  if (!(pan > 0) || !(tilt > 0)) return 1;
  // The steps found must agree with the mean step from the wall's area (dropouts make that one
  // larger), or they are not the grid that sampled the wall.
  const double share = pan * tilt / (step_rad * step_rad);
  const double aspect = tilt / pan;
  if (!(share >= 0.5 && share <= 1.5) || (aspect < kSquareGrid && aspect > 1.0 / kSquareGrid)) return 1;
  return static_cast<float>(aspect);
}

// The grid that sampled the wall: a pinhole's when the points' rows lie on a grid in z/x (a depth
// camera's image rows) but not in tilt angle, as a pan/tilt grid's and a lidar's rings do. Over
// a wide view each smears the other's rows: a pinhole's row holds tilts that fall off as
// 1 / sqrt(1 + (y/x)^2) towards its ends. Where both find rows the view is narrow and the two
// cells agree; where neither does there is no grid (the tiling probe sizes those cells); both
// stay pan/tilt. step_rad, step_tan: the mean steps the wall's area gives in either grid.
// bin(model, step, g) bins the sample's points (bin_grid); the chosen grid's bins are left in
// the words and g (g.bin 0 when they did not fit or show no rows).
template <class Bin>
CellModel grid_model(Bin&& bin, double step_rad, double step_tan, Span<const std::uint64_t> row_words, GridBins& g) {
  g = GridBins{};
  if (!bin(CellModel::kPanTilt, step_rad, g)) return CellModel::kPanTilt;
  if (grid_step_rad(row_words.data(), g.rows, g.bin) > 0) return CellModel::kPanTilt;
  GridBins tan;
  if (bin(CellModel::kPinhole, step_tan, tan) && grid_step_rad(row_words.data(), tan.rows, tan.bin) > 0) {
    g = tan;
    return CellModel::kPinhole;
  }
  g = GridBins{};  // neither: no rows, so no aspect either
  return CellModel::kPanTilt;
}

}  // namespace

Status ForwardView::auto_params(const Points& cloud, const ForwardParams& params, ScanParams& out,
                                ForwardResult& res, bool& sorted) {
  float& step_rad = res.step_rad;
  float& tilt_aspect = res.tilt_per_pan_step;
  res.cell_tiling = 0;
  res.cell_scale = 1;
  // This call's coarse pass only: a flag kept across calls once let an untuned call after a tuned
  // one sweep the earlier call's cloud again (fuzzing, session 14).
  sorted = false;
  out = params.scan;
  out.axis = Axis::kX;
  step_rad = params.scan.footprint_rad;
  tilt_aspect = 1;
  if (!params.auto_tune) return Status::kOk;
  out.project_from_origin = true;  // the forward view's scanner is at the origin
  // A coarse pass finds the wall; its points give the scanner's angular step.
  ScanParams coarse = out;
  coarse.qD_m = kCoarseQd_m;
  coarse.close_px = 1;
  coarse.open_px = 1;
  coarse.fill_holes_max_m2 = 0;
  coarse.spacing_m = 0;
  coarse.footprint_rad = 0;
  coarse.label_points = false;  // (nothing reads the coarse labels: the fine pass labels)
  scanner_.keep_largest_level(mask_words_);  // the wall's image (find_wall_and_door renders it)
  const Status s = scan(cloud, coarse);
  if (s != Status::kOk && s != Status::kResourceExhausted) return s;
  sorted = true;
  float extent_u = 0, extent_v = 0;
  for (const PlaneStats& p : scanner_.planes()) {
    extent_u = std::max(extent_u, static_cast<float>(p.image_width) * kCoarseQd_m);
    extent_v = std::max(extent_v, static_cast<float>(p.image_height) * kCoarseQd_m);
  }
  // The wall as the fine pass will choose it: a plane seen through its windows or doorway would
  // give the step at the wrong depth (pixels up to 3x too coarse).
  const PlaneStats* const wall = choose_wall(scanner_.planes(), out.lvlS_m);
  if (wall == nullptr) return Status::kOk;  // nothing plane-like: keep the given parameters
  // Each sample of a pan/tilt grid of step a covers a^2 * J on the wall, J = rho (rho^2 + z^2) / x
  // with rho^2 = x^2 + y^2: the wall's area over the sum of J is a^2. Every point near the wall
  // whose ray meets the wall's image counts, not only the wall plane's own: range noise spreads
  // the wall over two level windows, and the plane holds the points of one.
  BitImage img;
  if (scanner_.render_plane(wall->id, mask_words_, img) != Status::kOk) return Status::kOk;
  const PixelGrid grid = grid_of(*wall, kCoarseQd_m, img);
  const float near_m = wall->mean_m.x() - 2.0f * out.lvlS_m, far_m = wall->mean_m.x() + 2.0f * out.lvlS_m;
  place_tiling_probe(*wall, img, wall->points > 0 ? std::sqrt(wall->area_m2 / static_cast<float>(wall->points)) : 0.0f);
  detail::TilingProbe& probe = *probe_;
  // The points near the wall whose rays meet its image.
  auto near_wall = [&](std::size_t i, float& xf, float& yf, float& zf) {
    xf = cloud.x(i);
    if (!(xf >= near_m && xf <= far_m)) return false;
    yf = cloud.y(i);
    zf = cloud.z(i);
    const std::optional<Pixel> px = pixel_along_ray(xf, yf, zf, grid, wall->level_m);
    return px && img.get(px->x, px->y);
  };
  // One pass for the sum and grid_aspect's sample: the sampled points (in the scanner's frame)
  // are staged in the lent labelling runs' bytes (idle until the next scan, see lent_), in input
  // order; when more than fit, grid_aspect reads the cloud again.
  const GridSample sample(cloud.size());
  const CloudView& raw = cloud.cloud;
  auto* const staged = reinterpret_cast<unsigned char*>(lent_.runs.data());  // memcpy only
  const std::size_t room = lent_.runs.size() * sizeof(Run) / sizeof(StagedPoint);
  std::size_t n_staged = 0;
  // A pinhole's sample of tangent step a covers a^2 x^2 on the wall: the sum of x^2 gives its a.
  double jsum = 0, jsum_tan = 0;
  // J of a chunk of points at a time, in a loop the compiler vectorizes, then added in input
  // order (the sum's latency chain in a register, not behind the staging's stores).
  float jx[kCellChunk], jy[kCellChunk], jz[kCellChunk];
  std::uint32_t nj = 0;
  auto add_j = [&]() {
    double j[kCellChunk], jt[kCellChunk];
    for (std::uint32_t k = 0; k < nj; ++k) {
      const auto x = static_cast<double>(jx[k]), y = static_cast<double>(jy[k]), z = static_cast<double>(jz[k]);
      const double rho2 = x * x + y * y;
      j[k] = std::sqrt(rho2) * (rho2 + z * z) / x;
      jt[k] = x * x;
    }
    double sum = jsum, sum_tan = jsum_tan;
    for (std::uint32_t k = 0; k < nj; ++k) {
      sum += j[k];
      sum_tan += jt[k];
    }
    jsum = sum;
    jsum_tan = sum_tan;
    nj = 0;
  };
  // (copies of the image, its depth and the raw view, which the staging's stores cannot alias)
  const BitImage wall_img = img;
  const float level_m = wall->level_m;
  const CloudView raw_view = raw;
  for_points_in_depth(cloud, near_m, far_m, [&](std::size_t i, float xf, float yf, float zf) {
    float u_m = 0, v_m = 0;
    Pixel px;
    if (!ray_pixel(xf, yf, zf, grid, level_m, u_m, v_m, px) || !wall_img.get(px.x, px.y)) return;
    probe.add(u_m, v_m);
    jx[nj] = xf;
    jy[nj] = yf;
    jz[nj] = zf;
    if (++nj == kCellChunk) add_j();
    const StagedPoint r{raw_view.x(i), raw_view.y(i), raw_view.z(i)};
    if (!(r.x > 0) || !sample.has(r.x, r.y, r.z)) return;
    if (n_staged < room) std::memcpy(staged + n_staged * sizeof(StagedPoint), &r, sizeof(StagedPoint));
    ++n_staged;
  });
  add_j();
  auto each_staged = [&](auto&& f) {
    for (std::size_t k = 0; k < n_staged; ++k) {
      float x = 0, y = 0, z = 0;
      read_staged(staged, k, x, y, z);
      f(x, y, z);
    }
  };
  auto each_read = [&](auto&& f) {
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      float xf = 0, yf = 0, zf = 0;
      const float rx = raw.x(i), ry = raw.y(i), rz = raw.z(i);
      if (!(rx > 0) || !sample.has(rx, ry, rz) || !near_wall(i, xf, yf, zf)) continue;
      f(rx, ry, rz);
    }
  };
  if (jsum <= 0) return Status::kOk;
  // The coarse raster overshoots the sampled surface by (qD - s)/2 along its boundary, s the
  // spacing this estimate gives: a few rounds of both.
  const auto qdc = static_cast<double>(kCoarseQd_m);
  const auto raster = static_cast<double>(wall->raster_area_m2), perim = static_cast<double>(wall->perimeter_m);
  auto mean_step = [&](double j) {
    double step = std::sqrt(raster / j);
    for (int it = 0; it < 3; ++it) {
      const double spacing_m = step * static_cast<double>(wall->mean_m.x());
      step = std::sqrt(std::max(raster - 0.5 * (qdc - spacing_m) * perim, 0.0) / j);
    }
    return step;
  };
  double step = mean_step(jsum);
  // (the bins' bits in the scratch words of the body and the other image, idle until the mask)
  auto bin = [&](CellModel model, double at_step, GridBins& g) {
    return n_staged <= room ? bin_grid(each_staged, model, at_step, body_words_, other_words_, g)
                            : bin_grid(each_read, model, at_step, body_words_, other_words_, g);
  };
  const double step_tan = mean_step(jsum_tan);
  GridBins bins;
  out.cells = grid_model(bin, step, step_tan, other_words_, bins);
  if (out.cells == CellModel::kPinhole) step = step_tan;
  step_rad = static_cast<float>(step);
  tilt_aspect = grid_aspect(bins, step, body_words_, other_words_);
  const float spacing = step_rad * wall->mean_m.x();  // straight ahead
  float qd = std::clamp(kQdPerSpacing * spacing, kMinQd_m, kMaxQd_m);
  out.qD_m = qd;
  out.footprint_rad = step_rad;
  if (tilt_aspect != 1.0f) {  // the cell's area stays step^2
    out.footprint_rad = step_rad / std::sqrt(tilt_aspect);
    out.footprint_tilt_rad = step_rad * std::sqrt(tilt_aspect);
  }
  // Cells that do not tile the wall (random directions, a grid jittered by half a step) overlap
  // and leave gaps: they are enlarged as cell_scale_for_share says, within the valid cells.
  const float widest = std::max(out.footprint_rad, footprint_tilt_step(out));
  res.cell_tiling = probe.share(0.5f * out.footprint_rad, 0.5f * footprint_tilt_step(out), out.cells);
  // A grid rolled against the levelled cloud (a scanner rolled about its forward axis): cells
  // along the u and v axes overlap its cells and leave gaps, as random samples' do. Cells turned
  // with the grid tile it.
  out.cell_roll_rad = 0;
  if (res.cell_tiling > 0 && res.cell_tiling < kTurnedGridShare) {
    float strength = 0;
    const float roll = probe.grid_roll(spacing, strength);
    if (strength >= kMinGridRollStrength && std::fabs(roll) >= kMinCellRoll_rad) {
      const float turned = probe.share(0.5f * out.footprint_rad, 0.5f * footprint_tilt_step(out), out.cells, roll);
      if (turned > res.cell_tiling) {
        out.cell_roll_rad = roll;
        res.cell_tiling = turned;
      }
    }
  }
  res.cell_scale = std::max(1.0f, std::min(detail::cell_scale_for_share(res.cell_tiling), kMaxFootprint_rad / widest));
  out.footprint_rad *= res.cell_scale;
  out.footprint_tilt_rad *= res.cell_scale;
  out.close_px = 1;
  out.open_px = 1;
  out.fill_holes_max_m2 = 9.0f * spacing * spacing;  // up to 3 x 3 missing samples
  fit_image_capacity(extent_u, extent_v, out);
  return Status::kOk;
}

// The patch is kPatchSpacings spacings a side (the larger where it fits) with a margin of 1.5
// (cells reach half a spacing and more off axis), inside a square of coarse pixels that are wall
// all over; the squares tried step out from the plane's mean in rings of half a square, up to
// kTilingProbeRings.
void ForwardView::place_tiling_probe(const PlaneStats& wall, const BitImage& img, float spacing_m) {
  detail::TilingProbe& probe = *probe_;
  probe.begin(0, 0, 0, 0, 0);  // (none)
  if (!(spacing_m > 0) || img.width() == 0 || img.height() == 0) return;
  const auto w = static_cast<std::int32_t>(img.width()), h = static_cast<std::int32_t>(img.height());
  for (const float spacings : detail::TilingProbe::kPatchSpacings) {
    const float side_m = spacings * spacing_m, margin_m = 1.5f * spacing_m;
    const float block = std::ceil((side_m + 2.0f * margin_m) / kCoarseQd_m) + 1.0f;
    if (!(block <= static_cast<float>(std::min(img.width(), img.height())))) continue;
    const auto b = static_cast<std::int32_t>(block);
    auto all_set = [&](std::int32_t x0, std::int32_t y0) {
      if (x0 < 0 || y0 < 0 || x0 + b > w || y0 + b > h) return false;
      for (std::int32_t y = y0; y < y0 + b; ++y) {
        for (std::int32_t x = x0; x < x0 + b; ++x) {
          if (!img.get(static_cast<std::uint32_t>(x), static_cast<std::uint32_t>(y))) return false;
        }
      }
      return true;
    };
    const float cu = (wall.mean_m.y() - wall.origin_m.x()) / kCoarseQd_m - 0.5f * block;
    const float cv = (wall.mean_m.z() - wall.origin_m.y()) / kCoarseQd_m - 0.5f * block;
    const std::int32_t stride = std::max(1, b / 2);
    const auto x_mid = static_cast<std::int32_t>(std::lround(std::clamp(cu, 0.0f, static_cast<float>(w - b))));
    const auto y_mid = static_cast<std::int32_t>(std::lround(std::clamp(cv, 0.0f, static_cast<float>(h - b))));
    for (std::int32_t ring = 0; ring <= kTilingProbeRings; ++ring) {
      for (std::int32_t dy = -ring; dy <= ring; ++dy) {
        for (std::int32_t dx = -ring; dx <= ring; ++dx) {
          if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
          const std::int32_t x0 = x_mid + dx * stride, y0 = y_mid + dy * stride;
          if (!all_set(x0, y0)) continue;
          const float pad = 0.5f * (block * kCoarseQd_m - side_m);
          probe.begin(wall.origin_m.x() + static_cast<float>(x0) * kCoarseQd_m + pad,
                      wall.origin_m.y() + static_cast<float>(y0) * kCoarseQd_m + pad, side_m, margin_m, wall.level_m);
          return;
        }
      }
    }
  }
}

}  // namespace levelscan
