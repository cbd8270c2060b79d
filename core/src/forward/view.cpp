// The forward view's driver: its workspace, the scans, the analysis from the coarse pass to
// the wall and door, and the field of view the wall is clipped to.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>

#include <Eigen/Geometry>

#include "forward/internal.hpp"
#include "sample_tiling.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// Where cells were scaled up (samples that do not tile), each ray that missed the wall clears
/// the wall's mask where it crosses the wall's plane, over half-sides of this share of its own
/// unscaled cell's sides: 0.5, the cell itself, its edges halfway to the neighbouring samples.
constexpr float kRayTrimCell = 0.5f;
/// ... only where the cells were scaled by at least this much (samples in random directions
/// get about 1.8). Cells scaled less overshoot by a small part of a spacing, less than the trim
/// of a jittered grid is off by (rays just past an outline can lie much nearer than a spacing).
constexpr float kMinTrimmedCellScale = 1.5f;
/// The door's outline counts as trimmed with at least this many rays that missed the wall per
/// sample spacing of it, within a spacing of it (a doorway gives about 2, a frame gap about its
/// width over the spacing; none where nothing lies behind the gap).
constexpr float kMinTrimmingRays = 0.5f;

/// The share of its cell each ray that missed the wall trims from cells scaled as `r`'s were (0:
/// no trim; cells along the image's axes: where cells are scaled this much the samples are no
/// grid to have a roll, and a roll leaves them untrimmed).
float trim_share(const ForwardResult& r) {
  return r.cell_scale >= kMinTrimmedCellScale && r.used.cell_roll_rad == 0.0f ? kRayTrimCell : 0.0f;
}

/// Door limits are lengths and a share: finite, not negative, the share at most 1 (a NaN limit
/// once held find_notches() on one column forever).
bool door_limits_ok(const DoorLimits& d) {
  const float v[] = {d.min_width_m, d.max_width_m, d.min_height_m, d.max_height_m,
                     d.max_recess_m, d.floor_tolerance_m, d.margin_m, d.max_shadowed};
  for (const float x : v) {
    if (!(std::isfinite(x) && x >= 0)) return false;
  }
  return d.max_shadowed <= 1.0f;
}

/// Pixels too fine for the image capacity: the finest that fit are bracketed in steps of this
/// factor, then found within kCapacityTolerance, in at most this many tries (each a pass over the
/// buckets of every level).
constexpr float kCapacityGrowth = 1.1f;

constexpr float kCapacityTolerance = 1.01f;

constexpr int kMaxCapacityTries = 48;

/// When a level image does not fit, the fine pass is repeated with pixels this much coarser.
constexpr int kMaxPixelRetries = 3;

constexpr float kPixelRetryGrowth = 1.4f;

}  // namespace

ForwardView::ForwardView(const Capacities& caps)
    : scanner_(caps), lent_(scanner_.label_scratch()), probe_(std::make_unique<detail::TilingProbe>()) {
  // Sized from the scanner's capacities: they are valid even when `caps` were not.
  const Capacities& c = scanner_.capacities();
  const std::size_t words = c.max_image_pixels / 64u + c.max_image_side + 1u;
  // The occlusion image has a bit per block of a plane image (w x h <= 64 * words pixels, sides
  // <= max_image_side): ceil(bw / 64) * bh <= bw * bh / 64 + bh with bw, bh <= side / 4 + 1.
  const std::size_t blocks =
      64u * words / (std::size_t{kMinOcclusionBlock_px} * kMinOcclusionBlock_px) +
      c.max_image_side / 2u + 2u;
  const std::size_t occluder = blocks / 64u + c.max_image_side / kMinOcclusionBlock_px + 8u;
  image_words_.resize(3u * words + occluder);
  std::uint64_t* const w = image_words_.data();
  mask_words_ = Span<std::uint64_t>(w, words);
  body_words_ = Span<std::uint64_t>(w + words, words);
  other_words_ = Span<std::uint64_t>(w + 2u * words, words);
  occluder_words_ = Span<std::uint64_t>(w + 3u * words, occluder);
  column_bottom_.resize(c.max_image_side);
  heights_.resize(c.max_image_side);
  profile_sum_.resize(3u * c.max_image_side + 3u);
  profile_n_.resize(3u * c.max_image_side + 3u);
}

ForwardView::~ForwardView() = default;

std::size_t ForwardView::workspace_bytes() const {
  return scanner_.workspace_bytes() + image_words_.capacity() * sizeof(std::uint64_t) +
         (column_bottom_.capacity() + heights_.capacity() + profile_n_.capacity()) * sizeof(std::uint32_t) +
         profile_sum_.capacity() * sizeof(double) + probe_->bytes() + sizeof(*this);
}

// The scanner dots its matrix's rows with the view's (x, y, z) from left to right. Given the
// channels as (y, z, x) and r's columns in that order it computes (r1 y + r2 z) + r0 x, which is
// Points::turn's r0 x + (r1 y + r2 z) exactly (float addition commutes): the scan sees the very
// coordinates the rest of the analysis computes.
Status ForwardView::scan(const Points& pts, const ScanParams& params) {
  if (!pts.turned) return scanner_.scan(pts.cloud, params);
  const CloudView& c = pts.cloud;
  const CloudView yzx(c.channel(Axis::kY), c.channel(Axis::kZ), c.channel(Axis::kX), c.size(),
                      c.stride());
  Eigen::Matrix3f m;
  m.col(0) = pts.r.col(1);
  m.col(1) = pts.r.col(2);
  m.col(2) = pts.r.col(0);
  return scanner_.scan(yzx, params, m);
}

Status ForwardView::scan_sorted(const Points& pts, const ScanParams& params, bool& sorted) {
  if (sorted) {
    const Status s = scanner_.rescan(params);
    if (s != Status::kInvalidArgument) return s;
  }
  sorted = false;
  return scan(pts, params);
}

// Pixels no finer than the image capacity allows. The coarse pass's levels are the fine pass's
// (the same lvlS and points), so the fine frames can be tried on them exactly. A fixed margin
// under the capacity used to leave pixels up to 1.2x coarser than needed, enough for the 3 x 3
// close to bridge a one-sample frame gap.
void ForwardView::fit_image_capacity(float extent_u, float extent_v, ScanParams& sp) {
  const auto pixels = static_cast<float>(scanner_.capacities().max_image_pixels);
  // The coarse pass projects from the origin (float mode) with the fine pass's levels, so
  // levels_fit answers; were it ever refused, analyse_view's retries still size the pixels.
  bool fit = false;
  if (scanner_.levels_fit(sp, fit) != Status::kOk || fit) return;
  // Bracket the finest fitting qD, from the planes' extents filling the capacity, then halve the
  // bracket (geometrically) down to kCapacityTolerance. What fits nowhere below kMaxQd_m is left
  // to analyse_view's retries.
  ScanParams trial = sp;
  float lo = sp.qD_m;  // does not fit
  float hi = std::min(std::max(lo * kCapacityGrowth, std::sqrt(extent_u * extent_v / pixels)), kMaxQd_m);
  int tries = 0;
  auto fits = [&](float qd) {
    trial.qD_m = qd;
    ++tries;
    return scanner_.levels_fit(trial, fit) == Status::kOk && fit;
  };
  while (!fits(hi)) {
    if (hi >= kMaxQd_m || tries >= kMaxCapacityTries) {
      sp.qD_m = hi;
      return;
    }
    lo = hi;
    hi = std::min(hi * kCapacityGrowth, kMaxQd_m);
  }
  while (hi > lo * kCapacityTolerance && tries < kMaxCapacityTries) {
    const float mid = std::sqrt(lo * hi);
    if (fits(mid)) {
      hi = mid;
    } else {
      lo = mid;
    }
  }
  sp.qD_m = hi;
}

Status ForwardView::analyse(const CloudView& cloud, const ForwardParams& params,
                            ForwardResult& out) {
  out = ForwardResult{};
  scanner_.keep_largest_level({});  // only the scans that render the wall keep its image
  if (const Status v = validate(params.scan); v != Status::kOk) return v;
  auto angle_ok = [](float a) { return a >= 0 && a <= 45; };  // false for NaN
  const bool limits_ok = angle_ok(params.max_yaw_deg) && angle_ok(params.max_pitch_deg) &&
                         angle_ok(params.max_roll_deg) && std::isfinite(params.align_resolution_deg) &&
                         params.align_resolution_deg > 0.001f;
  if ((params.self_align && !limits_ok) || !door_limits_ok(params.door)) return Status::kInvalidArgument;
  // Over capacity, scan as given, so that the points beyond capacity are counted and reported.
  if (!params.self_align || (params.max_yaw_deg == 0 && params.max_pitch_deg == 0) ||
      cloud.size() > scanner_.capacities().max_points) {
    return analyse_view(Points{cloud}, params, out);
  }
  Points aligned;
  LEVELSCAN_TRY(align(cloud, params, out, aligned));
  const float yaw = out.yaw_deg, pitch = out.pitch_deg, roll = out.roll_deg;
  const std::uint32_t scans = out.align_scans;
  const Status s = analyse_view(aligned, params, out);
  out.yaw_deg = yaw;
  out.pitch_deg = pitch;
  out.roll_deg = roll;
  out.align_scans = scans;
  return s;
}

// The largest plane's area (0 for none) of a coarse scan of `sub`, and that plane (the first of
// the largest, which the refits fit) in `wall` when there is one.
float ForwardView::wall_area_at(const Points& sub, const ScanParams& coarse, std::optional<PlaneStats>& wall) {
  wall.reset();
  const Status s = scan(sub, coarse);
  if (s != Status::kOk && s != Status::kResourceExhausted) return 0;
  float best = 0;
  for (const PlaneStats& p : scanner_.planes()) {
    if (!in_front(p)) continue;
    best = std::max(best, p.area_m2);
    if (!wall || p.area_m2 > wall->area_m2) wall = p;
  }
  return best;
}

Status ForwardView::analyse_view(const Points& cloud, const ForwardParams& params, ForwardResult& out) {
  const Status s = find_wall_and_door(cloud, params, out);
  // Cells scaled by f overshoot an outline by about (f - 1) s / 2: the wall's into its door's
  // hole (the floor line is no outline), a flush leaf's into its frame gap. The rays that missed
  // the wall trim that back (trim_by_rays); where they did not (no wall fit, or no rays past the
  // door's outline: a frame gap with nothing behind it), the wall's and the door's sizes are
  // taken back by that much instead. A recessed leaf comes out whole without (its outline is
  // the reveal's shadow or its jambs': 2% small with it), and the wall about it is trimmed by
  // the rays onto the leaf or, where the leaf is too near for that, was cut from the leaf's
  // own points (split_leaf_by_depth).
  const bool recessed = out.door.kind == DoorKind::kLeaf && out.door.level_m - out.wall.level_m >= lvls_;
  const bool trimmed = wall_fitted_ && trim_share(out) > 0;  // (redraw_wall_mask trims after its fit)
  if (out.cell_scale > 1.0f && out.door.kind != DoorKind::kNone &&
      (!trimmed || (!recessed && rays_per_outline_spacing(cloud, out) < kMinTrimmingRays))) {
    const float d = 0.5f * (out.cell_scale - 1.0f) * out.spacing_m;
    DoorReport& door = out.door;
    const float w = door.width_m, h = door.height_m;
    out.wall.area_m2 = std::max(0.0f, out.wall.area_m2 - d * (2.0f * h + w));
    if (door.kind == DoorKind::kOpening) {
      door.area_m2 += d * (2.0f * h + w);
      door.width_m = w + 2.0f * d;
      door.height_m = h + d;
    } else if (!recessed) {
      door.area_m2 = std::max(0.0f, door.area_m2 - d * 2.0f * (w + h));
      door.width_m = std::max(0.0f, w - 2.0f * d);
      door.height_m = std::max(0.0f, h - 2.0f * d);
    }
  }
  return s;
}

Status ForwardView::find_wall_and_door(const Points& cloud, const ForwardParams& params,
                                       ForwardResult& out) {
  ScanParams sp;
  bool sorted = false;
  wall_fitted_ = false;  // (nothing of the last analysis's wall holds for this one)
  LEVELSCAN_TRY(auto_params(cloud, params, sp, out, sorted));
  // The largest plane's image stays in mask_words_ for the wall's render below (mostly that plane).
  scanner_.keep_largest_level(mask_words_);
  Status s = scan_sorted(cloud, sp, sorted);
  // The coarse pass sizes the pixels from its planes' images, but a level without a plane (floor,
  // ceiling and a side wall cut at a slant) can need a larger image; its points would go
  // unscanned (counted). Coarser pixels then, a few times at most, rather than lose them.
  for (int retry = 0; retry < kMaxPixelRetries && params.auto_tune && s == Status::kResourceExhausted &&
                      scanner_.summary().points_unscanned > 0 &&
                      scanner_.summary().levels < scanner_.capacities().max_levels;
       ++retry) {
    sp.qD_m = std::min(sp.qD_m * kPixelRetryGrowth, kMaxQd_m);
    s = scan_sorted(cloud, sp, sorted);
  }
  if (s != Status::kOk && s != Status::kResourceExhausted) return s;
  out.used = sp;
  qd_ = sp.qD_m;
  lvls_ = sp.lvlS_m;
  footprint_ = sp.footprint_rad;
  footprint_tilt_ = footprint_tilt_step(sp);
  cell_model_ = sp.cells;
  cell_roll_ = sp.cell_roll_rad;
  const PlaneStats* wall = choose_wall(scanner_.planes(), lvls_);
  if (wall == nullptr) return s;
  out.wall.found = true;
  out.wall.plane = wall->id;
  out.wall.level_m = wall->mean_m.x();  // where the plane is; dL stays in the plane table
  out.spacing_m = out.step_rad > 0 ? out.step_rad * wall->mean_m.x() : wall->spacing_m;

  // The wall's mask, clipped at its corner lines, with the floor strip's slivers opened away.
  const Corners wc = find_corners(cloud, *wall, out.spacing_m, wall->level_m - 4.0f * lvls_,
                                  wall->level_m - 1.5f * lvls_, true);
  out.wall_corners = wc.sides;
  for (int k = 0; k < 4; ++k) out.corner_line_m[k] = wc.line_m[k];
  LEVELSCAN_TRY(scanner_.render_plane(wall->id, mask_words_, mask_));
  scanner_.keep_largest_level({});  // mask_words_ are the wall's mask from here on
  // Scaled cells overshoot every outline: the rays that missed the wall trim them back.
  if (params.auto_tune) {
    LEVELSCAN_TRY(redraw_wall_mask(cloud, *wall, sp, params.door.min_height_m, trim_share(out), out.cell_scale));
  }
  clip_to_corners(mask_, *wall, wc, wc.sides);
  open_image(mask_, BitImage(lent_.image_words.data(), mask_.width(), mask_.height()), 1);
  // (cloud.r is the identity for a view not turned)
  view_ = params.auto_tune ? ViewRays(field_of_view(cloud.cloud), cloud.r, *wall, qd_) : ViewRays();
  out.fov_clipped_px = clip_to_fov(*wall);
  Parts parts;
  LEVELSCAN_TRY(separate_parts(*wall, wc, params.door, false, out, parts));
  if (!parts.any) {
    out.wall = WallReport{};
    return s;
  }
  const Region body = parts.body;

  // Leaves among the other parts of the wall's level (flush) are judged on the mask labelling,
  // which find_leaf reads before anything relabels.
  find_leaf(cloud, params, body, out);
  // A leaf closer behind the wall than lvlS is in the wall's redrawn mask too (and a level window
  // cut through it may show part of it as a recessed plane): found by its depth, it leaves the wall.
  const bool shallow_leaf = out.door.kind == DoorKind::kLeaf && out.door.plane != wall->id &&
                            out.door.level_m - wall->level_m < lvls_;
  if (wall_fitted_ && (out.door.kind == DoorKind::kNone || shallow_leaf)) split_leaf_by_depth(cloud, params, body, out);
  // A leaf's pixels leave a total whose boundary correction was the whole body's: of a wall a few
  // pixels across, that can be less than nothing.
  out.wall.area_m2 = std::max(out.wall.area_m2, 0.0f);
  if (out.door.kind == DoorKind::kNone) LEVELSCAN_TRY(find_opening(cloud, params, body, out));
  if (out.door.kind != DoorKind::kNone) return s;
  // No door: a flush leaf's frame gap may be bridged over long stretches (see
  // complete_frame_gaps). The parts are told apart once more with its slits carried over the
  // breaks; a flush leaf found so is kept, otherwise the result stays as it was. (Doors found
  // the first way keep their measure: a carried line splits a bridge anywhere across the gap.)
  const ForwardResult first = out;
  LEVELSCAN_TRY(separate_parts(*wall, wc, params.door, true, out, parts));
  if (parts.moat_px > 0) find_leaf(cloud, params, parts.body, out, true);  // (a moat: a leaf cut, so parts)
  out.wall.area_m2 = std::max(out.wall.area_m2, 0.0f);
  if (out.door.kind == DoorKind::kNone) out = first;
  return s;
}

namespace {

/// Beyond tan 80 deg a pan or tilt is no edge of a field of view (a wide or all-round scanner).
constexpr float kFovOpenTan = 5.67f;
/// Pixels the cells of the outermost rays can reach past them, at most (half a cell, up to
/// twice the step straight ahead at the edges of a wide view, plus one).
constexpr float kFovBandCells = 1.0f;
constexpr std::uint32_t kMaxFovBand_px = 8;
/// The field of view's extremes from every k-th point, k up to n / kFovPoints: the outermost
/// rays are whole rows and columns of the grid, so a subsample still holds them.
constexpr std::size_t kFovPoints = 32768;
/// Rays per side of the mask's bounding box tried against the field of view shrunk by
/// kFovProbeMargin_px pixels (more than the border's rays bow between the probes): all inside,
/// and no pixel of the mask can be outside.
constexpr std::uint32_t kFovProbes = 32;
constexpr float kFovProbeMargin_px = 2.0f;

/// Row y of `img` eroded by a (2r + 1)^2 square, pixels beyond the image unset, into `out`.
void erode_row(const BitImage& img, std::uint32_t y, std::uint32_t r, std::uint64_t* out) {
  const std::uint32_t stride = img.stride();
  for (std::uint32_t i = 0; i < stride; ++i) out[i] = ~std::uint64_t{0};
  for (std::int64_t dy = -static_cast<std::int64_t>(r); dy <= static_cast<std::int64_t>(r); ++dy) {
    const std::int64_t yy = static_cast<std::int64_t>(y) + dy;
    if (yy < 0 || yy >= static_cast<std::int64_t>(img.height())) {
      for (std::uint32_t i = 0; i < stride; ++i) out[i] = 0;
      return;
    }
    const std::uint64_t* row = img.row(static_cast<std::uint32_t>(yy));
    for (std::uint32_t i = 0; i < stride; ++i) out[i] &= row[i];
  }
  // Then along the row: a pixel stays when its r neighbours on either side are set.
  for (std::uint32_t k = 0; k < r; ++k) {  // r times by one pixel
    std::uint64_t prev = 0;                  // word i - 1 before this pass
    for (std::uint32_t i = 0; i < stride; ++i) {
      const std::uint64_t w = out[i], next = i + 1 < stride ? out[i + 1] : 0;
      const std::uint64_t left = (w << 1) | (prev >> 63), right = (w >> 1) | (next << 63);
      prev = w;
      out[i] = w & left & right;
    }
  }
}

}  // namespace

ForwardView::FieldOfView ForwardView::field_of_view(const CloudView& raw) {
  const float inf = std::numeric_limits<float>::infinity();
  float plo = inf, phi = -inf, tlo = inf, thi = -inf, vlo = inf, vhi = -inf;
  bool behind = false;
  const std::size_t step = std::max<std::size_t>(1, raw.size() / kFovPoints);
  for (std::size_t i = 0; i < raw.size(); i += step) {
    const float x = raw.x(i), y = raw.y(i), z = raw.z(i);
    if (!(x > 0)) {
      behind = behind || x <= 0;  // (NaN neither)
      continue;
    }
    const float t = y / x, s = z * std::fabs(z) / (x * x + y * y), v = z / x;
    plo = t < plo ? t : plo;
    phi = t > phi ? t : phi;
    tlo = s < tlo ? s : tlo;
    thi = s > thi ? s : thi;
    vlo = v < vlo ? v : vlo;
    vhi = v > vhi ? v : vhi;
  }
  FieldOfView f;
  const float open2 = kFovOpenTan * kFovOpenTan;
  f.pan_lo = !behind && plo > -kFovOpenTan ? plo : -inf;
  f.pan_hi = !behind && phi < kFovOpenTan ? phi : inf;
  f.tilt2_lo = tlo > -open2 ? tlo : -inf;
  f.tilt2_hi = thi < open2 ? thi : inf;
  f.v_lo = vlo > -kFovOpenTan ? vlo : -inf;
  f.v_hi = vhi < kFovOpenTan ? vhi : inf;
  return f;
}

namespace {

/// The tangent t of an edge angle moved inwards by `by_rad` (t_lo up, t_hi down): d tan = (1 + t^2) d angle.
float inwards(float t, float by_rad, bool hi) {
  if (!std::isfinite(t)) return t;
  return hi ? t - by_rad * (1.0f + t * t) : t + by_rad * (1.0f + t * t);
}
float signed_square(float t) { return t * std::fabs(t); }
float signed_root(float s) { return std::copysign(std::sqrt(std::fabs(s)), s); }

}  // namespace

ForwardView::FieldOfView ForwardView::shrink(const FieldOfView& f, float by_rad) {
  FieldOfView g;
  g.pan_lo = inwards(f.pan_lo, by_rad, false);
  g.pan_hi = inwards(f.pan_hi, by_rad, true);
  g.v_lo = inwards(f.v_lo, by_rad, false);
  g.v_hi = inwards(f.v_hi, by_rad, true);
  g.tilt2_lo = std::isfinite(f.tilt2_lo) ? signed_square(inwards(signed_root(f.tilt2_lo), by_rad, false)) : f.tilt2_lo;
  g.tilt2_hi = std::isfinite(f.tilt2_hi) ? signed_square(inwards(signed_root(f.tilt2_hi), by_rad, true)) : f.tilt2_hi;
  return g;
}

ForwardView::ViewRays::ViewRays(const FieldOfView& f, const Eigen::Matrix3f& r, const PlaneStats& wall, float qd)
    : fov(f),
      c0(wall.level_m * r.row(0).transpose()),
      c1(r.row(1).transpose()),
      c2(r.row(2).transpose()),
      origin_m(wall.origin_m),
      qd_m(qd) {}

bool ForwardView::ViewRays::edged() const {
  const float inf = FieldOfView::kInf;
  return !(fov.pan_lo == -inf && fov.pan_hi == inf && fov.tilt2_lo == -inf && fov.tilt2_hi == inf &&
           fov.v_lo == -inf && fov.v_hi == inf);
}

// A ray is outside when it is outside either model's field of view: the rays of a pan/tilt grid
// lie within its extreme z/x as well (the corner rays reach it), and a pinhole's within its
// extreme tilts (its centre column reaches them), so neither model clips the other's rays.
bool ForwardView::ViewRays::outside(const FieldOfView& g, float u, float v) const {
  const Eigen::Vector3f d = c0 + u * c1 + v * c2;
  const float rho2 = d.x() * d.x() + d.y() * d.y(), s = d.z() * std::fabs(d.z());
  return !(d.x() > 0) || d.y() > g.pan_hi * d.x() || d.y() < g.pan_lo * d.x() || s > g.tilt2_hi * rho2 ||
         s < g.tilt2_lo * rho2 || d.z() > g.v_hi * d.x() || d.z() < g.v_lo * d.x();
}

// The mask's pixels are the cells projected along the rays onto the wall's level plane, so a
// pixel whose centre's ray is outside the view holds no sample's point, only the reach of a
// cell. Only pixels near the mask's boundary can lie past the outermost rays: those within
// kFovBandCells cells of an unset pixel are tested.
std::uint32_t ForwardView::clip_to_fov(const PlaneStats& wall) {
  if (!view_.edged() || mask_.width() == 0 || !(qd_ > 0)) return 0;
  const float level = wall.level_m;
  // Most walls lie inside the view: their bounding box's border does, well inside.
  const FieldOfView shrunk = shrink(view_.fov, kFovProbeMargin_px * qd_ / std::max(level, qd_));
  const float u0 = wall.origin_m.x(), v0 = wall.origin_m.y();
  const float u1 = u0 + static_cast<float>(mask_.width()) * qd_, v1 = v0 + static_cast<float>(mask_.height()) * qd_;
  bool inside = true;
  for (std::uint32_t k = 0; k <= kFovProbes && inside; ++k) {
    const float t = static_cast<float>(k) / static_cast<float>(kFovProbes);
    const float u = u0 + t * (u1 - u0), v = v0 + t * (v1 - v0);
    inside = !view_.outside(shrunk, u, v0) && !view_.outside(shrunk, u, v1) && !view_.outside(shrunk, u0, v) &&
             !view_.outside(shrunk, u1, v);
  }
  if (inside) return 0;
  const float cell_px = footprint_ * std::max(level, 0.0f) / qd_;
  const auto band = static_cast<std::uint32_t>(
      std::clamp(std::ceil(kFovBandCells * cell_px) + 1.0f, 1.0f, static_cast<float>(kMaxFovBand_px)));
  std::uint64_t* const inner = other_words_.data();  // (scratch until the parts' image below)
  std::uint32_t cleared = 0;
  for (std::uint32_t y = 0; y < mask_.height(); ++y) {
    erode_row(mask_, y, band, inner);
    std::uint64_t* const row = mask_.row(y);
    for (std::uint32_t i = 0; i < mask_.stride(); ++i) {
      for (std::uint64_t edge = row[i] & ~inner[i]; edge != 0; edge &= edge - 1) {
        const auto b = static_cast<std::uint32_t>(__builtin_ctzll(edge));
        if (!view_.outside_px(i * 64u + b, y)) continue;
        row[i] &= ~(std::uint64_t{1} << b);
        ++cleared;
      }
    }
  }
  return cleared;
}

// Column x at the end of the wall's body (dir -1 left, +1 right): the wall goes on past the view
// when the pixels just beyond its lowest wall pixel (a doorway's lintel) are outside the view.
bool ForwardView::continues_past_view(std::uint32_t x, int dir) const {
  if (!view_.edged() || column_bottom_[x] == kNone) return false;
  const std::int64_t beyond = static_cast<std::int64_t>(x) + 2 * static_cast<std::int64_t>(dir);  // (past the half pixel)
  return view_.outside_px(beyond, column_bottom_[x]);
}

Status ForwardView::label(const BitImage& img, std::uint32_t& count) {
  Labelling lab;
  LEVELSCAN_TRY(label_components(img, lent_.runs, lent_.parent, lent_.row_first_run, lent_.shapes, lab));
  count = lab.components;
  labelled_runs_ = lab.runs;
  return Status::kOk;
}

float ForwardView::region_area(const Region& g, float spacing_m) const {
  const double raster = (static_cast<double>(g.pixels) + g.corner_share_px) * qd2();
  if (footprint_ > 0) return static_cast<float>(raster);  // sample cells: already unbiased
  // Point pixels: the raster overshoots the sampled surface by (qD - s)/2 along its boundary (at
  // least nothing is left of a strip a pixel or two across, as of a plane in the scan's table).
  return static_cast<float>(
      std::max(raster - 0.5 * static_cast<double>(qd_ - spacing_m) * g.edges * static_cast<double>(qd_), 0.0));
}

// The rays that missed the wall (as trim_by_rays takes them) whose crossings with the wall's
// plane lie within a spacing of the door's sides and top, per spacing of that outline.
float ForwardView::rays_per_outline_spacing(const Points& pts, const ForwardResult& r) const {
  const DoorReport& d = r.door;
  const float s = r.spacing_m;
  const float outline = 2.0f * d.height_m + d.width_m;
  if (!(s > 0) || !(outline > 0)) return 0;
  const float u0 = d.center_m.x() - 0.5f * d.width_m, u1 = d.center_m.x() + 0.5f * d.width_m;
  const float v0 = d.center_m.y() - 0.5f * d.height_m, v1 = d.center_m.y() + 0.5f * d.height_m;
  // the grown box above the door's foot, one pixel per spacing
  const PixelGrid grid{u0 - s, v0 + s, 1.0f / s, (u1 - u0) / s + 2.0f, (v1 - v0) / s};
  std::uint32_t n = 0;
  for_points_off_plane(pts, wall_fit_.coef, trim_off_m(), grid, r.wall.level_m,
                       [&](std::size_t, Pixel, double, float u, float v) {
                         n += (u < u0 + s || u > u1 - s || v > v1 - s) ? 1u : 0u;
                       });
  return static_cast<float>(n) * s / outline;
}

}  // namespace levelscan
