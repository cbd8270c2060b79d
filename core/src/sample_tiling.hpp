#pragma once
/// How well the scanner's sample cells tile its wall (private to core/src). A pan/tilt grid's
/// cells abut: each point of the wall lies in one cell. Samples in random directions (a
/// non-repeating scan pattern, a randomly thinned cloud) or on a grid jittered by up to half a
/// step leave the same area per point but overlap and leave gaps between cells, and walls came
/// out 13-30% (random) or 0.3-0.7% (jittered) small. The probe measures that on a square patch
/// inside the wall: the share of the patch its points' cells cover, over the share their areas
/// add up to (1 for a grid, dropouts or not: they take away both; 0.63 for random directions).
#include <cstddef>
#include <cstdint>
#include <vector>

#include "levelscan/core/config.hpp"
#include "levelscan/core/scan_params.hpp"

namespace levelscan::detail {

class TilingProbe {
 public:
  /// Patch sides tried, in sample spacings: about 1,600 cells (the share to within about 1%),
  /// or 400 (2%) where the wall has no room for the larger.
  static constexpr float kPatchSpacings[2] = {40.0f, 20.0f};
  static constexpr std::size_t kMaxPoints = kTilingProbePoints;
  static constexpr std::uint32_t kSide_px = kTilingProbeSide_px;
  /// Fewer points than this in the patch: no measure.
  static constexpr std::uint32_t kMinPoints = 200;
  /// grid_roll's buckets a side, at most and at least.
  static constexpr std::uint32_t kBuckets = 64;
  static constexpr float kMinBuckets = 4.0f;
  /// Shrinks of the patch (to 0.8 of its side each) before a probe still full gives up.
  static constexpr int kMaxShrinks = 8;

  TilingProbe();
  /// Starts a measure on the patch [u0, u0 + side) x [v0, v0 + side) of the plane at depth_m,
  /// keeping the points within margin_m of it.
  void begin(float u0_m, float v0_m, float side_m, float margin_m, float depth_m);
  /// A point where its ray meets the plane (u, v). Inline: the coarse pass's loop calls it.
  /// When kMaxPoints are kept the patch shrinks about its centre (shrink): every point kept lies
  /// in the last patch and margin, and every point of those that came is kept (or, still full
  /// after kMaxShrinks, the measure ends).
  void add(float u_m, float v_m) {
    if (!(u_m >= lo_u_ && u_m < hi_u_ && v_m >= lo_v_ && v_m < hi_v_)) return;
    if (n_ == kMaxPoints) {
      shrink();
      if (!(u_m >= lo_u_ && u_m < hi_u_ && v_m >= lo_v_ && v_m < hi_v_)) return;
    }
    u_[n_] = u_m;
    v_[n_] = v_m;
    ++n_;
  }
  /// The covered share over the cells' share for cells of half steps half_u (pan) and half_v
  /// (tilt) of grid `model`, turned by roll_rad, in (0, 1]; 0 when not measured (no patch, or
  /// too few points in it).
  float share(float half_u_rad, float half_v_rad, CellModel model = CellModel::kPanTilt, float roll_rad = 0);
  /// The roll of the grid the points lie on (radians, within +-pi/4): the mean direction, modulo
  /// a right angle, of the vectors from each point to its nearest neighbour, for samples
  /// spacing_m apart. `strength` is that mean's length: about 1 for a grid, 0 for samples in
  /// random directions, 0 too when not measured (no patch, too few points).
  float grid_roll(float spacing_m, float& strength);
  std::size_t bytes() const;
  /// The patch's side now (it shrinks when the points fill the probe).
  float side_m() const { return side_; }

 private:
  void shrink();
  void set_window();
  std::vector<float> u_, v_;
  std::vector<std::uint8_t> count_;
  /// grid_roll's buckets of points: the first point of each (counting sort), then the points.
  std::vector<std::uint16_t> bucket_first_, bucket_points_;
  static_assert(kMaxPoints <= 0xFFFF, "the buckets hold point indices and counts in 16 bits");
  std::size_t n_ = 0;
  bool active_ = false;
  float u0_ = 0, v0_ = 0, side_ = 0, margin_ = 0, depth_ = 0;
  // (an inactive probe's window is empty: NaN bounds keep every point out)
  float lo_u_ = 0, hi_u_ = 0, lo_v_ = 0, hi_v_ = 0;
};

/// The factor the cells' sides are scaled by for a measured share: 1 down to kGridShare (grids,
/// and grids jittered by up to 0.3-0.4 step), then 1 + t (kScaleSlope + kScaleCurve t) for
/// t = kGridShare - share. Fitted on generated scans (docs/design-notes.md, "Samples that do not
/// tile"): the scales that served walls and doors best were 1.0 at +-0.4 step of jitter (share
/// 0.79), 1.12-1.15 at +-0.5 step (0.75) and 1.75-1.9 in random directions (0.63).
float cell_scale_for_share(float share);
inline constexpr float kGridShare = 0.8f;
inline constexpr float kScaleSlope = 1.4f;
inline constexpr float kScaleCurve = 20.0f;
inline constexpr float kMaxCellScale = 2.0f;

}  // namespace levelscan::detail
