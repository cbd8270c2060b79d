// The level scanner's API and its level loop: parameters checked, the workspace, a level's
// image, components and planes in turn, and the kept levels' images and points given back.
#include "levelscan/core/level_scanner.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>

#include "level/internal.hpp"
#include "sample_cells.hpp"

namespace levelscan {
using namespace level_detail;  // NOLINT(google-build-using-namespace): the scanner's shared internals

namespace {

/// Bucket capacity: 128 KB of buckets whatever the level capacity.
constexpr std::size_t kMaxBuckets = 4096;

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
