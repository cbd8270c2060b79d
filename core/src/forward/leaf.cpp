// Door leaves: a part cut off by its frame gap, or a door-sized plane a little behind the wall.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <optional>

#include <Eigen/Geometry>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// A recessed leaf candidate at about the wall's depth lying over the wall's body more than this
/// is the wall itself.
constexpr float kMaxLeafOverWall = 0.25f;

/// A leaf found by its depth behind the wall (split_leaf_by_depth): the least t statistic of its
/// columns' offset against the rest of the wall's band (searched over every door-wide run, hence
/// the higher bar), of its top (searched within that run) and of its offset against the wall
/// left, right and above it; and its least offset.
constexpr double kMinLeafScore = 8.0;

constexpr double kMinLeafSideScore = 5.0;

constexpr double kMinLeafOffset_m = 0.0015;

/// A leaf's area is at least this share of its box's (a box or a chair may hide some of it).
constexpr float kMinLeafFill = 0.3f;

/// A flush leaf that ends above the floor stands on it when closer objects hide at least this
/// share of the band below it down to the floor line (a box before its lower part) and at most
/// this share of the band is wall; one narrower than a door, when they hide a band as wide as it
/// lacks beside it. Either way its visible part is door, not wall, when it has a lintel: wall
/// within this reach above its top along at least this share of its columns.
constexpr float kMinHiddenLeafShadow = 0.6f;

constexpr float kMaxHiddenLeafWall = 0.02f;

constexpr float kMaxLintelGap_m = 0.1f;

constexpr float kMinLintelShare = 0.8f;

/// A recessed leaf's pixel lies on the wall's body (clear_over_body) when the body holds the
/// pixel it meets along its ray and those this far on every side.
constexpr std::uint32_t kLeafOverBodyDepth_px = 2;

/// The least strip of wall beside such a leaf that its depth is judged against (25 cm where
/// there is room; less beside a door next to a corner).
constexpr float kMinLeafStrip_m = 0.04f;

}  // namespace

void ForwardView::find_leaf(const Points& cloud, const ForwardParams& params, const Region& body,
                            ForwardResult& out, bool flush_only) {
  const DoorLimits& lim = params.door;
  const Span<const PlaneStats> planes = scanner_.planes();
  const PlaneStats& wall = planes[out.wall.plane];
  const float u0 = wall.origin_m.x(), v0 = wall.origin_m.y();
  const float body_y0 = u0 + static_cast<float>(body.min_x) * qd_, body_y1 = u0 + static_cast<float>(body.max_x + 1) * qd_;
  const float body_z0 = v0 + static_cast<float>(body.min_y) * qd_, body_z1 = v0 + static_cast<float>(body.max_y + 1) * qd_;
  // A recessed leaf stands within the wall: the box of all its mask's parts, not the body's
  // alone (a shadow from the floor to the ceiling cuts the wall in two, and the door may be in
  // the smaller part). A part of the wall's own level (of its mask, or a plane of its image) or
  // a plane at about its depth must lie within the body's box: beside it, it is a piece of the
  // wall.
  Region extent = body;
  for (std::uint32_t c = 0; c < mask_regions_; ++c) {
    const ComponentShape& sh = lent_.shapes[c];
    extent.min_x = std::min(extent.min_x, sh.min_x);
    extent.max_x = std::max(extent.max_x, sh.max_x);
    extent.max_y = std::max(extent.max_y, sh.max_y);
  }
  const float wall_y0 = u0 + static_cast<float>(extent.min_x) * qd_, wall_y1 = u0 + static_cast<float>(extent.max_x + 1) * qd_;
  const float wall_z1 = v0 + static_cast<float>(extent.max_y + 1) * qd_;
  float best_area = 0;
  Corners reveal;  // the best recessed leaf's own corner lines
  std::uint32_t flush_part = kNone;  // the best flush leaf's part of the mask labelling
  // The floor line where there is one, else the body's lower edge.
  const float floor_z = (out.wall_corners & kCornerBottom) ? out.corner_line_m[0] : body_z0;
  // The mask's column (m0 = u0, n its width) or row (v0, its height) of metres m, clamped to 0..n.
  auto px = [&](float m, float m0, std::uint32_t n) {
    return static_cast<std::uint32_t>(std::clamp((m - m0) / qd_, 0.0f, static_cast<float>(n)));
  };
  Occluders occ;  // projected when a part first needs it
  bool projected = false;
  // Whether the band [za, zb) x [ya, yb) (metres at the wall's level) beside or below a part
  // stands for a hidden piece of a leaf: mostly hidden by closer objects, and no wall in it above
  // a floor strip (below a window's sill the box leaves wall in sight). With own > 0 the band is
  // the part's own box, holding its own pixels, which are neither.
  auto hidden_band = [&](float ya, float yb, float za, float zb, std::uint32_t own = 0) {
    if (!projected) {
      occ = project_occluders(cloud, wall);
      projected = true;
    }
    if (occ.block == 0) return false;
    const std::uint32_t xa = px(ya, u0, mask_.width()), xb = px(yb, u0, mask_.width());
    const std::uint32_t ya_px = px(za, v0, mask_.height()), yb_px = px(zb, v0, mask_.height());
    const std::uint32_t strip_px = own > 0 ? ya_px : px(za + kFloorStripMax_m, v0, mask_.height());
    std::uint64_t covered = 0, wall_px = 0, total = 0;
    for (std::uint32_t y = ya_px; y < yb_px; ++y) {
      for (std::uint32_t x = xa; x < xb; ++x) {
        ++total;
        covered += occ.covers(x, y) ? 1u : 0u;
        wall_px += y >= strip_px && mask_.get(x, y) ? 1u : 0u;
      }
    }
    if (total <= own || wall_px < own) return false;
    const auto n = static_cast<float>(total - own);
    return static_cast<float>(covered) >= kMinHiddenLeafShadow * n &&
           static_cast<float>(wall_px - own) <= kMaxHiddenLeafWall * n;
  };
  // Whether wall lies just above the top z1 of columns [y0, y1) across most of them: a lintel
  // over a frame gap, not a shadow's edge or a window.
  auto has_lintel = [&](float ya, float yb, float z) {
    const std::uint32_t xa = px(ya, u0, mask_.width()), xb = px(yb, u0, mask_.width());
    const std::uint32_t r0 = px(z, v0, mask_.height()), r1 = px(z + kMaxLintelGap_m, v0, mask_.height());
    std::uint32_t with = 0;
    for (std::uint32_t x = xa; x < xb; ++x) {
      std::uint32_t y = r0;
      while (y < r1 && !mask_.get(x, y)) ++y;
      with += y < r1 ? 1u : 0u;
    }
    return xb > xa && static_cast<float>(with) >= kMinLintelShare * static_cast<float>(xb - xa);
  };
  // Whether the wall's hole in front of a leaf behind it, at depth level_m, is door-wide where
  // the leaf's box [ya, yb) x [za, zb) shows through it: the reveal's jamb hides a side of a leaf
  // seen at a slant, so what shows of it can be narrower than any door. Judged on three rows
  // (30%, 50%, 70% of its height), each a run of no wall through the leaf's centre, with wall at
  // both ends (not the view's edge); the median run at least min_width_m.
  auto hole_door_wide = [&](float ya, float yb, float za, float zb, float level_m) {
    const float k = wall.level_m / level_m;  // the leaf's frame along the rays onto the mask's
    const std::uint32_t w = mask_.width();
    const auto col = static_cast<std::int64_t>(std::floor((k * 0.5f * (ya + yb) - u0) / qd_));
    if (col < 0 || col >= static_cast<std::int64_t>(w)) return false;
    const auto c = static_cast<std::uint32_t>(col);
    std::uint32_t runs[3];
    int n = 0;
    for (const float f : {0.3f, 0.5f, 0.7f}) {
      const std::uint32_t row = px(k * (za + f * (zb - za)), v0, mask_.height());
      if (row >= mask_.height() || mask_.get(c, row)) return false;
      std::uint32_t a = c, b = c;
      while (a > 0 && !mask_.get(a - 1, row)) --a;
      while (b + 1 < w && !mask_.get(b + 1, row)) ++b;
      if (a == 0 || b + 1 == w) return false;
      runs[n++] = b - a + 1;
    }
    std::sort(runs, runs + n);
    const float wide = static_cast<float>(runs[1]) * qd_;
    return wide >= lim.min_width_m && wide <= lim.max_width_m;
  };
  // Judges a door-sized part; true when it is a door candidate (the best one is kept in out).
  auto consider = [&](const Region& g, float gu0, float gv0, std::uint16_t plane, float level_m) {
    const float w = static_cast<float>(g.max_x - g.min_x + 1) * qd_;
    const float h = static_cast<float>(g.max_y - g.min_y + 1) * qd_;
    if (w > lim.max_width_m || h > lim.max_height_m) return false;
    const float y0 = gu0 + static_cast<float>(g.min_x) * qd_, y1 = gu0 + static_cast<float>(g.max_x + 1) * qd_;
    const float z0 = gv0 + static_cast<float>(g.min_y) * qd_, z1 = gv0 + static_cast<float>(g.max_y + 1) * qd_;
    // (a part of the wall's own image, or a plane at about its depth in the next level window)
    const bool own = planes[plane].level_index == wall.level_index || level_m - wall.mean_m.x() < 0.5f * lvls_;
    const bool inside = y0 >= (own ? body_y0 : wall_y0) - lim.margin_m && y1 <= (own ? body_y1 : wall_y1) + lim.margin_m &&
                        z1 <= (own ? body_z1 : wall_z1) + lim.margin_m;
    const float area = region_area(g, out.spacing_m);
    // A leaf stands on the floor, is door-sized and fills most of its box (two strips as far
    // apart, a wide doorway's back-room walls or its jambs, do not). A part of the wall's own
    // level that its frame gap rings above, under a lintel, may show less: where a box hides its
    // middle the rest of its box is hidden, where one hides its lower part it reaches the floor
    // behind the box, and where one hides a side it is wider there. (A plane behind the wall
    // may not: a niche or a window's back above a box looks just like that.)
    if (!inside) return false;
    int lintel = -1;  // has_lintel, worked out once when first asked
    auto ringed = [&] {
      if (lintel < 0) lintel = plane == wall.id && has_lintel(y0, y1, z1) ? 1 : 0;
      return lintel == 1;
    };
    bool partly_hidden = false;
    if (area < kMinLeafFill * w * h) {
      if (!ringed() || !hidden_band(y0, y1, z0, z1, g.pixels)) return false;
      partly_hidden = true;
    }
    float hidden_m = 0;
    if (z0 > body_z0 + lim.floor_tolerance_m || h < lim.min_height_m) {
      if (!ringed() || z0 <= floor_z + lim.floor_tolerance_m || !hidden_band(y0, y1, floor_z, z0)) return false;
      hidden_m = z0 - floor_z;
      partly_hidden = true;
    }
    if (h + hidden_m < lim.min_height_m || h + hidden_m > lim.max_height_m) return false;
    if (w < lim.min_width_m) {
      // Hidden at a side: by a box (a part of the wall's own level, ringed by its frame gap), or
      // by its reveal (a leaf behind the wall).
      const float missing = lim.min_width_m - w, zf = z0 - hidden_m;
      if (w < kMinSideHiddenLeafShare * lim.min_width_m) return false;
      const bool boxed = ringed() && (hidden_band(y0 - missing, y0, zf, z1) || hidden_band(y1, y1 + missing, zf, z1));
      if (!boxed && (own || !hole_door_wide(y0, y1, z0, z1, level_m))) return false;
      partly_hidden = true;
    }
    if (area <= best_area) return true;
    best_area = area;
    out.door.kind = DoorKind::kLeaf;
    out.door.plane = plane;
    out.door.area_m2 = area;
    out.door.level_m = level_m;
    out.door.width_m = w;
    out.door.height_m = h + hidden_m;
    out.door.hidden_m2 = partly_hidden ? std::max(0.0f, w * (h + hidden_m) - area) : 0.0f;  // the rest of its box
    out.door.center_m = Eigen::Vector2f(0.5f * (y0 + y1), 0.5f * (z0 - hidden_m + z1));
    return true;
  };
  // Flush: other parts of the wall's own clipped mask (still labelled from analyse()).
  for (std::uint32_t c = 0; c < mask_regions_; ++c) {
    const ComponentShape& sh = lent_.shapes[c];
    if (sh.min_x == body.min_x && sh.min_y == body.min_y && sh.pixels == body.pixels) continue;
    const Region g{sh.pixels, sh.boundary_edges, sh.min_x, sh.min_y, sh.max_x, sh.max_y};
    // A door-sized part of the wall's mask is a door, not wall, whichever plane is reported.
    const float before = best_area;
    if (!consider(g, u0, v0, wall.id, wall.mean_m.x())) continue;
    out.wall.area_m2 -= region_area(g, out.spacing_m);
    if (best_area > before) flush_part = c;
  }
  if (flush_part != kNone) {
    // The leaf stands up to a few centimetres behind the wall, and its image is the projection
    // onto the wall's level plane along the rays: scaled back to the leaf's own depth.
    const float depth = part_depth(cloud, wall, flush_part);
    if (depth > 0) {
      const float k = depth / wall.level_m;
      out.door.area_m2 *= k * k;
      out.door.width_m *= k;
      out.door.height_m *= k;
      out.door.hidden_m2 *= k * k;
      out.door.level_m = depth;
      out.door.center_m *= k;
    }
  }
  if (flush_only) return;
  // Recessed: planes a little behind the wall, clipped at the floor line like the wall.
  for (const PlaneStats& p : planes) {
    if (p.id == wall.id) continue;
    if (p.mean_m.x() < wall.mean_m.x() - lvls_ || p.mean_m.x() > wall.mean_m.x() + lim.max_recess_m) continue;
    BitImage img;
    if (scanner_.render_plane(p.id, other_words_, img) != Status::kOk) continue;
    // Its own corners (jambs, lintel, the recess's floor) are looked for in the recess in front
    // of it; the floor line is the wall's where the recess shows none.
    // The reveal's points lie strictly between the two planes; the margins keep the planes' own
    // range noise out (2.5 sigma along X), so that a shallow recess still shows its jambs.
    const float margin = std::max(2.5f * std::max(wall.std_m.x(), p.std_m.x()), 0.005f);
    Corners lc = find_corners(cloud, p, out.spacing_m,
                              std::max(wall.mean_m.x() + margin, p.mean_m.x() - 4.0f * lvls_),
                              p.mean_m.x() - margin, false);
    if (!(lc.sides & kCornerBottom) && (out.wall_corners & kCornerBottom)) {
      lc.sides |= kCornerBottom;
      lc.line_m[0] = out.corner_line_m[0];
    }
    clip_to_corners(img, p, lc, lc.sides);
    open_image(img, BitImage(lent_.image_words.data(), img.width(), img.height()), 1);
    std::uint32_t n = 0;
    if (label(img, n) != Status::kOk || n == 0) continue;
    std::uint32_t big = largest_part(Span<const ComponentShape>(lent_.shapes.data(), n));
    // A leaf stands in a hole of the wall: a part at about the wall's depth that, seen along the
    // rays, lies over the wall's body is the wall itself again (a neighbouring level window holds
    // it too).
    if (p.mean_m.x() - wall.mean_m.x() < 0.5f * lvls_ && covers_body(p, big, wall) > kMaxLeafOverWall) continue;
    // The wall's range noise reaches into a shallow recess's level window: its points there,
    // seen along the rays, lie on the wall's body, and join the leaf in tendrils. Cleared, they
    // fall away from it.
    if (clear_over_body(img, p, big, wall) > 0) {
      open_image(img, BitImage(lent_.image_words.data(), img.width(), img.height()), 1);
      if (label(img, n) != Status::kOk || n == 0) continue;
      big = largest_part(Span<const ComponentShape>(lent_.shapes.data(), n));
    }
    const ComponentShape& sh = lent_.shapes[big];
    const float before = best_area;
    (void)consider(Region{sh.pixels, sh.boundary_edges, sh.min_x, sh.min_y, sh.max_x, sh.max_y,
                          corner_share_px(big, img, p, lc, lc.sides)},
                   p.origin_m.x(), p.origin_m.y(), p.id, p.mean_m.x());
    if (best_area > before) reveal = lc;
  }
  if (out.door.kind == DoorKind::kLeaf && out.door.plane != wall.id) {
    out.wall.area_m2 -= static_cast<float>(clear_reveal_spill(wall, reveal, out) * qd2());
  }
}

namespace {
/// The best door-wide run [a, b) of columns by the t statistic of its mean residual against the
/// rest's (prefix sums `sum`, `n` over columns first..last + 1): offset > 0 behind the plane.
struct Step {
  std::uint32_t a = 0, b = 0;
  double offset_m = 0, score = 0;
};
Step best_step(const double* sum, const std::uint32_t* n, std::uint32_t first, std::uint32_t end,
               std::uint32_t min_len, std::uint32_t max_len, std::uint32_t min_points, std::uint32_t grain) {
  Step best;
  const double st = sum[end] - sum[first];
  const std::uint32_t ntotal = n[end] - n[first];
  const auto nt = static_cast<double>(ntotal);
  auto judge = [&](std::uint32_t a, std::uint32_t b) {
    const std::uint32_t ni = n[b] - n[a];
    if (ni < min_points || ntotal - ni < min_points) return;
    const double in = static_cast<double>(ni), out = nt - in;
    const double si = sum[b] - sum[a];
    const double d = si / in - (st - si) / out;
    const double score = d * std::sqrt(in * out / nt);
    if (score > best.score) best = Step{a, b, d, score};
  };
  // Every grain-th edge pair, then each edge alone within a grain of the best.
  for (std::uint32_t a = first; a < end; a += grain) {
    for (std::uint32_t b = a + min_len; b <= std::min(end, a + max_len); b += grain) judge(a, b);
  }
  if (best.b == 0) return best;
  const Step coarse = best;
  for (std::uint32_t a = coarse.a > first + grain ? coarse.a - grain : first; a <= coarse.a + grain && a < coarse.b; ++a) {
    judge(a, coarse.b);
  }
  const std::uint32_t a = best.a;
  for (std::uint32_t b = std::max(a + 1u, coarse.b > grain ? coarse.b - grain : 0u); b <= std::min(end, coarse.b + grain); ++b) {
    judge(a, b);
  }
  return best;
}
/// Moves a step's edge to the middle of the empty columns around it (no points either side of
/// it: the edge lies between the last sample of one surface and the first of the other), when
/// they are at most max_run wide (wider, they are a hole, a shadow, and the edge stays).
std::uint32_t centre_edge(const std::uint32_t* n, std::uint32_t e, std::uint32_t first, std::uint32_t end,
                          std::uint32_t max_run) {
  std::uint32_t lo = e, hi = e;
  while (lo > first && n[lo] == n[lo - 1]) --lo;  // column lo - 1 is empty
  while (hi < end && n[hi + 1] == n[hi]) ++hi;    // column hi is empty
  return hi - lo <= max_run ? (lo + hi + 1u) / 2u : e;
}
}  // namespace

// A flush leaf whose frame gap no ray passed through (on one side or more) joins the wall's
// body. It stands a little behind the wall all the same, so its points' residuals from the
// wall's fitted plane share an offset: the door-wide run of columns (in a band above the floor
// line) whose residuals stand furthest behind the rest's, then the leaf's top as the row where
// that offset ends. Accepted only as a door-sized rectangle on the floor that stands behind the
// wall to its left, right and above alike; its pixels leave the wall for the door.
void ForwardView::split_leaf_by_depth(const Points& cloud, const ForwardParams& params, const Region& body,
                                      ForwardResult& out) {
  const DoorLimits& lim = params.door;
  const PlaneStats& wall = scanner_.planes()[out.wall.plane];
  const PixelGrid grid = grid_of(wall, qd_, body_);
  const std::uint32_t w = body_.width(), h = body_.height();
  if (w == 0 || h == 0 || !(qd_ > 0) || out.spacing_m <= 0) return;
  const Eigen::Vector3d& c = wall_fit_.coef;
  const double sigma = std::max(wall_fit_.sigma_m, 1e-4);
  const auto slab = static_cast<double>(lvls_);
  // Lengths in pixels, clamped so that a tiny qD cannot overflow the cast (or the sums below).
  auto px_of = [&](float m) {
    return static_cast<std::uint32_t>(std::clamp(m / qd_, 0.0f, static_cast<float>(kMaxImageSideLimit)));
  };
  const std::uint32_t floor_row = body.min_y;
  const std::uint32_t band_top = std::min(h, floor_row + px_of(0.8f * lim.min_height_m));
  const std::uint32_t min_pts = 30;
  // The points whose rays meet the body, within lvlS of the plane, are walked once: the columns'
  // pass keeps each one's pixel and residual, in input order, for the rows' pass. They are kept
  // in the lent labelling scratch, free here (find_leaf has relabelled it, and nothing after
  // this reads it): residuals in the bytes of runs, pixels (x | y << 16) in parent. Points
  // beyond that room are walked again from the first one not kept (`resume`), none dropped.
  static_assert(kMaxImageSideLimit <= 1u << 16, "a pixel's x and y fit 16 bits each");
  auto* const kept_r = reinterpret_cast<unsigned char*>(lent_.runs.data());  // memcpy only
  std::uint32_t* const kept_px = lent_.parent.data();
  const std::size_t room = std::min(lent_.runs.size() * sizeof(Run) / sizeof(double), lent_.parent.size());
  std::size_t kept = 0, resume = cloud.size();
  // Columns: prefix sums over the band (entry x + 1 sums columns < x + 1).
  double* sum = profile_sum_.data();
  std::uint32_t* n = profile_n_.data();
  std::fill(sum, sum + w + 1, 0.0);
  std::fill(n, n + w + 1, 0u);
  for_points_near_plane(cloud, 0, c, slab, grid, wall.level_m, [&](std::size_t i, Pixel p, double r, float, float) {
    if (!body_.get(p.x, p.y)) return;
    if (kept < room) {
      std::memcpy(kept_r + kept * sizeof(double), &r, sizeof(double));
      kept_px[kept++] = p.x | p.y << 16;
    } else if (resume == cloud.size()) {
      resume = i;
    }
    if (p.y >= band_top) return;
    sum[p.x + 1] += r;
    ++n[p.x + 1];
  });
  for (std::uint32_t x = 0; x < w; ++x) {
    sum[x + 1] += sum[x];
    n[x + 1] += n[x];
  }
  const Step cols = best_step(sum, n, body.min_x, body.max_x + 1u, px_of(lim.min_width_m),
                              px_of(lim.max_width_m) + 1u, min_pts, std::max(px_of(0.02f), 1u));
  if (cols.b <= cols.a || cols.score < kMinLeafScore * sigma) return;
  const std::uint32_t guard = std::max(px_of(out.spacing_m), 1u), strip = std::max(px_of(0.25f), 4u);
  const std::uint32_t a = centre_edge(n, cols.a, body.min_x, body.max_x + 1u, 2u * guard + 1u);
  const std::uint32_t b = centre_edge(n, cols.b, body.min_x, body.max_x + 1u, 2u * guard + 1u);
  // The wall beside it: strips of up to 25 cm past a sample's guard, both on the body and a
  // guard clear of its edges (the side wall's strip biases the residuals there). A door next to
  // a corner leaves a narrower strip on that side, at least kMinLeafStrip_m.
  if (b <= a) return;
  const std::uint32_t lo = body.min_x + guard, hi = body.max_x + 1u - std::min(guard, body.max_x + 1u);
  const std::uint32_t l_room = a > lo + guard ? a - guard - lo : 0u, r_room = hi > b + guard ? hi - b - guard : 0u;
  const std::uint32_t l_strip = std::min(strip, l_room), r_strip = std::min(strip, r_room);
  const std::uint32_t min_strip = std::max(px_of(kMinLeafStrip_m), 2u);
  if (l_strip < min_strip || r_strip < min_strip) return;
  const std::uint32_t l0 = a - guard - l_strip, l1 = a - guard, r0 = b + guard, r1 = b + guard + r_strip;
  // Rows: within the run (0), in the left strip (1) and in the right one (2).
  const std::size_t rows = std::size_t{h} + 1u;
  double* rsum[3] = {sum, sum + rows, sum + 2u * rows};
  std::uint32_t* rn[3] = {n, n + rows, n + 2u * rows};
  std::fill(sum, sum + 3u * rows, 0.0);
  std::fill(n, n + 3u * rows, 0u);
  auto add_row = [&](Pixel p, double r) {
    const int g = p.x >= a && p.x < b ? 0 : p.x >= l0 && p.x < l1 ? 1 : p.x >= r0 && p.x < r1 ? 2 : -1;
    if (g < 0) return;
    rsum[g][p.y + 1] += r;
    ++rn[g][p.y + 1];
  };
  for (std::size_t k = 0; k < kept; ++k) {
    double r = 0;
    std::memcpy(&r, kept_r + k * sizeof(double), sizeof(double));
    add_row(Pixel{kept_px[k] & 0xffffu, kept_px[k] >> 16}, r);
  }
  for_points_near_plane(cloud, resume, c, slab, grid, wall.level_m, [&](std::size_t, Pixel p, double r, float, float) {
    if (body_.get(p.x, p.y)) add_row(p, r);
  });
  for (int g = 0; g < 3; ++g) {
    for (std::uint32_t y = 0; y < h; ++y) {
      rsum[g][y + 1] += rsum[g][y];
      rn[g][y + 1] += rn[g][y];
    }
  }
  double* rin = rsum[0];
  std::uint32_t* nin = rn[0];
  // The top: the row where the run's offset ends, from the leaf's least height up.
  const std::uint32_t t_lo = floor_row + px_of(lim.min_height_m), t_hi = std::min(h, floor_row + px_of(lim.max_height_m) + 1u);
  if (t_lo >= t_hi) return;
  std::uint32_t top = 0;
  double top_score = 0;
  const double s_all = rin[body.max_y + 1u] - rin[floor_row];
  const std::uint32_t n_all = nin[body.max_y + 1u] - nin[floor_row];
  for (std::uint32_t t = t_lo; t < t_hi && t <= body.max_y; ++t) {
    const std::uint32_t nb = nin[t] - nin[floor_row], na = n_all - nb;
    if (nb < min_pts || na < min_pts) continue;
    const double below = (rin[t] - rin[floor_row]) / nb, above = (s_all - (rin[t] - rin[floor_row])) / na;
    const double d = below - above;
    const double score = d * std::sqrt(static_cast<double>(nb) * na / n_all);
    if (score > top_score) {
      top_score = score;
      top = t;
    }
  }
  if (top == 0 || top_score < kMinLeafSideScore * sigma) return;
  // A leaf stands behind the wall beside it, left and right, and above it alike.
  const std::uint32_t lt = std::min(h, top + guard), ut = std::min(h, top + guard + strip);
  const std::uint32_t ni = nin[top] - nin[floor_row], na = nin[ut] - nin[lt];
  if (ni < min_pts || na < min_pts) return;
  const double leaf = (rin[top] - rin[floor_row]) / ni;
  double offset = leaf - (rin[ut] - rin[lt]) / na;
  double most = offset;
  bool consistent = offset / (sigma * std::sqrt(1.0 / ni + 1.0 / na)) >= kMinLeafSideScore;
  for (int g = 1; g < 3; ++g) {
    const std::uint32_t ns = rn[g][top] - rn[g][floor_row];
    if (ns < min_pts) return;
    const double d = leaf - (rsum[g][top] - rsum[g][floor_row]) / ns;
    consistent = consistent && d / (sigma * std::sqrt(1.0 / ni + 1.0 / ns)) >= kMinLeafSideScore;
    offset = std::min(offset, d);
    most = std::max(most, d);
  }
  if (!consistent || offset < kMinLeafOffset_m || most > 2.5 * offset) return;  // one offset all round
  // The leaf's pixels leave the body.
  const float wm = static_cast<float>(b - a) * qd_, hm = static_cast<float>(top - floor_row) * qd_;
  if (wm < lim.min_width_m || wm > lim.max_width_m || hm < lim.min_height_m || hm > lim.max_height_m) return;
  const float u0 = wall.origin_m.x(), v0 = wall.origin_m.y();
  const Eigen::Vector2f centre(u0 + 0.5f * static_cast<float>(a + b) * qd_, v0 + 0.5f * static_cast<float>(floor_row + top) * qd_);
  if (out.door.kind != DoorKind::kNone) {
    // A leaf already found (a recessed plane): this must be the same one, seen whole.
    const Eigen::Vector2f off = (centre - out.door.center_m).cwiseAbs();
    if (off.x() > 0.5f * out.door.width_m || off.y() > 0.5f * out.door.height_m) return;
  }
  std::uint32_t pixels = 0;
  for (std::uint32_t y = floor_row; y < top; ++y) {
    for (std::uint32_t x = a; x < b; ++x) pixels += body_.get(x, y) ? 1u : 0u;
  }
  // A leaf fills most of its box: a doorway's columns hold only the few points at its edges.
  if (static_cast<float>(pixels) < kMinLeafFill * static_cast<float>(b - a) * static_cast<float>(top - floor_row)) return;
  for (std::uint32_t y = floor_row; y < top; ++y) {
    for (std::uint32_t x = a; x < b; ++x) body_.reset(x, y);
  }
  const double area_px = static_cast<double>(pixels) * qd2();
  out.wall.area_m2 -= static_cast<float>(area_px);
  // Its image is the projection onto the wall's level plane along the rays: scaled back to the
  // leaf's own depth, the offset behind the wall's fitted plane there (the level lies up to half a
  // level step off that plane).
  const float plane_x = static_cast<float>(c.x() + c.y() * static_cast<double>(centre.x()) +
                                           c.z() * static_cast<double>(centre.y()));
  const float depth = plane_x + static_cast<float>(offset);
  const float k = depth / wall.level_m;
  out.door.kind = DoorKind::kLeaf;
  out.door.plane = wall.id;
  out.door.area_m2 = static_cast<float>(area_px) * k * k;
  out.door.width_m = wm * k;
  out.door.height_m = hm * k;
  out.door.hidden_m2 = 0;
  out.door.level_m = depth;
  out.door.center_m = k * centre;
}

// Mean X of the points within the wall's level window whose rays meet part `c` of the mask
// labelling (the wall's level-plane frame); 0 when none does.
float ForwardView::part_depth(const Points& cloud, const PlaneStats& wall, std::uint32_t c) const {
  const Span<const Run> runs(lent_.runs.data(), lent_.row_first_run[mask_.height()]);
  const Span<const std::uint32_t> rows(lent_.row_first_run.data(), mask_.height() + 1u);
  const PixelGrid grid = grid_of(wall, qd_, mask_);
  const float lo = wall.level_m - lvls_, hi = wall.level_m + lvls_;
  // The part's box first: the run search only for the pixels that can be the part's.
  const ComponentShape& box = lent_.shapes[c];
  // A ray that meets the plane more than a pixel beside the box is passed over without the
  // division: y depth against x times the box's edges (x > 0), grown by a pixel and 1e-5 of
  // their size, far beyond the rounding of either form.
  const float depth = wall.level_m;
  float u_lo = grid.u0 + static_cast<float>(box.min_x) * qd_, u_hi = grid.u0 + static_cast<float>(box.max_x + 1u) * qd_;
  float v_lo = grid.v0 + static_cast<float>(box.min_y) * qd_, v_hi = grid.v0 + static_cast<float>(box.max_y + 1u) * qd_;
  const float margin = qd_ + 1e-5f * std::max({std::fabs(grid.u0), std::fabs(grid.v0), std::fabs(u_lo), std::fabs(u_hi),
                                               std::fabs(v_lo), std::fabs(v_hi)});
  u_lo -= margin;
  u_hi += margin;
  v_lo -= margin;
  v_hi += margin;
  double sum = 0;
  std::uint32_t n = 0;
  for_points_in_depth(cloud, lo, hi, [&](std::size_t, float x, float y, float z) {
    if (x > 0 && (y * depth < x * u_lo || y * depth > x * u_hi || z * depth < x * v_lo || z * depth > x * v_hi)) return;
    float u_m = 0, v_m = 0;
    Pixel px;
    if (!ray_pixel(x, y, z, grid, depth, u_m, v_m, px)) return;
    if (px.x < box.min_x || px.x > box.max_x || px.y < box.min_y || px.y > box.max_y) return;
    if (component_at(runs, rows, px.x, px.y) != static_cast<std::int32_t>(c)) return;
    sum += static_cast<double>(x);
    ++n;
  });
  return n == 0 ? 0.0f : static_cast<float>(sum / n);
}

// The fraction of component `c` of the last labelling (in plane p's frame) whose pixel centres,
// projected along the rays onto the wall's plane, fall on the wall's body.
template <class F>
void ForwardView::for_part_on_wall(const PlaneStats& p, std::uint32_t c, const PlaneStats& wall, F&& f) const {
  const PixelGrid grid = grid_of(wall, qd_, body_);
  // The pixel centres stand at p's depth (and the wall at its own), kept off the scanner.
  const float depth = std::max(p.mean_m.x(), lvls_), wall_depth = std::max(wall.mean_m.x(), lvls_);
  for (std::uint32_t r = 0; r < labelled_runs_; ++r) {
    const Run& run = lent_.runs[r];
    if (run.label != c) continue;
    const float zc = p.origin_m.y() + (static_cast<float>(run.row) + 0.5f) * qd_;
    for (std::uint32_t x = run.begin; x < run.end; ++x) {
      const float yc = p.origin_m.x() + (static_cast<float>(x) + 0.5f) * qd_;
      f(x, run.row, pixel_along_ray(depth, yc, zc, grid, wall_depth));
    }
  }
}

float ForwardView::covers_body(const PlaneStats& p, std::uint32_t c, const PlaneStats& wall) const {
  std::uint64_t on = 0, all = 0;
  for_part_on_wall(p, c, wall, [&](std::uint32_t, std::uint32_t, const std::optional<Pixel>& px) {
    ++all;
    if (px && body_.get(px->x, px->y)) ++on;
  });
  return all == 0 ? 0.0f : static_cast<float>(on) / static_cast<float>(all);
}

std::uint32_t ForwardView::clear_over_body(const BitImage& img, const PlaneStats& p, std::uint32_t c,
                                           const PlaneStats& wall) const {
  // Deep in it: the body's closed edge reaches a pixel or so into the hole, the leaf's own cells
  // no further.
  const std::uint32_t d = kLeafOverBodyDepth_px;
  auto deep = [&](const Pixel& q) {
    return q.x >= d && q.y >= d && q.x + d < body_.width() && q.y + d < body_.height() && body_.get(q.x, q.y) &&
           body_.get(q.x - d, q.y) && body_.get(q.x + d, q.y) && body_.get(q.x, q.y - d) && body_.get(q.x, q.y + d);
  };
  std::uint32_t cleared = 0;
  for_part_on_wall(p, c, wall, [&](std::uint32_t x, std::uint32_t y, const std::optional<Pixel>& px) {
    if (!px || !deep(*px)) return;
    img.reset(x, y);
    ++cleared;
  });
  return cleared;
}

std::uint32_t ForwardView::clear_reveal_spill(const PlaneStats& wall, const Corners& reveal,
                                              const ForwardResult& out) {
  const std::uint32_t sides = reveal.sides & (kCornerTop | kCornerLeft | kCornerRight);
  if (sides == 0) return 0;
  const float xw = std::max(wall.mean_m.x(), lvls_);
  auto strip = [&](float line) { return std::fabs(line) * 2.0f * lvls_ / xw + out.spacing_m + qd_; };
  // The doorway: between the jambs (or the leaf's sides) and from the floor to the lintel.
  // A side without a jamb line is bounded by the leaf's visible edge, which is the shadow of the
  // wall's edge: scaled from the leaf's plane to the wall's along the rays it is that edge.
  const float k = xw / std::max(out.door.level_m, xw);
  const float hw = 0.5f * out.door.width_m, hh = 0.5f * out.door.height_m;
  const float y_lo = (sides & kCornerLeft) ? reveal.line_m[2] : k * (out.door.center_m.x() - hw);
  const float y_hi = (sides & kCornerRight) ? reveal.line_m[3] : k * (out.door.center_m.x() + hw);
  const float z_hi = (sides & kCornerTop) ? reveal.line_m[1] : k * (out.door.center_m.y() + hh);
  const float z_lo = k * (out.door.center_m.y() - hh) - strip(z_hi);
  const float u0 = wall.origin_m.x(), v0 = wall.origin_m.y();
  std::uint32_t cleared = 0;
  for (std::uint32_t y = 0; y < body_.height(); ++y) {
    const float zc = v0 + (static_cast<float>(y) + 0.5f) * qd_;
    if (!(zc > z_lo && zc < z_hi)) continue;
    const bool in_lintel = (sides & kCornerTop) && zc > z_hi - strip(z_hi);
    for (std::uint32_t x = 0; x < body_.width(); ++x) {
      const float yc = u0 + (static_cast<float>(x) + 0.5f) * qd_;
      if (!(yc > y_lo && yc < y_hi) || !body_.get(x, y)) continue;
      const bool in_left = (sides & kCornerLeft) && yc < y_lo + strip(y_lo);
      const bool in_right = (sides & kCornerRight) && yc > y_hi - strip(y_hi);
      if (!in_left && !in_right && !in_lintel) continue;
      body_.reset(x, y);
      ++cleared;
    }
  }
  return cleared;
}

}  // namespace levelscan
