// The wall's plane: its fit from the points near it (the densest layer, a tilt search, robust
// least squares), the roll from the horizontal surfaces, and the wall's mask redrawn about it.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>

#include <Eigen/Geometry>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// A part of the wall's redrawn mask that overlaps none of the wall plane's pixels is still wall
/// when it is at least this share of the plane's height and this wide: a piece a box's shadow cut off.
constexpr float kWallPieceHeightShare = 0.9f;

constexpr float kMinWallPieceWidth_m = 0.2f;

/// A part of that mask is wall too when it is at least this wide and tall (a crossing of the floor
/// or a side wall with the wall's plane is a thin strip) and less tall than a door (a flush leaf
/// cut off by its frame gap is judged as a door): a piece of wall that windows and box shadows
/// ring, inside the plane's box or beside it (beyond a shadow from floor almost to ceiling).
constexpr float kMinWallIsland_m = 0.1f;

/// The wall's fit in the analysis (redraw_wall_mask) from a subsample of about this many points.
constexpr std::size_t kWallFitPoints = 30000;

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

/// The layer's offset about the largest plane's mean is searched within +-this (its mean is off
/// the surface by its slope times the shift of the walls' points in the window, a few cm) in
/// bins of a sixth of the layer.
constexpr double kRollSearchBand_m = 0.15;

constexpr std::uint32_t kRollSearchBinsPerLayer = 6;

constexpr std::uint32_t kRollSearchBins = 256;

/// A wall fit that may have settled on a band searches the densest layer over tilts of
/// +-kTiltSearchSteps steps in both slopes: coarse ones (+-3 deg), then fine ones about the best.
constexpr int kTiltSearchSteps = 4;

constexpr double kTiltSearchCoarse = 0.0131;  // tan 0.75 deg

constexpr double kTiltSearchFine = 0.0022;    // tan 0.125 deg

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
                                     float door_height_m, float trim_share, float cell_scale) {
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
  // (After the holes are filled: a ray that missed the wall is no sampling hole.)
  if (trim_share > 0) trim_by_rays(pts, wall, img, trim_share, cell_scale);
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

// Cells scaled up to cover the wall where samples do not tile overshoot each outline by part of
// a cell: into a doorway, a window, a frame gap, a box's shadow. A ray whose point lies well off
// the wall's plane (in front: the wall is hidden there; behind: it is absent) shows no visible
// wall where it crosses that plane, so the mask is cleared over that ray's own cell, unscaled
// (half-sides `share` times its sides; at 0.5 the cell itself, whose edges lie halfway to its
// neighbours: a boundary halfway between it and the wall sample next to it). Off the
// plane: beyond twice the slab the mask is drawn from and five robust sigmas of the fit (range
// noise on the wall itself must not punch holes in it). Cells along the image's axes (the
// caller trims no rolled cells).
double ForwardView::trim_off_m() const {
  return std::max(2.0 * static_cast<double>(lvls_), 5.0 * wall_fit_.sigma_m);
}

void ForwardView::trim_by_rays(const Points& pts, const PlaneStats& wall, const BitImage& img, float share,
                               float cell_scale) const {
  const PixelGrid grid = grid_of(wall, qd_, img);
  float depth = wall.level_m;
  const double off = trim_off_m();
  // half-sides: share of the unscaled cell's sides, in metres on the wall's plane
  const float half_u = share * footprint_ / cell_scale, half_v = share * footprint_tilt_ / cell_scale;
  const float wmax = static_cast<float>(img.width() - 1u), hmax = static_cast<float>(img.height() - 1u);
  for_points_off_plane(pts, wall_fit_.coef, off, grid, depth, [&](std::size_t, Pixel, double, float u_m, float v_m) {
    float hu = 0, hv = 0;
    cell_half_sides(cell_model_, &u_m, &v_m, &depth, half_u, half_v, 1, &hu, &hv);
    const float u = (u_m - grid.u0) * grid.inv_q, v = (v_m - grid.v0) * grid.inv_q;
    const float tu = hu * grid.inv_q, tv = hv * grid.inv_q;
    // pixel j's centre at j + 0.5: those within (tu, tv) of (u, v), which lies in the image
    const float x0 = std::max(std::ceil(u - tu - 0.5f), 0.0f), x1 = std::min(std::floor(u + tu - 0.5f), wmax);
    const float y0 = std::max(std::ceil(v - tv - 0.5f), 0.0f), y1 = std::min(std::floor(v + tv - 0.5f), hmax);
    if (!(x0 <= x1 && y0 <= y1)) return;  // (NaN sides too)
    const auto xa = static_cast<std::uint32_t>(x0), xb = static_cast<std::uint32_t>(x1);
    for (auto y = static_cast<std::uint32_t>(y0); y <= static_cast<std::uint32_t>(y1); ++y) reset_span(img, xa, xb, y);
  });
}

}  // namespace levelscan
