// Self-alignment: the yaw and pitch that square the wall to the view, then its roll.
#include "levelscan/core/forward_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstring>
#include <new>
#include <optional>

#include <Eigen/Geometry>

#include "forward/internal.hpp"

namespace levelscan {
using namespace forward_detail;  // NOLINT(google-build-using-namespace): the stages' shared internals

namespace {

/// The alignment search scans a subsample of about this many points (half of the 30000 it had
/// found as well in the generated-scene sweeps; 10000 lost walls); it stops stepping at
/// align_resolution_deg, at least kAlignSearchStop_deg, and leaves the rest to a plane fit on
/// the wall's points.
constexpr std::size_t kAlignPoints = 15000;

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

constexpr float kRollSearchMin_deg = 2.0f;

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

}  // namespace levelscan
