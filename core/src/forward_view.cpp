#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace levelscan {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr float kCoarseQd_m = 0.04f;
constexpr float kMinQd_m = 0.0025f, kMaxQd_m = 0.05f;
/// Pixels of 0.4 sample spacings: neighbouring samples are 2-3 pixels apart, so a 3 x 3 close
/// fills the 1-2 empty pixels between them, while one missing sample column (a frame gap as
/// wide as the spacing) leaves 3-5 empty pixels that it does not bridge.
constexpr float kQdPerSpacing = 0.4f;

/// True extent of a run of `px` pixels: the raster overshoots the sampled surface by about
/// (qD - s) in total (see LevelScanner's area correction).
float extent_m(std::uint32_t px, float qd, float s) {
  return std::max(static_cast<float>(px) * qd - (qd - s), 0.0f);
}

constexpr std::uint32_t kBottom = 1, kTop = 2, kLeft = 4, kRight = 8;

}  // namespace

// Where a plane meets a perpendicular surface, that surface's points at the plane's level lie
// along the corner line and merge into the plane's image: the raster then reaches the corner
// itself, not just the outermost samples, and the boundary correction must not extend it by
// another half spacing. Such a surface shows as points just in front of the plane along that
// side (the floor in front of the wall's foot, say).
std::uint32_t ForwardView::corner_sides(const CloudView& cloud, const PlaneStats& p, float qd,
                                        float lvls) const {
  const float s = p.spacing_m;
  const float tol = std::max(3.0f * qd, s) + 0.01f;
  const float x_near = p.level_m - 4.0f * lvls, x_far = p.level_m - 1.5f * lvls;
  const float y0 = p.bbox_min_m.y(), y1 = p.bbox_max_m.y(), z0 = p.bbox_min_m.z(), z1 = p.bbox_max_m.z();
  std::uint32_t count[4] = {0, 0, 0, 0};
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float x = cloud.x(i);
    if (!(x >= x_near && x <= x_far)) continue;
    const float y = cloud.y(i), z = cloud.z(i);
    const bool in_y = y >= y0 && y <= y1, in_z = z >= z0 && z <= z1;
    if (in_y && std::fabs(z - z0) <= tol) ++count[0];
    if (in_y && std::fabs(z - z1) <= tol) ++count[1];
    if (in_z && std::fabs(y - y0) <= tol) ++count[2];
    if (in_z && std::fabs(y - y1) <= tol) ++count[3];
  }
  // A real surface along the side: at least a fifth of a sample per spacing of its length.
  const float len[4] = {y1 - y0, y1 - y0, z1 - z0, z1 - z0};
  std::uint32_t sides = 0;
  for (int k = 0; k < 4; ++k) {
    if (s > 0 && static_cast<float>(count[k]) >= 0.2f * len[k] / s) sides |= 1u << k;
  }
  return sides;
}

ForwardView::ForwardView(const Capacities& caps) : scanner_(caps) {
  const std::size_t words = caps.max_image_pixels / 64u + caps.max_image_side + 1u;
  mask_words_.resize(words);
  occluder_words_.resize(words);
  scratch_words_.resize(words);
  column_bottom_.resize(caps.max_image_side);
  heights_.resize(caps.max_image_side);
}

ForwardView::~ForwardView() = default;

std::size_t ForwardView::workspace_bytes() const {
  return scanner_.workspace_bytes() +
         (mask_words_.capacity() + occluder_words_.capacity() + scratch_words_.capacity()) *
             sizeof(std::uint64_t) +
         (column_bottom_.capacity() + heights_.capacity()) * sizeof(std::uint32_t);
}

Status ForwardView::auto_params(const CloudView& cloud, const ForwardParams& params,
                                ScanParams& out, float& spacing_m) {
  out = params.scan;
  out.axis = Axis::kX;
  out.project_from_origin = true;  // the forward view's scanner is at the origin
  spacing_m = 0;
  if (!params.auto_tune) return Status::kOk;
  // A coarse pass finds the wall and its sample spacing; the fine pass resolves the spacing.
  ScanParams coarse = out;
  coarse.qD_m = kCoarseQd_m;
  coarse.close_px = 1;
  coarse.open_px = 1;
  coarse.fill_holes_max_m2 = 0;
  coarse.spacing_m = 0;
  coarse.label_points = false;
  const Status s = scanner_.scan(cloud, coarse);
  if (s != Status::kOk && s != Status::kResourceExhausted) return s;
  const PlaneStats* wall = nullptr;
  float extent_u = 0, extent_v = 0;
  for (const PlaneStats& p : scanner_.planes()) {
    if (wall == nullptr || p.area_m2 > wall->area_m2) wall = &p;
    extent_u = std::max(extent_u, static_cast<float>(p.image_width) * kCoarseQd_m);
    extent_v = std::max(extent_v, static_cast<float>(p.image_height) * kCoarseQd_m);
  }
  if (wall == nullptr) return Status::kOk;  // nothing plane-like: keep the given parameters
  spacing_m = wall->spacing_m;
  float qd = std::clamp(kQdPerSpacing * spacing_m, kMinQd_m, kMaxQd_m);
  // Stay inside the image capacity (with room for padding).
  const Capacities& caps = scanner_.capacities();
  const float side = static_cast<float>(caps.max_image_side) - 16.0f;
  qd = std::max({qd, extent_u / side, extent_v / side,
                 std::sqrt(extent_u * extent_v / (0.8f * static_cast<float>(caps.max_image_pixels)))});
  out.qD_m = qd;
  out.close_px = 1;
  out.open_px = 1;
  out.fill_holes_max_m2 = 9.0f * spacing_m * spacing_m;  // up to 3 x 3 missing samples
  return Status::kOk;
}

Status ForwardView::analyse(const CloudView& cloud, const ForwardParams& params,
                            ForwardResult& out) {
  out = ForwardResult{};
  if (const Status v = validate(params.scan); v != Status::kOk) return v;
  ScanParams sp;
  float spacing = 0;
  LEVELSCAN_TRY(auto_params(cloud, params, sp, spacing));
  out.used = sp;
  const Status s = scanner_.scan(cloud, sp);
  if (s != Status::kOk && s != Status::kResourceExhausted) return s;
  find_wall(out);
  if (!out.wall.found) return s;
  const PlaneStats& wall = scanner_.planes()[out.wall.plane];
  out.spacing_m = wall.spacing_m;
  correct_corners(cloud, wall, sp.qD_m, sp.lvlS_m, out.wall.area_m2, out.wall.width_m,
                  out.wall.height_m, out.wall_corners);
  find_leaf(params, out);
  if (out.door.kind == DoorKind::kLeaf) {
    std::uint32_t sides = 0;
    correct_corners(cloud, scanner_.planes()[out.door.plane], sp.qD_m, sp.lvlS_m,
                    out.door.area_m2, out.door.width_m, out.door.height_m, sides);
  } else {
    LEVELSCAN_TRY(find_opening(cloud, params, out));
    if (out.door.kind == DoorKind::kOpening && (out.wall_corners & kBottom)) {
      // The wall's lower edge there is the floor line itself, not samples half a spacing above.
      const float half = 0.5f * wall.spacing_m;
      out.door.height_m -= half;
      out.door.area_m2 -= half * out.door.width_m;
    }
  }
  return s;
}

void ForwardView::find_wall(ForwardResult& out) const {
  const Span<const PlaneStats> planes = scanner_.planes();
  const PlaneStats* wall = nullptr;
  for (const PlaneStats& p : planes) {
    if (wall == nullptr || p.area_m2 > wall->area_m2) wall = &p;
  }
  if (wall == nullptr) return;
  const float qd = out.used.qD_m, s = wall->spacing_m;
  out.wall.found = true;
  out.wall.plane = wall->id;
  out.wall.area_m2 = wall->area_m2;
  out.wall.level_m = wall->mean_m.x();  // where the plane is; dL stays in the plane table
  out.wall.width_m = extent_m(wall->px_max_u - wall->px_min_u + 1u, qd, s);
  out.wall.height_m = extent_m(wall->px_max_v - wall->px_min_v + 1u, qd, s);
}

void ForwardView::correct_corners(const CloudView& cloud, const PlaneStats& p, float qd,
                                  float lvls, float& area, float& width, float& height,
                                  std::uint32_t& sides) const {
  sides = corner_sides(cloud, p, qd, lvls);
  const float half = 0.5f * p.spacing_m;
  const float w0 = width, h0 = height;
  if (sides & kBottom) { area -= half * w0; height -= half; }
  if (sides & kTop) { area -= half * w0; height -= half; }
  if (sides & kLeft) { area -= half * h0; width -= half; }
  if (sides & kRight) { area -= half * h0; width -= half; }
}

void ForwardView::find_leaf(const ForwardParams& params, ForwardResult& out) const {
  const Span<const PlaneStats> planes = scanner_.planes();
  const PlaneStats& wall = planes[out.wall.plane];
  const DoorLimits& lim = params.door;
  const float qd = out.used.qD_m;
  const PlaneStats* best = nullptr;
  for (const PlaneStats& p : planes) {
    if (p.id == wall.id) continue;
    if (p.level_m < wall.level_m - 1.01f * out.used.lvlS_m || p.level_m > wall.level_m + lim.max_recess_m) continue;
    const float w = extent_m(p.px_max_u - p.px_min_u + 1u, qd, p.spacing_m);
    const float h = extent_m(p.px_max_v - p.px_min_v + 1u, qd, p.spacing_m);
    if (w < lim.min_width_m || w > lim.max_width_m || h < lim.min_height_m || h > lim.max_height_m) continue;
    const bool inside = p.bbox_min_m.y() >= wall.bbox_min_m.y() - lim.margin_m &&
                        p.bbox_max_m.y() <= wall.bbox_max_m.y() + lim.margin_m &&
                        p.bbox_max_m.z() <= wall.bbox_max_m.z() + lim.margin_m;
    const bool on_floor = p.bbox_min_m.z() <= wall.bbox_min_m.z() + lim.floor_tolerance_m;
    if (!inside || !on_floor) continue;
    if (best == nullptr || p.area_m2 > best->area_m2) best = &p;
  }
  if (best == nullptr) return;
  out.door.kind = DoorKind::kLeaf;
  out.door.plane = best->id;
  out.door.area_m2 = best->area_m2;
  out.door.level_m = best->mean_m.x();
  out.door.width_m = extent_m(best->px_max_u - best->px_min_u + 1u, qd, best->spacing_m);
  out.door.height_m = extent_m(best->px_max_v - best->px_min_v + 1u, qd, best->spacing_m);
  out.door.center_m = Eigen::Vector2f(0.5f * (best->bbox_min_m.y() + best->bbox_max_m.y()),
                                      0.5f * (best->bbox_min_m.z() + best->bbox_max_m.z()));
}

bool ForwardView::find_notch(const BitImage& mask, const PlaneStats& wall, const DoorLimits& lim,
                             Notch& best) {
  const float qd = params_qd_;
  const float s = wall.spacing_m;
  const std::uint32_t x0 = wall.px_min_u, x1 = wall.px_max_u, y0 = wall.px_min_v, y1 = wall.px_max_v;
  // Lowest wall pixel of every column: a notch is where the wall starts high above its lower edge.
  for (std::uint32_t x = x0; x <= x1; ++x) {
    std::uint32_t b = kNone;
    for (std::uint32_t y = y0; y <= y1; ++y) {
      if (mask.get(x, y)) {
        b = y;
        break;
      }
    }
    column_bottom_[x] = b;
  }
  const auto min_h_px = static_cast<std::uint32_t>(std::ceil(lim.min_height_m / qd));
  bool found = false;
  std::uint32_t x = x0;
  while (x <= x1) {
    if (column_bottom_[x] == kNone || column_bottom_[x] - y0 < min_h_px) {
      ++x;
      continue;
    }
    const std::uint32_t c0 = x;
    std::uint64_t pixels = 0;
    while (x <= x1 && column_bottom_[x] != kNone && column_bottom_[x] - y0 >= min_h_px) {
      pixels += column_bottom_[x] - y0;
      ++x;
    }
    const std::uint32_t c1 = x - 1;
    // Wall on both sides: a notch at the wall's end is where the wall stops, not a doorway.
    if (c0 == x0 || c1 == x1) continue;
    const float width = static_cast<float>(c1 - c0 + 1) * qd + (qd - s);
    // Median notch height over the run.
    const std::uint32_t len = c1 - c0 + 1;
    for (std::uint32_t c = 0; c < len; ++c) heights_[c] = column_bottom_[c0 + c] - y0;
    std::nth_element(heights_.begin(), heights_.begin() + len / 2, heights_.begin() + len);
    const std::uint32_t mid = heights_[len / 2];
    const float height = static_cast<float>(mid) * qd;
    if (width < lim.min_width_m || width > lim.max_width_m || height > lim.max_height_m) continue;
    ++notches_;
    if (!found || pixels > best.pixels) {
      best.col0 = c0;
      best.col1 = c1;
      best.height_px = mid;
      best.pixels = pixels;
      found = true;
    }
  }
  return found;
}

float ForwardView::shadowed_fraction(const CloudView& cloud, const PlaneStats& wall,
                                     const BitImage& mask, const Notch& n) {
  // Project everything well in front of the wall centrally (the scanner is at the origin) onto
  // the wall's level, and see how much of the notch it covers. Coverage is judged in blocks of
  // about three sample spacings, so that an occluder sampled more sparsely than the wall (or at
  // another distance) still covers its shadow.
  const float qd = params_qd_;
  const auto block = static_cast<std::uint32_t>(std::max(4.0f, std::ceil(3.0f * wall.spacing_m / qd)));
  const std::uint32_t bw = mask.width() / block + 1, bh = mask.height() / block + 1;
  const BitImage occ(occluder_words_.data(), bw, bh);
  occ.clear();
  const float inv_q = 1.0f / qd;
  const float xw = wall.level_m;
  const float front = wall.level_m - 2.0f * params_lvls_;
  const auto gu = static_cast<std::int64_t>(std::lround(wall.origin_m.x() / qd));
  const auto gv = static_cast<std::int64_t>(std::lround(wall.origin_m.y() / qd));
  const auto w = static_cast<std::int64_t>(mask.width()), h = static_cast<std::int64_t>(mask.height());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float x = cloud.x(i), y = cloud.y(i), z = cloud.z(i);
    if (!(x > 0.05f && x < front) || !std::isfinite(y) || !std::isfinite(z)) continue;
    const float k = xw / x;
    const std::int64_t cx = static_cast<std::int64_t>(std::floor(y * k * inv_q)) - gu;
    const std::int64_t cy = static_cast<std::int64_t>(std::floor(z * k * inv_q)) - gv;
    if (cx < 0 || cy < 0 || cx >= w || cy >= h) continue;
    occ.set(static_cast<std::uint32_t>(cx) / block, static_cast<std::uint32_t>(cy) / block);
  }
  std::uint64_t covered = 0, total = 0;
  const std::uint32_t y0 = wall.px_min_v;
  for (std::uint32_t x = n.col0; x <= n.col1; ++x) {
    for (std::uint32_t y = y0; y < column_bottom_[x]; ++y) {
      ++total;
      covered += occ.get(x / block, y / block) ? 1u : 0u;
    }
  }
  return total == 0 ? 0.0f : static_cast<float>(covered) / static_cast<float>(total);
}

Status ForwardView::find_opening(const CloudView& cloud, const ForwardParams& params,
                                 ForwardResult& out) {
  const PlaneStats& wall = scanner_.planes()[out.wall.plane];
  params_qd_ = out.used.qD_m;
  params_lvls_ = out.used.lvlS_m;
  notches_ = 0;
  BitImage mask;
  LEVELSCAN_TRY(scanner_.render_plane(wall.id, Span<std::uint64_t>(mask_words_), mask));
  Notch n;
  const bool found = find_notch(mask, wall, params.door, n);
  out.notches = notches_;
  if (!found) return Status::kOk;
  if (shadowed_fraction(cloud, wall, mask, n) > params.door.max_shadowed) {
    ++out.shadowed;
    return Status::kOk;
  }
  const float qd = params_qd_, s = wall.spacing_m;
  const float height = static_cast<float>(n.height_px) * qd;
  out.door.kind = DoorKind::kOpening;
  out.door.plane = kNoPlane;
  out.door.level_m = wall.mean_m.x();
  out.door.width_m = static_cast<float>(n.col1 - n.col0 + 1) * qd + (qd - s);
  out.door.height_m = height;
  // The hole's sides sit (qD - s)/2 further out than its pixels; top and bottom shift alike.
  out.door.area_m2 = static_cast<float>(n.pixels) * qd * qd + (qd - s) * height;
  out.door.center_m = Eigen::Vector2f(
      wall.origin_m.x() + 0.5f * static_cast<float>(n.col0 + n.col1 + 1) * qd,
      wall.origin_m.y() + (static_cast<float>(wall.px_min_v) + 0.5f * static_cast<float>(n.height_px)) * qd);
  return Status::kOk;
}

}  // namespace levelscan
