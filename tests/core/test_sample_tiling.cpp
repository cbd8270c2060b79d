// The tiling probe against what its samples' geometry says: cells of a grid tile (share 1, with
// dropouts too), cells of random samples cover 1 - 1/e of what they add up to, and a grid
// jittered by up to half a step lies between (0.75, worked out by brute force on a fine raster).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "sample_cells.hpp"
#include "sample_tiling.hpp"

namespace levelscan::detail {
namespace {

constexpr float kDepth_m = 10.0f;  // (far enough that a flat grid's cells are the angular ones here)
constexpr float kSpacing_m = 0.01f;  // on the wall straight ahead
constexpr float kHalf_rad = 0.5f * kSpacing_m / kDepth_m;

// A patch of 20 spacings at (0.1, -0.05) m, near the axis (cells there are squares of about a
// spacing), and its margin of 1.5 spacings.
void start(TilingProbe& p) {
  p.begin(0.1f, -0.05f, TilingProbe::kPatchSpacings[1] * kSpacing_m, 1.5f * kSpacing_m, kDepth_m);
}

// Points of a grid of kSpacing_m over the patch and its margin, each moved by up to `jitter` of
// a step and kept with probability `keep`. (At a phase to the count image's pixels that puts no
// cell edge exactly on a pixel centre, where rounding would count it twice or not at all: a
// scan's cells, each from its own point, never line up that exactly.)
constexpr float kPhase = 0.5f + 0.137f;
template <class Rng>
void add_grid(TilingProbe& p, Rng& rng, float jitter, float keep) {
  std::uniform_real_distribution<float> j(-jitter, jitter), u(0.0f, 1.0f);
  for (int iy = -3; iy < 24; ++iy) {
    for (int ix = -3; ix < 24; ++ix) {
      const float du = jitter > 0 ? j(rng) : 0.0f, dv = jitter > 0 ? j(rng) : 0.0f;
      if (u(rng) >= keep) continue;
      p.add(0.1f + (static_cast<float>(ix) + kPhase + du) * kSpacing_m, -0.05f + (static_cast<float>(iy) + kPhase + dv) * kSpacing_m);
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

// A grid of kSpacing_m turned by roll_rad about the patch's centre, over the patch and beyond.
void add_rolled_grid(TilingProbe& p, float roll_rad) {
  const float c = std::cos(roll_rad), s = std::sin(roll_rad);
  const float cu = 0.1f + 10 * kSpacing_m, cv = -0.05f + 10 * kSpacing_m;
  for (int iy = -20; iy < 20; ++iy) {
    for (int ix = -20; ix < 20; ++ix) {
      const float a = (static_cast<float>(ix) + kPhase) * kSpacing_m, b = (static_cast<float>(iy) + kPhase) * kSpacing_m;
      p.add(cu + c * a - s * b, cv + s * a + c * b);
    }
  }
}

TEST(TilingProbe, AGridsRollIsItsNeighboursDirection) {
  for (const float roll_deg : {-40.0f, -12.0f, 0.0f, 3.0f, 25.0f, 44.0f}) {
    const float roll = roll_deg * 3.14159265f / 180.0f;
    TilingProbe p;
    start(p);
    add_rolled_grid(p, roll);
    float strength = 0;
    EXPECT_NEAR(p.grid_roll(kSpacing_m, strength), roll, 0.005f) << roll_deg;
    EXPECT_GT(strength, 0.95f) << roll_deg;
    // Cells along the axes overlap a turned grid's and leave gaps; turned with it they tile.
    EXPECT_NEAR(p.share(kHalf_rad, kHalf_rad, CellModel::kPanTilt, roll), 1.0f, 0.02f) << roll_deg;
    if (std::fabs(roll_deg) >= 25) {
      EXPECT_LT(p.share(kHalf_rad, kHalf_rad), 0.92f) << roll_deg;
    }
  }
  // Random samples point every way: no grid. So does a probe without a patch.
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> u(-1.5f, 21.5f);
  TilingProbe random;
  start(random);
  for (int i = 0; i < 529; ++i) random.add(0.1f + u(rng) * kSpacing_m, -0.05f + u(rng) * kSpacing_m);
  float strength = 1;
  random.grid_roll(kSpacing_m, strength);
  EXPECT_LT(strength, 0.2f);
  TilingProbe none;
  EXPECT_EQ(none.grid_roll(kSpacing_m, strength), 0.0f);
  EXPECT_EQ(strength, 0.0f);
  // A roll beyond a right angle's half is no grid's: no measure.
  EXPECT_EQ(random.share(kHalf_rad, kHalf_rad, CellModel::kPanTilt, 0.8f), 0.0f);
}

// turned_cell_rows against a slow reference: every pixel centre tested against the cell's two
// slabs. Cells of every roll, size and phase, partly outside the image too.
TEST(TurnedCells, RowsHoldThePixelCentresInsideTheCell) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> roll(-0.785f, 0.785f), half(0.2f, 4.0f), centre(-3.0f, 23.0f);
  constexpr std::int32_t kMax = 19;  // a 20 x 20 image
  // (every fifth cell at a limit: the largest rolls either way, or ones so small the slabs' bounds
  // overflow to infinity)
  constexpr float kEdgeRolls[4] = {kMaxCellRoll_rad, -kMaxCellRoll_rad, 1e-30f, -1e-30f};
  for (int trial = 0; trial < 2000; ++trial) {
    const float drawn = roll(rng);
    const CellRoll r(trial % 5 == 0 ? kEdgeRolls[(trial / 5) % 4] : drawn);
    const float cx = centre(rng), cy = centre(rng), a = half(rng), b = half(rng);
    bool got[kMax + 1][kMax + 1] = {};
    turned_cell_rows(r, cx, cy, a, b, kMax, kMax, [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) {
      ASSERT_LE(x0, x1);
      ASSERT_LE(x1, static_cast<std::uint32_t>(kMax));
      ASSERT_LE(y, static_cast<std::uint32_t>(kMax));
      for (std::uint32_t x = x0; x <= x1; ++x) got[y][x] = true;
    });
    for (std::int32_t y = 0; y <= kMax; ++y) {
      for (std::int32_t x = 0; x <= kMax; ++x) {
        const double dx = x - static_cast<double>(cx), dy = y - static_cast<double>(cy);
        const double along = dx * static_cast<double>(r.c) + dy * static_cast<double>(r.s);
        const double across = dy * static_cast<double>(r.c) - dx * static_cast<double>(r.s);
        const double da = std::fabs(along) - static_cast<double>(a), db = std::fabs(across) - static_cast<double>(b);
        if (std::fabs(da) < 1e-4 || std::fabs(db) < 1e-4) continue;  // (on an edge: either way)
        EXPECT_EQ(got[y][x], da < 0 && db < 0) << trial << " " << x << "," << y;
      }
    }
  }
  // NaN, or a negative side, holds nothing; an infinite one holds the image, clamped.
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  struct Odd {
    float cx, cy, a, b;
    int rows;
  };
  for (const Odd& o : {Odd{nan, 5, 2, 2, 0}, Odd{5, nan, 2, 2, 0}, Odd{5, 5, nan, 2, 0}, Odd{5, 5, -1, 2, 0},
                       Odd{inf, 5, 2, 2, 0}, Odd{5, -inf, 2, 2, 0}, Odd{5, 5, inf, inf, kMax + 1}}) {
    int rows = 0;
    turned_cell_rows(CellRoll(0.3f), o.cx, o.cy, o.a, o.b, kMax, kMax, [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) {
      ++rows;
      EXPECT_LE(y, static_cast<std::uint32_t>(kMax));
      EXPECT_LE(x0, x1);
      EXPECT_LE(x1, static_cast<std::uint32_t>(kMax));
    });
    EXPECT_EQ(rows, o.rows) << o.cx << " " << o.cy << " " << o.a << " " << o.b;
  }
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
  TilingProbe full;  // points all in one spot fill it however small the patch: no measure
  start(full);
  for (std::size_t i = 0; i <= 2 * TilingProbe::kMaxPoints; ++i) full.add(0.2f, 0.05f);
  EXPECT_EQ(full.share(kHalf_rad, kHalf_rad), 0.0f);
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

TEST(TilingProbe, APatchTooFullShrinksAboutItsCentreAndStillMeasures) {
  // 80 spacings a side hold 6,900 points of a grid: the patch shrinks until they fit, keeping
  // every point of its last window (a grid's share stays 1, random samples' 1 - 1/e). At 10 m,
  // where cells half a metre off the axis are still the grid's (at 3 m they would be 3-4%
  // larger than a grid even on the wall: the probe would see them overlap).
  std::mt19937 rng(5);
  const float depth_m = 10.0f, half_rad = 0.5f * kSpacing_m / depth_m;
  const float side_m = 80.0f * kSpacing_m, u0_m = -0.5f * side_m;
  TilingProbe grid;
  grid.begin(u0_m, u0_m, side_m, 1.5f * kSpacing_m, depth_m);
  for (int iy = -2; iy < 82; ++iy) {
    for (int ix = -2; ix < 82; ++ix) {
      grid.add(u0_m + (static_cast<float>(ix) + kPhase) * kSpacing_m, u0_m + (static_cast<float>(iy) + kPhase) * kSpacing_m);
    }
  }
  EXPECT_LT(grid.side_m(), 0.8f * side_m);
  EXPECT_GT(grid.side_m(), 0.5f * side_m);
  EXPECT_NEAR(grid.share(half_rad, half_rad), 1.0f, 0.02f);
  TilingProbe random;
  random.begin(u0_m, u0_m, side_m, 1.5f * kSpacing_m, depth_m);
  std::uniform_real_distribution<float> u(-1.5f, 81.5f);
  for (int i = 0; i < 83 * 83; ++i) random.add(u0_m + u(rng) * kSpacing_m, u0_m + u(rng) * kSpacing_m);
  EXPECT_LT(random.side_m(), 0.8f * side_m);
  EXPECT_NEAR(random.share(half_rad, half_rad), 1.0f - std::exp(-1.0f), 0.025f);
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
