#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <limits>
#include <new>
#include <optional>

#include <Eigen/Geometry>

#include "int_floor.hpp"
#include "sample_cells.hpp"
#include "sample_tiling.hpp"

namespace levelscan {
namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr float kCoarseQd_m = 0.04f;
constexpr float kMinQd_m = 0.0025f, kMaxQd_m = 0.05f;
/// Pixels of a third of the sample spacing: a frame gap of one missing sample column leaves
/// three empty pixels between the sample cells, which the 3 x 3 close (there for rounding
/// cracks between cells) does not bridge.
constexpr float kQdPerSpacing = 0.33f;
/// A run of wall pixels this thin at the bottom of a column is a strip of the floor, not wall.
constexpr float kFloorStripMax_m = 0.15f;
/// A part of the wall's redrawn mask that overlaps none of the wall plane's pixels is still wall
/// when it is at least this share of the plane's height and this wide: a piece a box's shadow cut off.
constexpr float kWallPieceHeightShare = 0.9f;
constexpr float kMinWallPieceWidth_m = 0.2f;
/// A part of that mask is wall too when it is at least this wide and tall (a crossing of the floor
/// or a side wall with the wall's plane is a thin strip) and less tall than a door (a flush leaf
/// cut off by its frame gap is judged as a door): a piece of wall that windows and box shadows
/// ring, inside the plane's box or beside it (beyond a shadow from floor almost to ceiling).
constexpr float kMinWallIsland_m = 0.1f;
/// Corner lines: the mean of the surface's points taken again this many times, each in a window
/// about the last mean, from this many bins of the points near the side.
constexpr int kCornerRecentrings = 2;
constexpr std::uint32_t kCornerBins = 384;
/// The alignment search scans a subsample of about this many points (half of the 30000 it had
/// found as well in the generated-scene sweeps; 10000 lost walls); it stops stepping at
/// align_resolution_deg, at least kAlignSearchStop_deg, and leaves the rest to a plane fit on
/// the wall's points.
constexpr std::size_t kAlignPoints = 15000;
/// The wall's fit in the analysis (redraw_wall_mask) from a subsample of about this many points.
constexpr std::size_t kWallFitPoints = 30000;
constexpr float kAlignSearchStop_deg = 0.5f;
/// Angles whose scan areas the alignment remembers (more than it scans but for odd limits).
constexpr std::uint32_t kAlignMaxSeen = 64;
/// The search's first step: a third of the limits, at most this (wider limits reach further
/// out, but a scanner within the usual few degrees is searched the same way).
constexpr float kAlignFirstStep_deg = 4.0f;
/// The plane fits that refine the search: two, and more while the last one still moved the
/// angles by at least kAlignRefitMove_deg (a wall the search left degrees off fills its level
/// window only in a band, and a fit from that band turns only part of the way).
constexpr int kAlignMaxRefits = 6;
constexpr float kAlignRefitMove_deg = 0.1f;
/// A first fit that moves the search's angles by more than this sends the search out again, with
/// first steps of kAlignRetryStep_deg (scanners within a few degrees move by under 2).
constexpr float kAlignFarOff_deg = 3.0f;
constexpr float kAlignRetryStep_deg = 4.0f;
/// A last fit whose robust sigma exceeds this share of lvlS also sends the search out again: the
/// points about the plane of a wall seen square lie within the range noise (at most 0.40 lvlS in
/// 140 generated scenes), those of a turned wall's band spread over the level window.
constexpr double kAlignMaxWallSigma = 0.8;
/// Above this share of lvlS a last fit's sigma sends it to a search over tilts (fit_wall_plane),
/// whose fits replace it when their sigma is below kAlignTiltSearchGain times its own.
constexpr double kAlignTiltSearchSigma = 0.4;
constexpr double kAlignTiltSearchGain = 0.8;
/// The fits from the square view are kept without a search (see align) when their plane's area
/// is at least this share of the square view's largest (the largest plane's area wobbles by a
/// few percent between angles a tenth of a degree apart; a fit gone to a smaller surface loses
/// more).
constexpr float kAlignFastAreaShare = 0.95f;
/// The wall's plane fit: least-squares passes, each within this many robust sigmas.
constexpr int kFitPasses = 5;
constexpr double kFitCut = 1.5;
/// Roll from up to this many horizontal surfaces with at least this share of the largest's area,
/// which must agree within kRollSpread_deg; fits with a robust sigma above kRollMaxSigma lvlS
/// are not surfaces (see fit_roll).
constexpr std::uint32_t kRollSurfaces = 4;
constexpr float kRollSurfaceShare = 0.25f;
constexpr double kRollSpread_deg = 0.3;
constexpr double kRollMaxSigma = 0.4;
/// Rolled by more than about 4 deg, a floor 4 m wide spans several coarse level windows and
/// every plane of the Z scan is a strip too narrow (in height) for its fit to find its slope:
/// none passes kRollMaxSigma. Then the first estimate is the roll, in steps of this within the
/// limit, about which the layer of one level window's thickness through the largest plane holds
/// the most points (search_roll): half a step off, a 5 m floor rises by 2.2 cm, so the fits from
/// there see it within one or two windows. Searched rolls under kRollSearchMin_deg are no rolled
/// floor split into strips (strips' fits work up to 3-4 deg): the fits failed for want of a
/// horizontal surface, and none is corrected, as without the search.
constexpr double kRollSearchStep_deg = 0.5;
constexpr float kRollSearchMin_deg = 2.0f;
/// The layer's offset about the largest plane's mean is searched within +-this (its mean is off
/// the surface by its slope times the shift of the walls' points in the window, a few cm) in
/// bins of a sixth of the layer.
constexpr double kRollSearchBand_m = 0.15;
constexpr std::uint32_t kRollSearchBinsPerLayer = 6;
constexpr std::uint32_t kRollSearchBins = 256;
/// A grid's rows (or columns) are found in bins of this share of its mean angular step, when at
/// least kMinGridRows of them lie on the wall; a ratio of the two steps within kSquareGrid of 1
/// counts as a square grid.
constexpr double kGridBinsPerStep = 8.0;
constexpr std::uint32_t kMinGridRows = 8;
constexpr double kSquareGrid = 1.1;
constexpr std::size_t kGridSamplePoints = 16384;
/// A wall fit that may have settled on a band searches the densest layer over tilts of
/// +-kTiltSearchSteps steps in both slopes: coarse ones (+-3 deg), then fine ones about the best.
constexpr int kTiltSearchSteps = 4;
constexpr double kTiltSearchCoarse = 0.0131;  // tan 0.75 deg
constexpr double kTiltSearchFine = 0.0022;    // tan 0.125 deg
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
/// Occlusion is judged in blocks of at least this many pixels a side.
constexpr std::uint32_t kMinOcclusionBlock_px = 4;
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
/// A recessed leaf candidate at about the wall's depth lying over the wall's body more than this
/// is the wall itself.
constexpr float kMaxLeafOverWall = 0.25f;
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
/// Pixels too fine for the image capacity: the finest that fit are bracketed in steps of this
/// factor, then found within kCapacityTolerance, in at most this many tries (each a pass over the
/// buckets of every level).
constexpr float kCapacityGrowth = 1.1f;
constexpr float kCapacityTolerance = 1.01f;
constexpr int kMaxCapacityTries = 48;
/// When a level image does not fit, the fine pass is repeated with pixels this much coarser.
constexpr int kMaxPixelRetries = 3;
constexpr float kPixelRetryGrowth = 1.4f;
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
/// Of a leaf a box hides at its side at least this share of min_width_m shows (a strip of wall
/// between a shadow and a corner does not make a door).
constexpr float kMinSideHiddenLeafShare = 0.5f;
/// A recessed leaf's pixel lies on the wall's body (clear_over_body) when the body holds the
/// pixel it meets along its ray and those this far on every side.
constexpr std::uint32_t kLeafOverBodyDepth_px = 2;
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
/// The least strip of wall beside such a leaf that its depth is judged against (25 cm where
/// there is room; less beside a door next to a corner).
constexpr float kMinLeafStrip_m = 0.04f;
/// The largest plane seen through a nearer one (its doorway, its windows) gives way to that one as
/// the wall when the nearer plane has at least this share of its area (or, through windows, all
/// of its area scaled to the nearer plane's depth: see analyse_view).
constexpr float kMinWallShareSeenThrough = 0.5f;
/// ... and its pixels lie at least this far beyond the farther plane's box, along the rays, to its
/// left, right and above (a window can stand 10-15 cm below the ceiling).
constexpr float kSeenThroughMargin_m = 0.05f;
/// The wall is in front of the scanner, at least this far: a plane behind it (a 360-degree
/// scan's back wall) is no wall, nor one nearer (the platform's own body; and projected along
/// the rays, a level window's strips of the floor and ceiling right below and above the
/// scanner spread into a large, false plane).
constexpr float kMinWallLevel_m = 0.5f;
/// Door-sized notches judged per wall (the largest ones are kept).
constexpr std::uint32_t kMaxNotches = 8;

bool in_front(const PlaneStats& p) { return p.level_m >= kMinWallLevel_m; }

/// A level image's pixel grid: pixel (i, j) covers origin + [i, i + 1) x [j, j + 1) qD (Eq. 9).
/// Its size as floats, which ray_pixel compares with (converted once, not per point).
struct PixelGrid {
  float u0 = 0, v0 = 0, inv_q = 0;
  float width = 0, height = 0;
};

// The wall among a scan's planes (nullptr for none): the largest in front, unless it is seen
// through a nearer plane. A wall that occluders shadow can show less than the room behind it
// through its doorway, and a plane far behind its windows spreads over more than the windows'
// area: the largest plane is then one seen through a nearer plane, whose box, along the rays,
// holds it with that plane's pixels to its left, right and above. The nearer plane is the wall.
const PlaneStats* choose_wall(Span<const PlaneStats> planes, float lvls_m) {
  const float margin_m = kSeenThroughMargin_m;
  const PlaneStats* wall = nullptr;
  // planes() is {planes_.data(), count}: never null with a nonzero count (the analyzer cannot
  // see that the workspace vectors are sized in the constructor).
  for (const PlaneStats& p : planes) {  // NOLINT(clang-analyzer-core.NullDereference)
    if (in_front(p) && (wall == nullptr || p.area_m2 > wall->area_m2)) wall = &p;
  }
  if (wall == nullptr) return nullptr;
  const PlaneStats* around = nullptr;
  for (const PlaneStats& q : planes) {
    if (!in_front(q) || q.mean_m.x() > wall->mean_m.x() - 2.0f * lvls_m) continue;
    // Large enough: half the farther plane's area, or as the scanner sees them (the farther one
    // scaled to the nearer's depth) at least all of it (seen through windows, a plane far behind
    // spreads over more square metres than they have; a box's face in front of the wall covers
    // less of the view than the wall).
    const float k = q.mean_m.x() / wall->mean_m.x();
    if (q.area_m2 < kMinWallShareSeenThrough * wall->area_m2 && q.area_m2 < k * k * wall->area_m2) continue;
    const bool holds = k * wall->bbox_min_m.y() >= q.bbox_min_m.y() + margin_m &&
                       k * wall->bbox_max_m.y() <= q.bbox_max_m.y() - margin_m &&
                       k * wall->bbox_max_m.z() <= q.bbox_max_m.z() - margin_m;
    if (holds && (around == nullptr || q.area_m2 > around->area_m2)) around = &q;
  }
  return around != nullptr ? around : wall;
}

PixelGrid grid_of(const PlaneStats& plane, float qd_m, const BitImage& img) {
  return PixelGrid{plane.origin_m.x(), plane.origin_m.y(), 1.0f / qd_m, static_cast<float>(img.width()),
                   static_cast<float>(img.height())};
}

struct Pixel {
  std::uint32_t x = 0, y = 0;
};

/// The pixel of `grid`, laid on the plane x = depth_m, that the ray from the scanner (at the
/// origin) through (x, y, z) meets, in px; false when the ray misses the grid or x is not
/// positive. Also gives where the ray meets that plane, (u_m, v_m) = (y, z) depth_m / x, when it
/// does. (A test with an out-parameter: the hot loops' std::optional went through the stack.)
inline bool ray_pixel(float x, float y, float z, const PixelGrid& grid, float depth_m, float& u_m, float& v_m,
                      Pixel& px) {
  if (!(x > 0)) return false;
  const float k = depth_m / x;
  u_m = y * k;
  v_m = z * k;
  const float u = (u_m - grid.u0) * grid.inv_q;
  const float v = (v_m - grid.v0) * grid.inv_q;
  // Pixel floor(u): floor(u) >= 0 iff u >= 0, and floor(u) < n iff u < n for an integer n, so
  // u itself is compared (as floats: NaN and huge values miss instead of overflowing a cast) and
  // then truncated, which is the floor there (no libm floor call on baseline x86-64).
  if (!(u >= 0 && v >= 0 && u < grid.width && v < grid.height)) return false;
  px = Pixel{static_cast<std::uint32_t>(u), static_cast<std::uint32_t>(v)};
  return true;
}

/// ray_pixel as an optional, for loops that need no (u_m, v_m).
std::optional<Pixel> pixel_along_ray(float x, float y, float z, const PixelGrid& grid, float depth_m) {
  float u_m = 0, v_m = 0;
  Pixel px;
  if (!ray_pixel(x, y, z, grid, depth_m, u_m, v_m, px)) return std::nullopt;
  return px;
}

using detail::cell_half_sides;
using detail::turned_cell_rows;
using detail::kCellChunk;

/// Sample cell edges in pixels are clamped to +-2^24 first: beyond that floats are integers, so
/// the clamp commutes with floor and ceil (and keeps a cell that holds no pixel centre empty), and
/// then int32 arithmetic gives the int64 floor's spans in loops that vectorize (the scalar int64
/// floor and ceil, detail::floor_i64 / ceil_i64, took most of the splat's time). NaN goes to
/// -2^24, as floor_i64 sends it to its low end. (Two loops: the clamp and the floor in one did
/// not vectorize.)
constexpr float kEdgeBound = 16777216.0f;  // 2^24
inline float bounded_edge(float x) { return std::min(std::max(-kEdgeBound, x), kEdgeBound); }
/// floor(c) for |c| <= 2^24.
inline std::int32_t floor_i32(float c) {
  const auto t = static_cast<std::int32_t>(c);
  return t - static_cast<std::int32_t>(c < static_cast<float>(t));
}

/// The pixel spans of n <= kCellChunk sample cells from their bounded edges in pixels (pixel j's
/// centre at j + 0.5): e[0] = -(x low), e[1] = x high, e[2] = -(y low), e[3] = y high, negated
/// where ceil is taken (ceil(x) = -floor(-x), NaN included). Gives columns span[0]..span[1] and
/// rows span[2]..span[3] whose centres a cell holds, clamped to the image (0..wmax, 0..hmax);
/// rows 1..0 for a cell that holds none. For finite edges, low <= high (as the cells' are), the
/// very spans of the int64 floor and ceil and an int64 clamp.
void cell_spans(const float (*e)[kCellChunk], std::uint32_t n, std::int32_t wmax, std::int32_t hmax,
                std::uint32_t (*span)[kCellChunk]) {
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::int32_t x0 = -floor_i32(e[0][i]), x1 = floor_i32(e[1][i]);
    const std::int32_t y0 = -floor_i32(e[2][i]), y1 = floor_i32(e[3][i]);
    const std::int32_t empty = -static_cast<std::int32_t>((x1 < x0) | (y1 < y0));  // all ones
    span[0][i] = static_cast<std::uint32_t>(std::min(std::max(x0, 0), wmax));
    span[1][i] = static_cast<std::uint32_t>(std::min(std::max(x1, 0), wmax));
    span[2][i] = static_cast<std::uint32_t>((std::min(std::max(y0, 0), hmax) & ~empty) | (empty & 1));
    span[3][i] = static_cast<std::uint32_t>(std::min(std::max(y1, 0), hmax) & ~empty);
  }
}

/// Sets columns x0..x1 of rows y0..y1 (y0 > y1: none): the column masks once for all rows.
void set_block(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y0, std::uint32_t y1) {
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  if (w0 != w1) {  // (a cell across a word boundary: rare)
    for (std::uint32_t y = y0; y <= y1; ++y) img.set_span(x0, x1, y);
    return;
  }
  const std::uint64_t m = (~std::uint64_t{0} << (x0 & 63u)) & (~std::uint64_t{0} >> (63u - (x1 & 63u)));
  for (std::uint32_t y = y0; y <= y1; ++y) img.row(y)[w0] |= m;
}

/// Splats the sample cells of points (u, v) on the plane x = depth into an image, as the scanner
/// does (sample_cells.hpp), a chunk of points at a time; flush() splats what is left.
class CellSplat {
 public:
  CellSplat(const BitImage& img, const PixelGrid& grid, float depth, float half_u, float half_v, CellModel cells,
            float roll_rad)
      : img_(img), grid_(grid), half_u_(half_u), half_v_(half_v), cells_(cells), roll_(roll_rad),
        wmax_(static_cast<std::int32_t>(img.width() - 1u)), hmax_(static_cast<std::int32_t>(img.height() - 1u)) {
    std::fill(k_, k_ + kCellChunk, depth);
  }
  void add(float u, float v) {
    u_[n_] = u;
    v_[n_] = v;
    if (++n_ == kCellChunk) flush();
  }
  void flush() {
    float hus[kCellChunk], hvs[kCellChunk], e[4][kCellChunk];
    if (roll_.turned()) {
      float gu[kCellChunk], gv[kCellChunk];
      roll_.to_grid(u_, v_, n_, gu, gv);
      cell_half_sides(cells_, gu, gv, k_, half_u_, half_v_, n_, hus, hvs);
      for (std::uint32_t i = 0; i < n_; ++i) {
        turned_cell_rows(roll_, (u_[i] - grid_.u0) * grid_.inv_q - 0.5f, (v_[i] - grid_.v0) * grid_.inv_q - 0.5f,
                         hus[i] * grid_.inv_q, hvs[i] * grid_.inv_q, wmax_, hmax_,
                         [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) { img_.set_span(x0, x1, y); });
      }
      n_ = 0;
      return;
    }
    std::uint32_t span[4][kCellChunk];
    cell_half_sides(cells_, u_, v_, k_, half_u_, half_v_, n_, hus, hvs);
    for (std::uint32_t i = 0; i < n_; ++i) {
      const float hu = hus[i], hv = hvs[i];
      e[0][i] = bounded_edge(-((u_[i] - hu - grid_.u0) * grid_.inv_q - 0.5f));
      e[1][i] = bounded_edge((u_[i] + hu - grid_.u0) * grid_.inv_q - 0.5f);
      e[2][i] = bounded_edge(-((v_[i] - hv - grid_.v0) * grid_.inv_q - 0.5f));
      e[3][i] = bounded_edge((v_[i] + hv - grid_.v0) * grid_.inv_q - 0.5f);
    }
    cell_spans(e, n_, wmax_, hmax_, span);
    for (std::uint32_t i = 0; i < n_; ++i) set_block(img_, span[0][i], span[1][i], span[2][i], span[3][i]);
    n_ = 0;
  }

 private:
  const BitImage& img_;
  const PixelGrid& grid_;
  float half_u_, half_v_;
  CellModel cells_;
  detail::CellRoll roll_;
  std::int32_t wmax_, hmax_;
  float u_[kCellChunk] = {}, v_[kCellChunk] = {}, k_[kCellChunk] = {};
  std::uint32_t n_ = 0;
};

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

/// for_points_near_plane's loop, for turned points or for the cloud's own (each loop with only
/// its own arithmetic: in one loop the rotation's nine floats pushed the rest to the stack).
template <bool kTurned, class Pts, class F>
void walk_near_plane(const Pts& pts, std::size_t first, const Eigen::Vector3d& coef, double slab,
                     const PixelGrid& grid_in, float depth_m, F& f) {
  const PixelGrid grid = grid_in;  // a copy f's stores cannot alias: kept in registers
  const double c0 = coef.x(), c1 = coef.y(), c2 = coef.z();
  const CloudView& c = pts.cloud;
  // Points::turn's rows, in its order: r(row, 0) x + (r(row, 1) y + r(row, 2) z).
  const Eigen::Matrix3f& m = pts.r;
  const float r00 = m(0, 0), r01 = m(0, 1), r02 = m(0, 2);
  const float r10 = m(1, 0), r11 = m(1, 1), r12 = m(1, 2);
  const float r20 = m(2, 0), r21 = m(2, 1), r22 = m(2, 2);
  for (std::size_t i = first, n = pts.size(); i < n; ++i) {
    float x = c.x(i), y = c.y(i), z = c.z(i);
    if constexpr (kTurned) {
      const float sx = x, sy = y, sz = z;
      x = r00 * sx + (r01 * sy + r02 * sz);
      y = r10 * sx + (r11 * sy + r12 * sz);
      z = r20 * sx + (r21 * sy + r22 * sz);
    }
    const double r = static_cast<double>(x) - (c0 + c1 * static_cast<double>(y) + c2 * static_cast<double>(z));
    if (!(std::fabs(r) <= slab)) continue;
    float u = 0, v = 0;
    Pixel px;
    if (!ray_pixel(x, y, z, grid, depth_m, u, v, px)) continue;
    f(i, px, r, u, v);
  }
}

/// Walks the points i >= first of `pts` (in input order) that lie within `slab` of the plane
/// x = coef . (1, y, z) and whose rays meet `grid` laid on x = depth_m: calls f(i, pixel, r, u,
/// v), r = x - coef . (1, y, z) in double, (u, v) where the ray meets x = depth_m. The loops of redraw_wall_mask and
/// split_leaf_by_depth, one definition so that both keep the very same arithmetic.
/// (fit_wall_plane's for_near keeps its own: it projects only when given an image.)
template <class Pts, class F>
void for_points_near_plane(const Pts& pts, std::size_t first, const Eigen::Vector3d& coef, double slab,
                           const PixelGrid& grid, float depth_m, F&& f) {
  if (pts.turned) {
    walk_near_plane<true>(pts, first, coef, slab, grid, depth_m, f);
  } else {
    walk_near_plane<false>(pts, first, coef, slab, grid, depth_m, f);
  }
}

/// for_points_in_depth's loop, for turned points or for the cloud's own (as walk_near_plane).
template <bool kTurned, class Pts, class F>
void walk_depth(const Pts& pts, float lo_m, float hi_m, F& f) {
  const CloudView c = pts.cloud;  // a copy f's stores cannot alias
  const Eigen::Matrix3f& m = pts.r;  // Points::turn's rows, in its order
  const float r00 = m(0, 0), r01 = m(0, 1), r02 = m(0, 2);
  const float r10 = m(1, 0), r11 = m(1, 1), r12 = m(1, 2);
  const float r20 = m(2, 0), r21 = m(2, 1), r22 = m(2, 2);
  for (std::size_t i = 0, n = pts.size(); i < n; ++i) {
    const float sx = c.x(i);
    float x = sx;
    if constexpr (kTurned) x = r00 * sx + (r01 * c.y(i) + r02 * c.z(i));
    if (!(x >= lo_m && x <= hi_m)) continue;
    float y = c.y(i), z = c.z(i);
    if constexpr (kTurned) {
      const float sy = y, sz = z;
      y = r10 * sx + (r11 * sy + r12 * sz);
      z = r20 * sx + (r21 * sy + r22 * sz);
    }
    f(i, x, y, z);
  }
}

/// Calls f(i, x, y, z) for the points i of `pts` (in input order) with lo_m <= x <= hi_m: the
/// coordinates Points gives, y and z worked out only for those points; one loop for turned
/// points and one for the cloud's own (Points checked `turned` per coordinate).
template <class Pts, class F>
void for_points_in_depth(const Pts& pts, float lo_m, float hi_m, F&& f) {
  if (pts.turned) {
    walk_depth<true>(pts, lo_m, hi_m, f);
  } else {
    walk_depth<false>(pts, lo_m, hi_m, f);
  }
}

/// Clears pixels x0..x1 (inclusive) of row y: BitImage::set_span's counterpart.
void reset_span(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y) {
  std::uint64_t* r = img.row(y);
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  const std::uint64_t m0 = ~std::uint64_t{0} << (x0 & 63u);
  const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (x1 & 63u));
  if (w0 == w1) {
    r[w0] &= ~(m0 & m1);
    return;
  }
  r[w0] &= ~m0;
  for (std::uint32_t i = w0 + 1; i < w1; ++i) r[i] = 0;
  r[w1] &= ~m1;
}

/// Whether any of pixels x0..x1 (inclusive) of row y is set.
bool span_any(const BitImage& img, std::uint32_t x0, std::uint32_t x1, std::uint32_t y) {
  const std::uint64_t* r = img.row(y);
  const std::uint32_t w0 = x0 >> 6, w1 = x1 >> 6;
  const std::uint64_t m0 = ~std::uint64_t{0} << (x0 & 63u);
  const std::uint64_t m1 = ~std::uint64_t{0} >> (63u - (x1 & 63u));
  if (w0 == w1) return (r[w0] & m0 & m1) != 0;
  if ((r[w0] & m0) != 0 || (r[w1] & m1) != 0) return true;
  for (std::uint32_t i = w0 + 1; i < w1; ++i) {
    if (r[i] != 0) return true;
  }
  return false;
}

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

/// A point of a staged copy (grid_aspect's sample, fit_wall_plane's points): three floats.
struct StagedPoint {
  float x, y, z;
};

/// Point k of a staged copy, float by float (a whole-struct copy went through the stack, and the
/// loads waited on it).
inline void read_staged(const unsigned char* staged, std::size_t k, float& x, float& y, float& z) {
  const unsigned char* const q = staged + k * sizeof(StagedPoint);
  std::memcpy(&x, q + offsetof(StagedPoint, x), sizeof(float));
  std::memcpy(&y, q + offsetof(StagedPoint, y), sizeof(float));
  std::memcpy(&z, q + offsetof(StagedPoint, z), sizeof(float));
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

/// Rz(yaw) * Ry(pitch), the self-alignment's rotation about the scanner.
Eigen::Matrix3f alignment_rotation(float yaw_deg, float pitch_deg) {
  const float kDeg = 3.14159265358979f / 180.0f;
  return (Eigen::AngleAxisf(yaw_deg * kDeg, Eigen::Vector3f::UnitZ()) *
          Eigen::AngleAxisf(pitch_deg * kDeg, Eigen::Vector3f::UnitY()))
      .toRotationMatrix();
}

Eigen::Matrix3f roll_rotation(float roll_deg) {
  const float kDeg = 3.14159265358979f / 180.0f;
  return Eigen::AngleAxisf(roll_deg * kDeg, Eigen::Vector3f::UnitX()).toRotationMatrix();
}

}  // namespace

Eigen::Matrix3f forward_rotation(float yaw_deg, float pitch_deg, float roll_deg) {
  return roll_rotation(roll_deg) * alignment_rotation(yaw_deg, pitch_deg);
}

Eigen::Matrix3f forward_rotation(const ForwardResult& r) { return forward_rotation(r.yaw_deg, r.pitch_deg, r.roll_deg); }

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
  scanner_.keep_largest_level(mask_words_);  // the wall's image, rendered below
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


namespace {
/// The normal equations of least squares x = c . (1, y, z), summed entry by entry: the same sums,
/// in the same order, as adding (1, y, z)(1, y, z)^T and (1, y, z) x per point.
/// Six of the sums in pairs (GCC vector lanes, each lane summed as alone): eight scalar sums
/// and the fit's loop did not fit the registers, and the spilled sum's every add waited on its
/// store.
struct NormalSums {
  typedef double Pair __attribute__((vector_size(16)));
  Pair y_z = {0, 0}, yy_yz = {0, 0}, yx_zx = {0, 0};  // (y, z), (yy, yz), (yx, zx)
  double zz = 0, x = 0;
  std::uint32_t used = 0;
  void add(double py, double pz, double px) {
    const Pair p = {py, pz};
    y_z += p;
    yy_yz += py * p;
    zz += pz * pz;
    x += px;
    yx_zx += px * p;  // (px py, px pz): py px and pz px exactly
    ++used;
  }
  Eigen::Vector3d solve() const {
    Eigen::Matrix3d ata;
    ata << static_cast<double>(used), y_z[0], y_z[1], y_z[0], yy_yz[0], yy_yz[1], y_z[1], yy_yz[1], zz;
    return ata.ldlt().solve(Eigen::Vector3d(x, yx_zx[0], yx_zx[1]));
  }
};
}  // namespace

// The wall's plane x = a + b y + c z from the points within 2 lvlS of plane `wall` of the last
// scan (pixels qd_m) whose rays meet `img`, its image (every such point when img is empty): the
// densest layer of them along X, then least squares within kFitCut robust sigmas (1.4826 times
// the median absolute residual, from a histogram), kFitPasses times. Not the wall plane's own
// points: range noise can split the wall over two level windows, and the part in one window,
// cut along X, is tilted and shifted by whatever else shares that window (a leaf just behind,
// strips of floor); nor a cut from the RMS, which those inflate.
bool ForwardView::fit_wall_plane(const Points& pts, const PlaneStats& wall, const BitImage& img,
                                 float qd_m, float lvls_m, WallFit& fit, bool search_tilt) {
  const PixelGrid grid = grid_of(wall, qd_m, img);
  const double window = 2.0 * static_cast<double>(lvls_m);  // about the plane's mean, both ways
  Eigen::Vector3d coef(static_cast<double>(wall.mean_m.x()), 0.0, 0.0);
  const bool masked = img.width() > 0;
  auto meets_img = [&](float xf, float yf, float zf) {
    float u_m = 0, v_m = 0;
    Pixel px;
    return ray_pixel(xf, yf, zf, grid, wall.level_m, u_m, v_m, px) && img.get(px.x, px.y);
  };
  // The passes below read each point a dozen times: its turned coordinates (and whether its ray
  // meets `img`, which no pass changes) are worked out once, into the lent labelling runs' bytes
  // (idle between the scanner's scans, see lent_), as the floats Points gives. Only the points
  // whose rays meet `img` are staged, in input order; more points than fit are read directly.
  auto* const staged = reinterpret_cast<unsigned char*>(lent_.runs.data());  // memcpy only
  const std::size_t stage_capacity = lent_.runs.size() * sizeof(Run) / sizeof(StagedPoint);
  const bool staging = pts.size() <= stage_capacity;
  std::size_t n_staged = 0;
  float y_max = 0, z_max = 0;  // the largest |y|, |z| staged (for walk_near's reach)
  if (staging) {
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const StagedPoint p{pts.x(i), pts.y(i), pts.z(i)};
      if (masked && !meets_img(p.x, p.y, p.z)) continue;
      std::memcpy(staged + n_staged++ * sizeof(StagedPoint), &p, sizeof(StagedPoint));
      y_max = std::max(y_max, std::fabs(p.y));
      z_max = std::max(z_max, std::fabs(p.z));
    }
  }
  // The points near the wall whose rays meet `img`, relative to the plane x = coef . (1, y, z):
  // calls f(y, z, x, r), in input order.
  // Scalar doubles, not Eigen vectors: per point those went through the stack, and the loads
  // waited on the stores. The residual is (1, y, z) . coef summed as Eigen's dot sums it.
  // With staging, for_near walks the n_walk points at `walk`: the staged ones, or during the
  // tilt search those of them that its planes can come near, in the same order.
  const unsigned char* walk = staged;
  std::size_t n_walk = n_staged;
  // Walking all staged points, for_near walks those within window + near_reach of plane
  // `near_ref` instead (copied behind them, in order), while the plane stays within near_reach
  // of that one at every staged point (|dc0| + |dc1| y_max + |dc2| z_max, and 1 um for the
  // rounding): the others would only fail its window test. Recopied, in the same walk, when
  // the plane moves further (the fits' planes mostly move by millimetres; the points of the
  // floor, ceiling and side walls of an unmasked fit stay out of the walks).
  const double near_reach = 0.5 * window;
  unsigned char* const near_copy = staged + n_staged * sizeof(StagedPoint);
  const bool near_copying = staging && 2 * n_staged <= stage_capacity;
  bool near_valid = false;  // near_copy holds the points near near_ref
  Eigen::Vector3d near_ref = coef;
  std::size_t n_near = 0;
  auto walk_near = [&](auto&& f) {
    const double moved = std::fabs(coef.x() - near_ref.x()) + std::fabs(coef.y() - near_ref.y()) * static_cast<double>(y_max) +
                         std::fabs(coef.z() - near_ref.z()) * static_cast<double>(z_max) + 1e-6;
    const bool copy = !near_valid || !(moved <= near_reach);
    const unsigned char* const from = copy ? staged : near_copy;
    const std::size_t n = copy ? n_staged : n_near;
    if (copy) n_near = 0;
    for (std::size_t k = 0; k < n; ++k) {
      float xf = 0, yf = 0, zf = 0;
      read_staged(from, k, xf, yf, zf);
      const auto x = static_cast<double>(xf), y = static_cast<double>(yf), z = static_cast<double>(zf);
      const double r = x - ((coef.x() + y * coef.y()) + z * coef.z());
      if (copy && std::fabs(r) <= window + near_reach) {
        const StagedPoint p{xf, yf, zf};
        std::memcpy(near_copy + n_near++ * sizeof(StagedPoint), &p, sizeof(StagedPoint));
      }
      if (!(std::fabs(r) <= window)) continue;
      f(y, z, x, r);
    }
    if (copy) {
      near_ref = coef;
      near_valid = true;
    }
  };
  auto for_near = [&](auto&& f) {
    if (staging && walk == staged && near_copying) {
      walk_near(f);
      return;
    }
    if (staging) {
      for (std::size_t k = 0; k < n_walk; ++k) {
        float xf = 0, yf = 0, zf = 0;
        read_staged(walk, k, xf, yf, zf);
        const auto x = static_cast<double>(xf), y = static_cast<double>(yf), z = static_cast<double>(zf);
        const double r = x - ((coef.x() + y * coef.y()) + z * coef.z());
        if (!(std::fabs(r) <= window)) continue;
        f(y, z, x, r);
      }
      return;
    }
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const float xf = pts.x(i), yf = pts.y(i), zf = pts.z(i);
      const auto x = static_cast<double>(xf), y = static_cast<double>(yf), z = static_cast<double>(zf);
      const double r = x - ((coef.x() + y * coef.y()) + z * coef.z());
      if (!(std::fabs(r) <= window)) continue;
      if (masked && !meets_img(xf, yf, zf)) continue;
      f(y, z, x, r);
    }
  };
  // The wall is the densest layer of those points about a plane: the mode of their residuals,
  // smoothed over 11 mm (a level window cut off-centre also holds the leaf behind the wall or a
  // box's face). Two first planes: x = the plane's mean, and the least-squares plane through all
  // of them, which follows a wall that the search left a little turned (and so spread over X)
  // but can also run from a leaf at the bottom to the wall at the top; the denser layer wins.
  constexpr std::uint32_t kBins = 1024;
  std::uint32_t hist[kBins];
  const double bin_m = std::max(2.0 * window / kBins, 1e-4);
  // `also(y, z, x)` is called for each of those points as well (one pass for two jobs).
  auto densest_layer = [&](double& offset_m, auto&& also) {
    std::fill(hist, hist + kBins, 0u);
    for_near([&](double y, double z, double x, double r) {
      ++hist[std::min(static_cast<std::uint32_t>((r + window) / bin_m), kBins - 1u)];
      also(y, z, x);
    });
    const auto half = static_cast<std::uint32_t>(std::ceil(0.0055 / bin_m));
    std::uint32_t best_bin = 0, best_count = 0, run = 0;
    for (std::uint32_t k = 0; k < kBins + half; ++k) {  // run = the bins k - 2 half .. k
      if (k < kBins) run += hist[k];
      if (k >= 2 * half + 1) run -= hist[k - 2 * half - 1];
      if (k >= half && run > best_count) {
        best_count = run;
        best_bin = k - half;
      }
    }
    offset_m = (static_cast<double>(best_bin) + 0.5) * bin_m - window;
    return best_count;
  };
  double offset = 0;
  NormalSums all;  // the same points about the same plane as the first layer's
  const std::uint32_t flat_count = densest_layer(offset, [&](double y, double z, double x) { all.add(y, z, x); });
  const Eigen::Vector3d flat = coef + Eigen::Vector3d(offset, 0, 0);
  if (all.used < 10) return false;
  coef = all.solve();
  const std::uint32_t fitted_count = densest_layer(offset, [](double, double, double) {});
  coef.x() += offset;
  if (flat_count >= fitted_count) coef = flat;
  // Copies the staged points that a plane of a tilt search grid about `centre` (slopes
  // +-kTiltSearchSteps steps, pivoting on (ym, zm)) can have within `window`, in order, behind
  // them, and walks those: such a plane lies at most the grid's largest slope times |y - ym| +
  // |z - zm| from `centre` at a point (and 1 um for the rounding); the others would only fail
  // for_near's window test. From all staged points each time: the fine grid's centre carries the
  // coarse layer's offset, so its points need not lie within the coarse grid's reach.
  // Only every kTiltSearchStride-th staged point: half of them judge a tilt's layer as well (of
  // 3,860 generated scenes 2 moved, in the 4th decimal of the wall's and door's error, no kind
  // or tolerance changed) at half the search's cost.
  constexpr std::size_t kTiltSearchStride = 2;
  unsigned char* const reach_copy = near_copy;  // (walk_near's copy is then out of date)
  auto walk_tilt_reach = [&](const Eigen::Vector3d& centre, double step, double ym, double zm) {
    const double slope = kTiltSearchSteps * step;
    near_valid = false;
    std::size_t n = 0;
    for (std::size_t k = 0; k < n_staged; k += kTiltSearchStride) {
      float xf = 0, yf = 0, zf = 0;
      read_staged(staged, k, xf, yf, zf);
      const auto x = static_cast<double>(xf), y = static_cast<double>(yf), z = static_cast<double>(zf);
      const double r = x - ((centre.x() + y * centre.y()) + z * centre.z());
      const double reach = window + slope * (std::fabs(y - ym) + std::fabs(z - zm)) + 1e-6;
      if (!(std::fabs(r) <= reach)) continue;
      const StagedPoint p{xf, yf, zf};
      std::memcpy(reach_copy + n++ * sizeof(StagedPoint), &p, sizeof(StagedPoint));
    }
    walk = reach_copy;
    n_walk = n;
  };
  if (search_tilt) {
    // The plane whose 11 mm layer is densest over a grid of tilts about this one, pivoting on the
    // wall plane's mean (coarse steps, then fine ones about the best): the passes below settle
    // on a band of a wall turned a degree or two from the first plane (their cut keeps the band,
    // and the band's least squares hardly turn), which a tilt search sees as a thinner layer.
    const double ym = static_cast<double>(wall.mean_m.y()), zm = static_cast<double>(wall.mean_m.z());
    const bool reach = staging && 2 * n_staged <= stage_capacity;
    std::uint32_t best = 0;
    Eigen::Vector3d best_coef = coef;
    for (const double step : {kTiltSearchCoarse, kTiltSearchFine}) {
      const Eigen::Vector3d centre = best_coef;
      if (reach) walk_tilt_reach(centre, step, ym, zm);
      for (int i = -kTiltSearchSteps; i <= kTiltSearchSteps; ++i) {
        for (int j = -kTiltSearchSteps; j <= kTiltSearchSteps; ++j) {
          const double dy = i * step, dz = j * step;
          coef = Eigen::Vector3d(centre.x() - dy * ym - dz * zm, centre.y() + dy, centre.z() + dz);
          double off = 0;
          const std::uint32_t count = densest_layer(off, [](double, double, double) {});
          if (count > best) {
            best = count;
            best_coef = coef + Eigen::Vector3d(off, 0, 0);
          }
        }
      }
    }
    coef = best_coef;
    walk = staged;
    n_walk = n_staged;
  }
  // Then least squares within kFitCut robust sigmas (1.4826 times the median absolute residual)
  // about the last plane: a tight cut, because a plane pulled part way towards a leaf 2 cm behind
  // spreads the wall's residuals and a loose one keeps it there; for a plane's symmetric noise
  // any cut is unbiased.
  double sigma = 0.5 * static_cast<double>(lvls_m);
  for (int pass = 0; pass < kFitPasses; ++pass) {
    std::fill(hist, hist + kBins, 0u);
    std::uint32_t total = 0;
    for_near([&](double, double, double, double r) {
      ++hist[std::min(static_cast<std::uint32_t>(std::fabs(r) / bin_m), kBins - 1u)];
      ++total;
    });
    std::uint32_t k = 0, below = 0;
    while (k + 1 < kBins && 2 * (below + hist[k]) < total) below += hist[k++];
    sigma = 1.4826 * (static_cast<double>(k) + 0.5) * bin_m;
    const double cut = std::max(kFitCut * sigma, 1e-3);
    NormalSums inside;
    for_near([&](double y, double z, double x, double r) {
      if (std::fabs(r) <= cut) inside.add(y, z, x);
    });
    if (inside.used < 10) return false;
    coef = inside.solve();
  }
  fit.coef = coef;
  fit.sigma_m = sigma;
  return true;
}

// The wall's normal in the frame of `sub`, from `wall`, the largest plane of the coarse scan
// `coarse` of those points, and the robust sigma of the points about the fitted plane.
bool ForwardView::fit_wall_normal(const Points& sub, const PlaneStats& wall, const ScanParams& coarse,
                                  Eigen::Vector3f& normal, double& sigma_m, bool search_tilt) {
  // Every point near the plane, not only those whose rays meet its image: a wall the search
  // left turned lies in the plane's level window only in a band, whose points, cut along X,
  // hardly show the turn.
  WallFit fit;
  if (!fit_wall_plane(sub, wall, BitImage(), coarse.qD_m, coarse.lvlS_m, fit, search_tilt)) return false;
  normal = Eigen::Vector3f(1.0f, static_cast<float>(-fit.coef.y()), static_cast<float>(-fit.coef.z())).normalized();
  sigma_m = fit.sigma_m;
  return true;
}

// The roll of `sub` (turned square to the wall) about X from its horizontal surfaces: scanned
// along Z (the view permuted so that its X is Z), the largest planes are the floor, the ceiling
// or a box's top (or strips of them, when rolled), whose robust planes z = a + b x + c y
// (fit_wall_plane, in the permuted frame) rise by c along Y; Rx(-atan c) levels them. A wall's
// or side wall's points near that height are the fits' outliers; a fit whose robust sigma
// exceeds kRollMaxSigma of lvlS is no surface at all (the walls' band about a level, which
// the Z scan also takes for a plane) and is skipped. Among the kRollSurfaces largest planes
// of at least kRollSurfaceShare of the largest's area: without `agree` the first good fit (a
// first step, from strips of a rolled floor that need not agree yet); with it, every good fit,
// which must agree within kRollSpread_deg (false when they do not: a real room's bed and floor).
// Without `agree` and without a good fit, with search_deg > 0: the roll within +-search_deg
// from search_roll (`searched` tells), a coarse first step for the fits to refine.
bool ForwardView::fit_roll(const Points& sub, const ScanParams& coarse, bool agree, float search_deg,
                           float& roll_deg, bool& searched) {
  searched = false;
  Eigen::Matrix3f up_of;  // (x, y, z) -> (z, x, y)
  up_of << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  const Points up{sub.cloud, up_of * sub.r, true};
  ScanParams zs = coarse;
  zs.project_from_origin = false;  // the rays do not meet horizontal levels square
  const Status s = scan(up, zs);
  if (s != Status::kOk && s != Status::kResourceExhausted) return false;
  const Span<const PlaneStats> planes = scanner_.planes();
  std::uint16_t ids[kRollSurfaces] = {};  // largest first
  std::uint32_t n = 0;
  for (const PlaneStats& p : planes) {
    std::uint32_t k = n < kRollSurfaces ? n++ : kRollSurfaces;
    while (k > 0 && planes[ids[k - 1]].area_m2 < p.area_m2) {
      if (k < kRollSurfaces) ids[k] = ids[k - 1];
      --k;
    }
    if (k < kRollSurfaces) ids[k] = p.id;
  }
  const double kDeg = 3.14159265358979 / 180.0;
  const double max_sigma = kRollMaxSigma * static_cast<double>(zs.lvlS_m);
  double sum = 0, weight = 0, lo = 0, hi = 0;
  for (std::uint32_t k = 0; k < n; ++k) {
    const PlaneStats& p = planes[ids[k]];
    if (p.area_m2 < kRollSurfaceShare * planes[ids[0]].area_m2) break;
    WallFit fit;
    if (!fit_wall_plane(up, p, BitImage(), zs.qD_m, zs.lvlS_m, fit) || !(fit.sigma_m <= max_sigma)) continue;
    const double r = -std::atan(fit.coef.z()) / kDeg;
    lo = weight == 0 ? r : std::min(lo, r);
    hi = weight == 0 ? r : std::max(hi, r);
    sum += static_cast<double>(p.area_m2) * r;
    weight += static_cast<double>(p.area_m2);
    if (!agree) break;
  }
  if (!(weight > 0) && !agree && search_deg > 0 && n > 0) {
    searched = true;
    roll_deg = search_roll(up, planes[ids[0]], zs.lvlS_m, search_deg);
    return std::isfinite(roll_deg);
  }
  if (!(weight > 0) || hi - lo > kRollSpread_deg) return false;
  roll_deg = static_cast<float>(sum / weight);
  return std::isfinite(roll_deg);
}

// The roll within +-max_deg (steps of kRollSearchStep_deg) about which a layer lvlS thick through
// `pivot` holds the most points of `up` (permuted as in fit_roll): the rolled floor, ceiling or
// box top that `pivot` is a strip of lies in that layer whole, a side or the front wall crosses
// every layer. The layer's offset is the densest one within +-kRollSearchBand_m of the pivot's
// mean height (its mean lies off the surface, see kRollSearchBand_m).
float ForwardView::search_roll(const Points& up, const PlaneStats& pivot, float lvls_m,
                               float max_deg) const {
  const double kDeg = 3.14159265358979 / 180.0;
  const double h0 = static_cast<double>(pivot.mean_m.x());  // height and Y, in the frame of `up`
  const double y0 = static_cast<double>(pivot.mean_m.z());
  const double bin_m = static_cast<double>(lvls_m) / kRollSearchBinsPerLayer;
  const auto bins =
      std::min(kRollSearchBins, static_cast<std::uint32_t>(2.0 * kRollSearchBand_m / bin_m) + 1u);
  const auto steps = static_cast<int>(static_cast<double>(max_deg) / kRollSearchStep_deg);
  std::uint32_t hist[kRollSearchBins];
  std::uint32_t best_count = 0;
  double best_deg = 0;
  for (int i = -steps; i <= steps; ++i) {
    const double roll = i * kRollSearchStep_deg;
    const double c = -std::tan(roll * kDeg);  // the height rises by c along Y
    std::fill(hist, hist + bins, 0u);
    for (std::size_t k = 0; k < up.size(); ++k) {
      const double r = static_cast<double>(up.x(k)) - h0 - c * (static_cast<double>(up.z(k)) - y0);
      const double b = (r + kRollSearchBand_m) / bin_m;
      if (b >= 0 && b < bins) ++hist[static_cast<std::uint32_t>(b)];
    }
    std::uint32_t run = 0;  // the bins k - kRollSearchBinsPerLayer + 1 .. k
    for (std::uint32_t k = 0; k < bins; ++k) {
      run += hist[k];
      if (k >= kRollSearchBinsPerLayer) run -= hist[k - kRollSearchBinsPerLayer];
      if (run > best_count) {
        best_count = run;
        best_deg = roll;
      }
    }
  }
  return static_cast<float>(best_deg);
}

// The wall's mask again, from the points within lvlS of its fitted plane rather than those of
// its level window, which range noise can cut off-centre on the wall (leaving holes where the
// wall's points fell into the next window, and taking in a leaf just behind): drawn like the
// scanner draws a level (pixel, sample cell, close, open, small holes filled), then the parts
// that overlap the wall plane's own image are kept. `mask_` holds that image on entry.
Status ForwardView::redraw_wall_mask(const Points& pts, const PlaneStats& wall, const ScanParams& sp,
                                     float door_height_m) {
  // The fit from every stride-th point; the mask from all.
  const std::size_t stride = std::max<std::size_t>(1, pts.size() / kWallFitPoints);
  const CloudView& c = pts.cloud;
  const Points sub{CloudView(c.channel(Axis::kX), c.channel(Axis::kY), c.channel(Axis::kZ),
                             (c.size() + stride - 1) / stride, c.stride() * stride),
                   pts.r, pts.turned};
  WallFit& fit = wall_fit_;
  if (!fit_wall_plane(sub, wall, mask_, qd_, lvls_, fit)) return Status::kOk;  // keep the plane's image
  wall_fitted_ = true;
  const std::uint32_t w = mask_.width(), h = mask_.height();
  const BitImage img(other_words_.data(), w, h), tmp(body_words_.data(), w, h);
  img.clear();
  const PixelGrid grid = grid_of(wall, qd_, mask_);
  const float depth = wall.level_m, half = 0.5f * footprint_;
  const auto slab = static_cast<double>(lvls_);
  // The sample cells as the scanner splats them, on the plane x = depth.
  CellSplat cells(img, grid, depth, half, 0.5f * footprint_tilt_, cell_model_, cell_roll_);
  for_points_near_plane(pts, 0, fit.coef, slab, grid, depth, [&](std::size_t, Pixel px, double, float u, float v) {
    img.set(px.x, px.y);
    if (half > 0) cells.add(u, v);
  });
  cells.flush();
  close_open_image(img, tmp, sp.close_px, sp.open_px);
  if (sp.fill_holes_max_m2 > 0) {  // enclosed background parts up to that area are sampling holes
    LEVELSCAN_TRY(fill_enclosed_holes(img, tmp, static_cast<double>(sp.fill_holes_max_m2) / qd2(), lent_.runs,
                                      lent_.parent, lent_.row_first_run, lent_.hole_shapes));
  }
  // Keep the parts that overlap the plane's own image (flags in the labelling's union-find
  // scratch, free once it has labelled: a part has at least one run).
  std::uint32_t n = 0;
  LEVELSCAN_TRY(label(img, n));
  const Span<std::uint32_t> overlaps = lent_.parent;
  std::fill(overlaps.begin(), overlaps.begin() + n, 0u);
  for (std::uint32_t k = 0; k < labelled_runs_; ++k) {
    const Run& run = lent_.runs[k];
    if (span_any(mask_, run.begin, run.end - 1u, run.row)) overlaps[run.label] = 1;
  }
  // A box's shadow from floor to ceiling cuts the wall in two; the piece beside the plane's own
  // image is wall all the same (the scan covers it): parts about as tall as the plane and wider
  // than a corner's strip of side wall are kept too. (A leaf has wall above it, never that tall.)
  const auto tall_px = static_cast<std::uint32_t>(kWallPieceHeightShare * static_cast<float>(wall.px_max_v - wall.px_min_v + 1));
  const float wide_px = kMinWallPieceWidth_m / qd_;
  // Windows and box shadows can ring a piece of wall (below a sill, between shadows) that touches
  // none of the plane's pixels either: neither a thin strip nor door-tall. Such a piece lies inside
  // the plane's box or beyond it (a shadow from the floor almost to the ceiling, or a window and a
  // shadow, between it and the plane); the mask holds only points on the wall's fitted plane.
  const float island_px = kMinWallIsland_m / qd_, door_px = door_height_m / qd_;
  for (std::uint32_t part = 0; part < n; ++part) {
    const ComponentShape& sh = lent_.shapes[part];
    const auto w_px = static_cast<float>(sh.max_x - sh.min_x + 1u), h_px = static_cast<float>(sh.max_y - sh.min_y + 1u);
    if (sh.max_y - sh.min_y + 1u >= tall_px && w_px >= wide_px) overlaps[part] = 1;
    if (w_px >= island_px && h_px >= island_px && h_px < door_px) overlaps[part] = 1;
  }
  mask_.clear();
  for (std::uint32_t k = 0; k < labelled_runs_; ++k) {
    const Run& run = lent_.runs[k];
    if (overlaps[run.label] != 0) mask_.set_span(run.begin, run.end - 1u, run.row);
  }
  return Status::kOk;
}

// Every stride-th point of `cloud` (about kAlignPoints), as one interleaved array in the order
// (y, z, x) when it fits the image words (idle until analyse_view, which rewrites them):
// ForwardView::scan gives the scanner the channels as (y, z, x), which is then one interleaved
// x y z array to it, read by its vector passes, where the caller's strided channels cost a cache
// line a point in every scan. The same floats in the same order: the same scans and fits. The
// words' storage is reused (floats made in it by placement new, not punned): every later user
// of the words writes them before it reads.
CloudView ForwardView::align_subsample(const CloudView& cloud) {
  const std::size_t stride = std::max<std::size_t>(1, cloud.size() / kAlignPoints);
  const CloudView strided(cloud.channel(Axis::kX), cloud.channel(Axis::kY), cloud.channel(Axis::kZ),
                          (cloud.size() + stride - 1) / stride, cloud.stride() * stride);
  const std::size_t n = strided.size();
  if (n == 0 || 3u * n > image_words_.size() * (sizeof(std::uint64_t) / sizeof(float))) return strided;
  auto* const yzx = static_cast<float*>(static_cast<void*>(image_words_.data()));
  for (std::size_t k = 0; k < n; ++k) {
    ::new (static_cast<void*>(yzx + 3u * k)) float(strided.y(k));
    ::new (static_cast<void*>(yzx + 3u * k + 1u)) float(strided.z(k));
    ::new (static_cast<void*>(yzx + 3u * k + 2u)) float(strided.x(k));
  }
  mask_ = BitImage();  // (the last analysis's masks: their words hold the copy now)
  body_ = BitImage();
  return CloudView(yzx + 2, yzx, yzx + 1, n, 3);
}

// Pattern search over (yaw, pitch) on a subsample: a wall turned by a few degrees spreads over
// several levels and its largest level strip grows steadily as the turn shrinks, so the
// largest plane's area rises towards the square view. Then the wall's points give its normal
// exactly, and the angles that turn that normal onto +X.
Status ForwardView::align(const CloudView& cloud, const ForwardParams& params, ForwardResult& out,
                          Points& aligned) {
  ScanParams coarse = params.scan;
  coarse.axis = Axis::kX;
  coarse.qD_m = kCoarseQd_m;
  coarse.close_px = 1;
  coarse.open_px = 1;
  coarse.fill_holes_max_m2 = 0;
  coarse.footprint_rad = 0;
  coarse.project_from_origin = true;
  coarse.label_points = false;
  coarse.min_points = std::max<std::uint32_t>(1, coarse.min_points / 4);
  // Every stride-th point, turned by each candidate rotation in turn.
  Points sub{align_subsample(cloud), Eigen::Matrix3f::Identity(), true};
  auto turned_by = [&](float yaw_deg, float pitch_deg) -> const Points& {
    sub.r = alignment_rotation(yaw_deg, pitch_deg);
    return sub;
  };
  float yaw = 0, pitch = 0;
  std::uint32_t scans = 0;
  // A scan is a function of its angles: the areas of the angles scanned so far, and the largest
  // plane of the last best ones (the search's best, a refit's scan), are looked up instead of
  // scanned again (the search steps back to where it came from, and the first refit starts where
  // the search ended). Angles match bit for bit (+0 and -0 turn the points differently).
  struct Seen {
    float yaw = 0, pitch = 0, area = 0;
  };
  Seen seen[kAlignMaxSeen];
  std::uint32_t n_seen = 0;
  auto same = [](float a, float b) {
    std::uint32_t ba = 0, bb = 0;
    std::memcpy(&ba, &a, sizeof a);
    std::memcpy(&bb, &b, sizeof b);
    return ba == bb;
  };
  // The largest plane of the best angles (best_yaw, best_pitch), when their scan is known.
  float best_yaw = 0, best_pitch = 0;
  std::optional<PlaneStats> best_wall, wall;
  bool fresh = false;  // the last area came from a scan (its plane in `wall`), not the table
  auto is_best = [&](float y, float p) { return best_wall && same(best_yaw, y) && same(best_pitch, p); };
  // The area at (y, p) scanned now (fresh, its largest plane in `wall`), or looked up.
  auto scan_at = [&](float y, float p) {
    const float a = wall_area_at(turned_by(y, p), coarse, wall);
    ++scans;
    fresh = true;
    if (n_seen < kAlignMaxSeen) seen[n_seen++] = Seen{y, p, a};
    return a;
  };
  auto area_at = [&](float y, float p) {
    for (std::uint32_t k = 0; k < n_seen; ++k) {
      if (same(seen[k].yaw, y) && same(seen[k].pitch, p)) {
        fresh = false;
        return seen[k].area;
      }
    }
    return scan_at(y, p);
  };
  // (y, p), just scanned or looked up, are the best angles now: their plane, when known.
  auto keep_best = [&](float y, float p) {
    if (!fresh && is_best(y, p)) return;
    best_yaw = y;
    best_pitch = p;
    best_wall = fresh ? wall : std::nullopt;
  };
  // Pattern search from (yaw, pitch), first steps of `step`, for the largest plane: each
  // candidate from the last one that improved, or with `steepest` all four from the same centre.
  const float stop = std::max(params.align_resolution_deg, kAlignSearchStop_deg);
  auto search = [&](float step, bool steepest) {
    float best = area_at(yaw, pitch);
    keep_best(yaw, pitch);
    while (step >= stop) {
      bool moved = false;
      const float cand[4][2] = {{step, 0}, {-step, 0}, {0, step}, {0, -step}};
      const float yaw0 = yaw, pitch0 = pitch;
      for (const auto& d : cand) {
        const float y = (steepest ? yaw0 : yaw) + d[0], p = (steepest ? pitch0 : pitch) + d[1];
        if (std::fabs(y) > params.max_yaw_deg || std::fabs(p) > params.max_pitch_deg) continue;
        const float a = area_at(y, p);
        if (a > best * 1.0005f) {
          best = a;
          yaw = y;
          pitch = p;
          keep_best(y, p);
          moved = true;
        }
      }
      if (!moved) step *= 0.5f;
    }
  };
  // Then refine from the wall's own points: at least twice (the second fit sees the whole wall
  // in one level when the search ended within a degree or so), more while the fits still move.
  // Returns how far the first fit moved the angles.
  const float kDeg = 3.14159265358979f / 180.0f;
  double sigma_m = 0;  // the last fit's robust sigma
  // With search_tilt the first fit searches the densest layer over tilts (see fit_wall_plane).
  // With once_if_still a first fit that moves the angles by under kAlignRefitMove_deg ends it.
  bool settled = false;  // the last refit's fits stopped moving (not cut short)
  auto refit = [&](bool search_tilt, bool once_if_still = false) {
    float first_move_deg = 0;
    settled = false;
    for (int it = 0; it < kAlignMaxRefits; ++it) {
      if (!is_best(yaw, pitch)) {
        (void)scan_at(yaw, pitch);
        keep_best(yaw, pitch);
      }
      const Points& turned = turned_by(yaw, pitch);
      Eigen::Vector3f n_rot;
      if (!best_wall || !fit_wall_normal(turned, *best_wall, coarse, n_rot, sigma_m, search_tilt && it == 0)) {
        break;
      }
      const Eigen::Matrix3f& r = turned.r;
      // Rz(yaw) Ry(pitch) n = +X  <=>  n = (cos p cos y, -sin y, sin p cos y).
      const Eigen::Vector3f n = r.transpose() * n_rot;
      const float ny = std::clamp(n.y(), -1.0f, 1.0f);
      const float y = -std::asin(ny) / kDeg, p = std::atan2(n.z(), n.x()) / kDeg;
      if (std::fabs(y) > params.max_yaw_deg + 1.0f || std::fabs(p) > params.max_pitch_deg + 1.0f) break;
      const float move_deg = std::max(std::fabs(y - yaw), std::fabs(p - pitch));
      yaw = y;
      pitch = p;
      if (it == 0) first_move_deg = move_deg;
      if ((it >= 1 || once_if_still) && move_deg < kAlignRefitMove_deg) {
        settled = true;
        break;
      }
    }
    return first_move_deg;
  };
  const double lvls_m = static_cast<double>(coarse.lvlS_m);
  // Still looser than a wall seen square: the fits may have settled on a band (a recessed leaf's
  // layer next to the wall's kept both the search and the fits a degree or two off). The densest
  // layer over tilts finds the wall; its fits are kept when they are tighter.
  auto fit_over_tilts = [&]() {
    if (!(sigma_m > kAlignTiltSearchSigma * lvls_m)) return;
    const float yaw0 = yaw, pitch0 = pitch;
    const double sigma0_m = sigma_m;
    (void)refit(true);
    if (!(sigma_m < kAlignTiltSearchGain * sigma0_m)) {
      yaw = yaw0;
      pitch = pitch0;
      sigma_m = sigma0_m;
    }
  };
  // The search from the square view, then the fits from where it ended.
  auto search_and_fit = [&]() {
    search(std::min(std::max(params.max_yaw_deg, params.max_pitch_deg) / 3.0f, kAlignFirstStep_deg), false);
    // A first fit that moves the angles by degrees means the search ended on a local optimum far
    // from the wall's normal, and from there the fits can also settle degrees short of it (seen
    // with a recessed leaf beside the wall's band); a last fit whose points lie about it as
    // thickly as a level window's band is still no wall seen square. Either way: search again from
    // there, then fit again.
    const float first_move_deg = refit(false);
    const double max_sigma_m = kAlignMaxWallSigma * lvls_m;
    if (first_move_deg > kAlignFarOff_deg || sigma_m > max_sigma_m) {
      search(kAlignRetryStep_deg, true);
      (void)refit(false);
    }
    fit_over_tilts();
  };
  // Fit first: from the square view's largest plane the fits turn a scanner within the limits
  // onto the wall's normal in a few scans, where the search takes a dozen or more (13 only to
  // confirm a square scanner). Kept when they settled within the limits, on a plane at least
  // about as large as the square view's largest (the search's own measure), no looser than the
  // search's fits may be (kAlignMaxWallSigma); a fit that barely moves the square view is the
  // wall seen square already, without a second one. Otherwise the search runs from the square
  // view exactly as without this try (the areas scanned here are looked up, and the square
  // view's plane is the best one's again).
  const float area0 = area_at(yaw, pitch);
  keep_best(yaw, pitch);
  const std::optional<PlaneStats> wall0 = best_wall;
  (void)refit(false, true);
  const bool fits_kept = settled && best_wall && best_wall->area_m2 >= kAlignFastAreaShare * area0 &&
                         std::fabs(yaw) <= params.max_yaw_deg && std::fabs(pitch) <= params.max_pitch_deg &&
                         sigma_m <= kAlignMaxWallSigma * lvls_m;
  if (fits_kept) {
    fit_over_tilts();
  } else {
    yaw = 0;
    pitch = 0;
    best_yaw = 0;
    best_pitch = 0;
    best_wall = wall0;
    search_and_fit();
  }
  // Roll about the wall's normal: from the largest horizontal surface, then from all large ones,
  // which must agree once levelled by it (else none). A second fit from the largest alone before
  // those changed the roll by under 0.01 deg in 150 generated scenes with rolls up to 8 deg: a
  // scan for nothing. A first estimate too small to correct ends it there (the square scanner's
  // usual case). A first estimate from the search (a floor rolled into strips, see
  // kRollSearchStep_deg) is coarse: one more first fit from there before the agreeing ones. A
  // roll beyond the limit (kRollLimitMargin_deg) is a fit gone wrong (a sloping surface, no
  // floor in view): none then.
  float roll = 0;
  int fits = 2;
  for (int it = 0; it < fits && params.max_roll_deg > 0; ++it) {
    sub.r = roll_rotation(roll) * alignment_rotation(yaw, pitch);
    float d = 0;
    bool searched = false;
    ++scans;
    const bool agree = it + 1 == fits;
    if (!fit_roll(sub, coarse, agree, it == 0 ? params.max_roll_deg : 0.0f, d, searched) ||
        (it == 0 && std::fabs(d) < (searched ? kRollSearchMin_deg : 0.5f * kMinRollCorrection_deg))) {
      roll = 0;
      break;
    }
    if (searched) fits = 3;
    roll += d;
  }
  if (!(std::fabs(roll) <= params.max_roll_deg + kRollLimitMargin_deg) ||
      std::fabs(roll) < kMinRollCorrection_deg) {
    roll = 0;
  }
  out.yaw_deg = yaw;
  out.pitch_deg = pitch;
  out.roll_deg = roll;
  out.align_scans = scans;
  aligned = Points{cloud, forward_rotation(yaw, pitch, roll), true};
  return Status::kOk;
}

Status ForwardView::analyse_view(const Points& cloud, const ForwardParams& params, ForwardResult& out) {
  const Status s = find_wall_and_door(cloud, params, out);
  // Cells scaled by f overshoot an outline by about (f - 1) s / 2: the wall's into its door's
  // hole (the floor line is no outline), a flush leaf's into its frame gap, so both and the
  // door's sizes are taken back by that much. A recessed leaf comes out whole without (its
  // outline is the reveal's shadow or its jambs': 2% small with it).
  if (out.cell_scale > 1.0f && out.door.kind != DoorKind::kNone) {
    const float d = 0.5f * (out.cell_scale - 1.0f) * out.spacing_m;
    DoorReport& door = out.door;
    const float w = door.width_m, h = door.height_m;
    out.wall.area_m2 = std::max(0.0f, out.wall.area_m2 - d * (2.0f * h + w));
    if (door.kind == DoorKind::kOpening) {
      door.area_m2 += d * (2.0f * h + w);
      door.width_m = w + 2.0f * d;
      door.height_m = h + d;
    } else if (door.level_m - out.wall.level_m < lvls_) {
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
  wall_fitted_ = false;
  if (params.auto_tune) LEVELSCAN_TRY(redraw_wall_mask(cloud, *wall, sp, params.door.min_height_m));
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

/// A part holding another within its box on the left, right and top is the wall around a leaf
/// when it has at least this share of the other's pixels.
constexpr float kMinEnclosingShare = 0.1f;

/// The first of the largest parts (0 when there is none).
std::uint32_t largest_part(Span<const ComponentShape> shapes) {
  std::uint32_t largest = 0;
  for (std::uint32_t c = 1; c < static_cast<std::uint32_t>(shapes.size()); ++c) {
    if (shapes[c].pixels > shapes[largest].pixels) largest = c;
  }
  return largest;
}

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

}  // namespace

// A flush leaf's frame gap narrower than the sample spacing shows in the wall's mask as thin
// slits broken where no ray passed through it, and the breaks join leaf and wall. Slits (holes
// at most 2.5 samples thick and at least 3 long) are widened by a sample to cut the short
// breaks and carried on along their lines over longer ones (up to kMaxGapBreak_m, to the next
// slit or the floor band); a door-sized part on the floor that they then enclose, with real
// slits along most of its left, right and top sides (kMinGapSupport), is the
// leaf, grown back to its pixels and ringed by a one-pixel moat in `sep`. Returns the mask
// pixels the moat took (wall area all the same).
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

namespace {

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
  const double s = std::max(spacing_m, 1e-4f);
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
