// Open doorways: door-sized notches in the wall's lower edge that the scanner sees past, and
// the occluders whose shadows are no door.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

#include <Eigen/Geometry>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// A notch that closer objects hide more of than max_shadowed is still a doorway where the scan
/// sees through it from the floor line up to its top (nothing closer, no wall along at least
/// this share of each column) over columns at least kMinSideHiddenLeafShare of min_width_m
/// wide: a box hides a side of it. (One that hides its lower part leaves what a window above a
/// box shows too, and stays a shadow.)
constexpr float kMinSeenThroughShare = 0.9f;

/// Such a run is a doorway when the rays through it meet points beyond the wall for at least
/// kMinSeenBeyond of the samples in each of its halves (lower, upper), and a recessed leaf's
/// hole when points within max_recess_m behind the wall fill kMaxLeafBehindOpening of its
/// samples. (Doorways 88-115% of the wall's density beside them, one the view cuts 61%; a
/// window over a box's shadow 18% in its lower half, one that looks outdoors 0%.)
constexpr double kMinSeenBeyond = 0.5;

constexpr double kMaxLeafBehindOpening = 0.3;

/// The wall's pixels beside a notch that its rays' density is taken from (else the spacing's).
constexpr std::uint64_t kMinDensityBand_px = 2000;

/// Door-sized notches judged per wall (the largest ones are kept).
constexpr std::uint32_t kMaxNotches = 8;

/// f(px, u_m, v_m) for each point of `cloud` well in front of the wall (x in (5 cm, front)) whose
/// ray from the scanner meets the plane x = depth inside `grid`: what stands before the wall,
/// seen at its level.
template <class Pts, class F>
void for_points_in_front(const Pts& cloud, float front, const PixelGrid& grid, float depth, F&& f) {
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float x = cloud.x(i);
    if (!(x > 0.05f && x < front)) continue;
    float u = 0, v = 0;
    Pixel px;
    if (ray_pixel(x, cloud.y(i), cloud.z(i), grid, depth, u, v, px)) f(px, u, v);
  }
}

}  // namespace

std::uint32_t ForwardView::median_bottom(std::uint32_t c0, std::uint32_t c1) {
  const std::uint32_t len = c1 - c0 + 1;
  for (std::uint32_t c = 0; c < len; ++c) heights_[c] = column_bottom_[c0 + c];
  std::nth_element(heights_.begin(), heights_.begin() + len / 2, heights_.begin() + len);
  return heights_[len / 2];
}

std::uint32_t ForwardView::find_notches(const Region& body, float floor_px, const DoorLimits& lim,
                                        float spacing_m, Span<Notch> best) {
  const std::uint32_t x0 = body.min_x, x1 = body.max_x, y1 = body.max_y;
  const auto ystart = static_cast<std::uint32_t>(std::max(0.0f, std::floor(floor_px)));
  const auto strip_px = static_cast<std::uint32_t>(kFloorStripMax_m / qd_);
  // Lowest wall pixel of every column above the floor line, past a thin strip of floor if any.
  for (std::uint32_t x = x0; x <= x1; ++x) {
    std::uint32_t y = ystart, b = kNone;
    while (y <= y1) {
      while (y <= y1 && !body_.get(x, y)) ++y;
      if (y > y1) break;
      std::uint32_t top = y;
      while (top <= y1 && body_.get(x, top)) ++top;
      // Thin runs starting near the floor line are floor seen through the doorway: look above.
      if (top - y <= strip_px && y <= ystart + band_px_ + 1 && top <= y1) {
        y = top;
        continue;
      }
      b = y;
      break;
    }
    column_bottom_[x] = b;
  }
  const float min_h_px = lim.min_height_m / qd_;
  auto notch_h = [&](std::uint32_t x) {
    return column_bottom_[x] == kNone ? -1.0f : static_cast<float>(column_bottom_[x]) - floor_px;
  };
  std::uint32_t found = 0;
  std::uint32_t x = x0;
  while (x <= x1) {
    if (!(notch_h(x) >= min_h_px)) {  // the loop below must take at least this column
      ++x;
      continue;
    }
    const std::uint32_t c0 = x;
    double pixels = 0;
    while (x <= x1 && notch_h(x) >= min_h_px) {
      pixels += static_cast<double>(notch_h(x));
      ++x;
    }
    const std::uint32_t c1 = x - 1;
    // Wall on both sides: a notch at the wall's end is where the wall stops, not a doorway,
    // unless the wall goes on past the view there (the view cuts the doorway).
    if ((c0 == x0 && !continues_past_view(x0, -1)) || (c1 == x1 && !continues_past_view(x1, 1))) {
      continue;
    }
    const float corr = footprint_ > 0 ? 0.0f : qd_ - spacing_m;
    const float width = static_cast<float>(c1 - c0 + 1) * qd_ + corr;
    const float height_px = static_cast<float>(median_bottom(c0, c1)) - floor_px;
    if (width < lim.min_width_m || width > lim.max_width_m || height_px * qd_ > lim.max_height_m) continue;
    ++notches_;
    // Keep the largest ones: when full, the new notch replaces the smallest if it is larger.
    std::uint32_t slot = found;
    if (found == best.size()) {
      slot = 0;
      for (std::uint32_t k = 1; k < found; ++k) {
        if (best[k].pixels < best[slot].pixels) slot = k;
      }
      if (best[slot].pixels >= pixels) continue;
    } else {
      ++found;
    }
    best[slot] = Notch{c0, c1, height_px, pixels};
  }
  return found;
}

ForwardView::Occluders ForwardView::project_occluders(const Points& cloud, const PlaneStats& wall, float floor_m) {
  // Project everything well in front of the wall centrally (the scanner is at the origin) onto
  // the wall's level. Coverage is judged in blocks of about three sample spacings, so that an
  // occluder sampled more sparsely than the wall (or at another distance) still covers its shadow.
  const float spacing = std::max(wall.spacing_m, qd_);
  const auto block = static_cast<std::uint32_t>(
      std::max(static_cast<float>(kMinOcclusionBlock_px), std::ceil(3.0f * spacing / qd_)));
  const std::uint32_t bw = mask_.width() / block + 1, bh = mask_.height() / block + 1;
  if (BitImage::words_for(bw, bh) > occluder_words_.size()) return Occluders{};  // never: sized for it
  const Occluders occ{BitImage(occluder_words_.data(), bw, bh), block};
  occ.blocks.clear();
  const float xw = wall.mean_m.x();
  for_points_in_front(cloud, xw - 2.0f * lvls_, grid_of(wall, qd_, mask_), xw,
                      [&](Pixel px, float, float v_m) {
                        if (v_m >= floor_m) occ.blocks.set(px.x / block, px.y / block);
                      });
  return occ;
}

float ForwardView::shadowed_fraction(const Occluders& occ, const Notch& n, float floor_px) const {
  if (occ.block == 0) return 0;
  std::uint64_t covered = 0, total = 0;
  const auto y0 = static_cast<std::uint32_t>(std::max(0.0f, std::ceil(floor_px)));
  for (std::uint32_t x = n.col0; x <= n.col1; ++x) {
    for (std::uint32_t y = y0; y < column_bottom_[x]; ++y) {
      ++total;
      covered += occ.covers(x, y) ? 1u : 0u;
    }
  }
  return total == 0 ? 0.0f : static_cast<float>(covered) / static_cast<float>(total);
}

bool ForwardView::seen_through(const BitImage& hid, const Notch& n, float floor_px, const DoorLimits& lim,
                               Notch& seen) {
  const auto y0 = static_cast<std::uint32_t>(std::max(0.0f, std::ceil(floor_px)));
  // Thin wall runs at the foot are floor seen through the doorway (find_notches' rule).
  const std::uint32_t strip_top = static_cast<std::uint32_t>(std::max(0.0f, std::floor(floor_px))) + band_px_ + 1 +
                                  static_cast<std::uint32_t>(kFloorStripMax_m / qd_);
  const auto min_cols = static_cast<std::uint32_t>(std::ceil(kMinSideHiddenLeafShare * lim.min_width_m / qd_));
  std::uint32_t best0 = 0, best_len = 0, run0 = n.col0;
  for (std::uint32_t x = n.col0; x <= n.col1 + 1; ++x) {
    bool through = false;
    if (x <= n.col1 && column_bottom_[x] != kNone && column_bottom_[x] > y0) {
      const std::uint32_t top = column_bottom_[x];
      std::uint32_t open = 0;
      for (std::uint32_t y = y0; y < top; ++y) open += !hid.get(x, y) && (!body_.get(x, y) || y < strip_top) ? 1u : 0u;
      through = static_cast<float>(open) >= kMinSeenThroughShare * static_cast<float>(top - y0);
    }
    if (through) continue;
    if (x - run0 > best_len) {
      best0 = run0;
      best_len = x - run0;
    }
    run0 = x + 1;
  }
  if (best_len < std::max(min_cols, 1u)) return false;
  seen = Notch{best0, best0 + best_len - 1, static_cast<float>(median_bottom(best0, best0 + best_len - 1)) - floor_px, 0};
  return seen.height_px * qd_ >= lim.min_height_m;
}

bool ForwardView::seen_beyond(const Points& cloud, const PlaneStats& wall, const BitImage& hid, const Notch& n,
                              float floor_px, float spacing_m, const DoorLimits& lim) const {
  // The rays through a doorway that nothing closer stops meet the room beyond it, in its lower
  // half as in its upper one (where they meet nothing in one half, that half may be a window's
  // over a box's shadow); through a recessed leaf's hole they meet the leaf.
  const PixelGrid grid = grid_of(wall, qd_, mask_);
  const auto y0 = static_cast<std::uint32_t>(std::max(0.0f, std::ceil(floor_px)));
  const auto y1 = std::min(static_cast<std::uint32_t>(std::max(0.0f, floor_px + n.height_px)), mask_.height());
  if (y1 <= y0 + 1) return false;
  const std::uint32_t ymid = y0 + (y1 - y0) / 2;
  // (pixels beyond the field of view, where the view cuts the doorway, hold no rays)
  const bool edged = view_.edged();
  std::uint64_t open_lower = 0, open_upper = 0;
  for (std::uint32_t y = y0; y < y1; ++y) {
    std::uint64_t& open = y < ymid ? open_lower : open_upper;
    for (std::uint32_t x = n.col0; x <= n.col1; ++x) {
      open += !hid.get(x, y) && !body_.get(x, y) && !(edged && view_.outside_px(x, y)) ? 1u : 0u;
    }
  }
  // The wall beside it, the same rows, gives the rays' density there (a pan/tilt grid's spreads
  // out towards the view's edges): its points per pixel of its mask.
  const std::uint32_t band = std::max(8u, (n.col1 - n.col0 + 1) / 4);
  const std::uint32_t l0 = n.col0 > band ? n.col0 - band : 0, r1 = std::min(n.col1 + band, mask_.width() - 1);
  std::uint64_t band_px = 0;
  for (std::uint32_t y = y0; y < y1; ++y) {
    for (std::uint32_t x = l0; x < n.col0; ++x) band_px += body_.get(x, y) ? 1u : 0u;
    for (std::uint32_t x = n.col1 + 1; x <= r1; ++x) band_px += body_.get(x, y) ? 1u : 0u;
  }
  std::uint64_t leaf = 0, lower = 0, upper = 0, band_pts = 0;
  const float xw = wall.mean_m.x(), near = xw + 2.0f * lvls_, recess = xw + lim.max_recess_m;
  for_points_in_depth(cloud, xw - lvls_, std::numeric_limits<float>::max(), [&](std::size_t, float x, float y, float z) {
    float u = 0, v = 0;
    Pixel px;
    if (!ray_pixel(x, y, z, grid, wall.level_m, u, v, px) || px.y < y0 || px.y >= y1 || px.x < l0 || px.x > r1) return;
    if (px.x < n.col0 || px.x > n.col1) {
      band_pts += x <= xw + lvls_ && body_.get(px.x, px.y) ? 1u : 0u;
      return;
    }
    if (x < near) return;
    leaf += x <= recess ? 1u : 0u;
    (px.y < ymid ? lower : upper) += 1;
  });
  const auto s = static_cast<double>(std::max(spacing_m, 1e-4f));
  const double per_px = band_px >= kMinDensityBand_px ? static_cast<double>(band_pts) / static_cast<double>(band_px)
                                                      : qd2() / (s * s);
  const auto share = [&](std::uint64_t hits, std::uint64_t open) {
    return static_cast<double>(hits) >= kMinSeenBeyond * per_px * static_cast<double>(open);
  };
  return static_cast<double>(leaf) < kMaxLeafBehindOpening * per_px * static_cast<double>(open_lower + open_upper) &&
         share(lower, open_lower) && share(upper, open_upper);
}

BitImage ForwardView::hidden_image(const Points& cloud, const PlaneStats& wall, const ScanParams& sp) {
  // Closer points along their rays at the wall's level, splatted as the wall's own sample cells:
  // the cells of one scan's rays tile its view, so these are the pixels the wall's cells would
  // have filled had nothing stood before it.
  const BitImage img(other_words_.data(), mask_.width(), mask_.height());
  img.clear();
  const PixelGrid grid = grid_of(wall, qd_, mask_);
  const float depth = wall.level_m, half = 0.5f * footprint_;
  CellSplat cells(img, grid, depth, half, 0.5f * footprint_tilt_, cell_model_, cell_roll_);
  for_points_in_front(cloud, wall.mean_m.x() - 2.0f * lvls_, grid, depth, [&](Pixel px, float u, float v) {
    img.set(px.x, px.y);
    if (half > 0) cells.add(u, v);
  });
  cells.flush();
  close_open_image(img, BitImage(lent_.image_words.data(), img.width(), img.height()), sp.close_px, 0);
  return img;
}

// Pixels of column x from the floor line up to row `top` that are not wall: unset, or a thin
// run of floor seen through the doorway (the same rule as find_notch).
double ForwardView::hole_pixels_in_column(std::uint32_t x, float floor_px, std::uint32_t top) const {
  const auto ystart = static_cast<std::uint32_t>(std::max(0.0f, std::floor(floor_px)));
  const auto strip_px = static_cast<std::uint32_t>(kFloorStripMax_m / qd_);
  double count = static_cast<double>(std::max(0.0f, std::ceil(floor_px) - floor_px));  // the floor line's own row
  std::uint32_t y = static_cast<std::uint32_t>(std::max(0.0f, std::ceil(floor_px)));
  while (y < top) {
    if (!body_.get(x, y)) {
      ++count;
      ++y;
      continue;
    }
    std::uint32_t end = y;
    while (end < top && body_.get(x, end)) ++end;
    if (end - y <= strip_px && y <= ystart + band_px_ + 1 && end < top) count += end - y;
    y = end;
  }
  return count;
}

Status ForwardView::find_opening(const Points& cloud, const ForwardParams& params,
                                 const Region& body, ForwardResult& out) {
  const PlaneStats& wall = scanner_.planes()[out.wall.plane];
  notches_ = 0;
  // The lower edge: the floor line where there is a floor, else the wall's lowest pixel row.
  const float v0 = wall.origin_m.y();
  const float floor_px = (out.wall_corners & kCornerBottom)
                             ? (out.corner_line_m[0] - v0) / qd_
                             : static_cast<float>(body.min_y);
  // The largest notch that no closer object shadows is the doorway; a box in front of the wall
  // can leave a larger, shadowed one beside it.
  Notch cands[kMaxNotches];
  const std::uint32_t count = find_notches(body, floor_px, params.door, out.spacing_m, Span<Notch>(cands, kMaxNotches));
  out.notches = notches_;
  // Largest first (selection: a handful of candidates).
  for (std::uint32_t i = 0; i < count; ++i) {
    for (std::uint32_t j = i + 1; j < count; ++j) {
      if (cands[j].pixels > cands[i].pixels) std::swap(cands[i], cands[j]);
    }
  }
  // (Without the floor before the wall: a block of it across the floor line would shadow a
  // sliver of every doorway, and one with nothing beyond it is then never seen through.)
  const Occluders occ = count > 0 ? project_occluders(cloud, wall, v0 + floor_px * qd_) : Occluders{};
  BitImage hid;  // drawn when first needed
  auto hidden = [&]() -> const BitImage& {
    if (hid.width() == 0) hid = hidden_image(cloud, wall, out.used);
    return hid;
  };
  std::uint32_t pick = 0;
  float shadowed = 0;
  Notch seen;  // the part of a mostly hidden notch that the scan sees through
  for (; pick < count; ++pick) {
    shadowed = shadowed_fraction(occ, cands[pick], floor_px);
    // Where closer objects hide some of it, what shows must be seen through to the room beyond.
    if (shadowed <= 0) break;
    if (shadowed <= params.door.max_shadowed) {
      if (seen_beyond(cloud, wall, hidden(), cands[pick], floor_px, out.spacing_m, params.door)) break;
    } else if (seen_through(hidden(), cands[pick], floor_px, params.door, seen) &&
               seen_beyond(cloud, wall, hidden(), seen, floor_px, out.spacing_m, params.door)) {
      break;
    }
    ++out.shadowed;
  }
  if (pick == count) return Status::kOk;
  Notch n = cands[pick];
  const bool side_hidden = shadowed > params.door.max_shadowed;
  // Sample cells reach half a spacing into the hole from its sides and top, so the hole's pixels
  // are its area; with point pixels, the sides sit (qD - s)/2 further out than the pixels.
  // The hole is counted pixel by pixel over the notch's columns and a few beyond: a scan whose
  // columns are not quite vertical (a pitched scanner) leaves its sides ragged.
  const float corr = footprint_ > 0 ? 0.0f : qd_ - out.spacing_m;
  const std::uint32_t margin = 4;
  const std::uint32_t xa = n.col0 > body.min_x + margin ? n.col0 - margin : body.min_x;
  const std::uint32_t xb = std::min(n.col1 + margin, body.max_x);
  std::uint32_t top = 0;
  for (std::uint32_t x = n.col0; x <= n.col1; ++x) top = std::max(top, column_bottom_[x]);
  top = std::min(top + margin, body.max_y);
  double hole_px = 0;
  for (std::uint32_t x = xa; x <= xb; ++x) hole_px += hole_pixels_in_column(x, floor_px, top);
  // What closer objects hide of it is no part of what the scan sees.
  std::uint64_t hidden_px = 0;
  if (shadowed > 0) {
    const BitImage& h = hidden();
    for (std::uint32_t y = static_cast<std::uint32_t>(std::max(0.0f, std::ceil(floor_px))); y < top; ++y) {
      for (std::uint32_t x = xa; x <= xb; ++x) hidden_px += !body_.get(x, y) && h.get(x, y) ? 1u : 0u;
    }
  }
  n.pixels = std::max(0.0, hole_px - static_cast<double>(hidden_px));
  // Beside a box that hides a side of it, the doorway's size and place are those of what shows.
  if (side_hidden) {
    n.col0 = seen.col0;
    n.col1 = seen.col1;
    n.height_px = seen.height_px;
  }
  const float height = n.height_px * qd_;
  out.door.kind = DoorKind::kOpening;
  out.door.plane = kNoPlane;
  out.door.level_m = wall.mean_m.x();
  const double width_px = side_hidden ? n.pixels : hole_px;
  out.door.width_m = static_cast<float>(width_px / static_cast<double>(std::max(n.height_px, 1.0f))) * qd_ + corr;
  out.door.height_m = height;
  out.door.area_m2 = static_cast<float>(n.pixels * qd2()) + corr * height;
  out.door.hidden_m2 = static_cast<float>(static_cast<double>(hidden_px) * qd2());
  out.door.center_m = Eigen::Vector2f(
      wall.origin_m.x() + 0.5f * static_cast<float>(n.col0 + n.col1 + 1) * qd_,
      v0 + (floor_px + 0.5f * n.height_px) * qd_);
  return Status::kOk;
}

}  // namespace levelscan
