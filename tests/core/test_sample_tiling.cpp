// The tiling probe against what its samples' geometry says: cells of a grid tile (share 1, with
// dropouts too), cells of random samples cover 1 - 1/e of what they add up to, and a grid
// jittered by up to half a step lies between (0.75, worked out by brute force on a fine raster).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sample_tiling.hpp"

namespace levelscan::detail {
namespace {

constexpr float kDepth_m = 3.0f;
constexpr float kSpacing_m = 0.01f;  // on the wall straight ahead
constexpr float kHalf_rad = 0.5f * kSpacing_m / kDepth_m;

// A patch of 20 spacings at (0.1, -0.05) m, near the axis (cells there are squares of about a
// spacing), and its margin of 1.5 spacings.
void start(TilingProbe& p) {
  p.begin(0.1f, -0.05f, TilingProbe::kPatchSpacings * kSpacing_m, 1.5f * kSpacing_m, kDepth_m);
}

// Points of a grid of kSpacing_m (cell centres) over the patch and its margin, each moved by
// up to `jitter` of a step and kept with probability `keep`.
template <class Rng>
void add_grid(TilingProbe& p, Rng& rng, float jitter, float keep) {
  std::uniform_real_distribution<float> j(-jitter, jitter), u(0.0f, 1.0f);
  for (int iy = -3; iy < 24; ++iy) {
    for (int ix = -3; ix < 24; ++ix) {
      const float du = jitter > 0 ? j(rng) : 0.0f, dv = jitter > 0 ? j(rng) : 0.0f;
      if (u(rng) >= keep) continue;
      p.add(0.1f + (static_cast<float>(ix) + 0.5f + du) * kSpacing_m, -0.05f + (static_cast<float>(iy) + 0.5f + dv) * kSpacing_m);
    }
  }
}

TEST(TilingProbe, AGridsCellsTileWithDropoutsOrNot) {
  std::mt19937 rng(1);
  for (const float keep : {1.0f, 0.9f, 0.7f}) {
    TilingProbe p;
    start(p);
    add_grid(p, rng, 0.0f, keep);
    EXPECT_NEAR(p.share(kHalf_rad, kHalf_rad), 1.0f, 0.02f) << keep;
    EXPECT_EQ(cell_scale_for_share(p.share(kHalf_rad, kHalf_rad)), 1.0f) << keep;
  }
}

TEST(TilingProbe, RandomSamplesCoverOneLessOneOverE) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-1.5f, 21.5f);
  for (int trial = 0; trial < 4; ++trial) {
    TilingProbe p;
    start(p);
    for (int i = 0; i < 23 * 23; ++i) p.add(0.1f + u(rng) * kSpacing_m, -0.05f + u(rng) * kSpacing_m);
    const float share = p.share(kHalf_rad, kHalf_rad);
    EXPECT_NEAR(share, 1.0f - std::exp(-1.0f), 0.04f) << trial;
    EXPECT_NEAR(cell_scale_for_share(share), 1.8f, 0.15f) << trial;
  }
}

TEST(TilingProbe, AGridJitteredByHalfAStepLiesBetween) {
  std::mt19937 rng(3);
  TilingProbe p;
  start(p);
  add_grid(p, rng, 0.5f, 1.0f);
  const float share = p.share(kHalf_rad, kHalf_rad);
  EXPECT_NEAR(share, 0.75f, 0.03f);
  EXPECT_GT(cell_scale_for_share(share), 1.05f);
  EXPECT_LT(cell_scale_for_share(share), 1.25f);
}

TEST(TilingProbe, NoMeasureWithoutAPatchOrEnoughPointsOrRoom) {
  TilingProbe none;  // never begun
  none.add(0.15f, 0.0f);
  EXPECT_EQ(none.share(kHalf_rad, kHalf_rad), 0.0f);
  TilingProbe bad;
  bad.begin(std::numeric_limits<float>::quiet_NaN(), 0, 0.2f, 0.015f, kDepth_m);
  bad.add(0.15f, 0.0f);
  EXPECT_EQ(bad.share(kHalf_rad, kHalf_rad), 0.0f);
  TilingProbe few;
  start(few);
  for (int i = 0; i < 100; ++i) few.add(0.1f + 0.001f * static_cast<float>(i), 0.0f);
  EXPECT_EQ(few.share(kHalf_rad, kHalf_rad), 0.0f);  // under kMinPoints
  TilingProbe full;
  start(full);
  for (std::size_t i = 0; i <= TilingProbe::kMaxPoints; ++i) full.add(0.15f, 0.05f);
  EXPECT_EQ(full.share(kHalf_rad, kHalf_rad), 0.0f);  // more than it keeps: no partial measure
  TilingProbe grid;
  std::mt19937 rng(4);
  start(grid);
  add_grid(grid, rng, 0.0f, 1.0f);
  EXPECT_EQ(grid.share(0.0f, kHalf_rad), 0.0f);
  EXPECT_EQ(grid.share(kHalf_rad, std::numeric_limits<float>::quiet_NaN()), 0.0f);
  // Points off the patch and margin, and NaN, are not kept.
  TilingProbe outside;
  start(outside);
  for (int i = 0; i < 1000; ++i) outside.add(5.0f, std::numeric_limits<float>::quiet_NaN());
  add_grid(outside, rng, 0.0f, 1.0f);
  EXPECT_NEAR(outside.share(kHalf_rad, kHalf_rad), 1.0f, 0.02f);
}

TEST(TilingProbe, TheScaleGrowsFromOneAsTheCellsTileLess) {
  EXPECT_EQ(cell_scale_for_share(0.0f), 1.0f);  // not measured
  EXPECT_EQ(cell_scale_for_share(std::numeric_limits<float>::quiet_NaN()), 1.0f);
  EXPECT_EQ(cell_scale_for_share(1.0f), 1.0f);
  EXPECT_EQ(cell_scale_for_share(kGridShare), 1.0f);
  float last = 1.0f;
  for (float s = kGridShare; s > 0.01f; s -= 0.01f) {
    const float f = cell_scale_for_share(s);
    EXPECT_GE(f, last) << s;
    EXPECT_LE(f, kMaxCellScale) << s;
    last = f;
  }
  EXPECT_EQ(cell_scale_for_share(0.05f), kMaxCellScale);
}

}  // namespace
}  // namespace levelscan::detail
