#include "levelscan/core/level_scanner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numeric>
#include <random>
#include <vector>

#include "cloud_builders.hpp"
#include "reference_scan.hpp"

namespace levelscan {
namespace {

using testing::add_wall_x;

ScanParams fine_params() {
  ScanParams p;
  p.lvlS_m = 0.02f;
  p.qD_m = 0.01f;
  p.close_px = 1;
  p.open_px = 1;
  p.min_area_m2 = 0.01f;
  p.min_points = 10;
  return p;
}

Status run(LevelScanner& s, const std::vector<float>& xyz, const ScanParams& p) {
  return s.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p);
}

TEST(LevelScanner, RectangleOnAGridHasItsExactArea) {
  // 2.0 m x 1.0 m sampled every 2 cm at x = 3: 100 x 50 samples, each standing for 4 cm^2.
  for (float qd : {0.005f, 0.01f, 0.02f}) {
    std::vector<float> xyz;
    add_wall_x(xyz, 3.0f, -1.0f, 0.3f, 2.0f, 1.0f, 0.02f);
    LevelScanner s;
    ScanParams p = fine_params();
    p.qD_m = qd;
    p.close_px = static_cast<int>(std::ceil(0.02f / qd));
    ASSERT_EQ(run(s, xyz, p), Status::kOk);
    ASSERT_EQ(s.planes().size(), 1u) << "qD " << qd;
    const PlaneStats& pl = s.planes()[0];
    EXPECT_NEAR(pl.area_m2, 2.0f, 2.0f * 0.01f) << "qD " << qd;
    EXPECT_NEAR(pl.level_m, 3.0f, 1e-4f);
    EXPECT_NEAR(pl.mean_m.x(), 3.0f, 1e-4f);
    EXPECT_NEAR(pl.mean_m.y(), 0.0f, 1e-3f);
    EXPECT_NEAR(pl.mean_m.z(), 0.8f, 1e-3f);
    EXPECT_NEAR(pl.std_m.y(), 2.0f / std::sqrt(12.0f), 2e-3f);
    EXPECT_EQ(pl.points, 5000u);
    EXPECT_NEAR(pl.spacing_m, 0.02f, 0.002f);
  }
}

// Sample cells of a grid of step step_rad, seen from the origin at pixels of qd_m, with no close
// or open: the cells alone must tile the plane.
ScanParams cells_alone(float qd_m, double step_rad) {
  ScanParams p = fine_params();
  p.qD_m = qd_m;
  p.close_px = 0;
  p.open_px = 0;
  p.project_from_origin = true;
  p.footprint_rad = static_cast<float>(step_rad);
  return p;
}

/// Scans xyz with p and expects one plane, area_m2 within `share` of it.
void expect_one_plane(LevelScanner& s, const std::vector<float>& xyz, const ScanParams& p, double area_m2,
                      double share = 0.01) {
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_NEAR(s.planes()[0].area_m2, area_m2, share * area_m2);
}

float largest_area(const LevelScanner& s) {
  float largest = 0;
  for (const PlaneStats& pl : s.planes()) largest = std::max(largest, pl.area_m2);
  return largest;
}

// A pan/tilt grid whose rows lie three times further apart than its columns, seen on the plane
// x = 3: each sample's cell has the area pan * tilt * J (J the grid's Jacobian on the plane).
TEST(LevelScanner, FootprintsOfAnUnevenGridCoverItsPlane) {
  const double pan_rad = 0.002, tilt_rad = 0.006, kDeg = 3.14159265358979 / 180.0;
  std::vector<float> xyz;
  double cells_m2 = 0;
  for (double t = -10 * kDeg; t <= 10 * kDeg + 1e-9; t += tilt_rad) {
    for (double a = -15 * kDeg; a <= 15 * kDeg + 1e-9; a += pan_rad) {
      const double dx = std::cos(t) * std::cos(a), dy = std::cos(t) * std::sin(a), dz = std::sin(t);
      const double x = 3.0, y = 3.0 * dy / dx, z = 3.0 * dz / dx;
      xyz.insert(xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
      const double rho2 = x * x + y * y;
      cells_m2 += pan_rad * tilt_rad * std::sqrt(rho2) * (rho2 + z * z) / x;
    }
  }
  ScanParams p = cells_alone(0.004f, pan_rad);
  p.footprint_tilt_rad = static_cast<float>(tilt_rad);
  LevelScanner s;
  expect_one_plane(s, xyz, p, cells_m2);
  // Square cells of the same area leave gaps between the rows: the plane comes out short.
  p.footprint_rad = p.footprint_tilt_rad = static_cast<float>(std::sqrt(pan_rad * tilt_rad));
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  EXPECT_LT(largest_area(s), 0.95 * cells_m2);
  // A tilt step equal to the pan step is the square grid's footprint.
  p.footprint_tilt_rad = 0;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  const std::vector<PlaneStats> square(s.planes().begin(), s.planes().end());
  p.footprint_tilt_rad = p.footprint_rad;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_EQ(s.planes().size(), square.size());
  for (std::size_t i = 0; i < square.size(); ++i) {
    EXPECT_EQ(s.planes()[i].area_m2, square[i].area_m2);
    EXPECT_EQ(s.planes()[i].pixels, square[i].pixels);
  }
}

// A pinhole's image grid (even in y/x and z/x, a depth camera's) over +-60 x +-45 degrees, seen
// on the plane x = 2: every cell is step^2 x^2, the same all over the plane, and they tile it.
// Pan/tilt cells of the same total area are too small at the centre and too large at the edges.
TEST(LevelScanner, FootprintsOfAPinholeGridCoverItsPlane) {
  const double step = 0.008, x = 2.0, tan_u = std::tan(60.0 * 3.14159265358979 / 180.0), tan_v = 1.0;
  std::vector<float> xyz;
  double cells_m2 = 0, pan_tilt_j = 0;
  for (double q = -tan_v; q <= tan_v + 1e-9; q += step) {
    for (double p = -tan_u; p <= tan_u + 1e-9; p += step) {
      const double y = x * p, z = x * q;
      xyz.insert(xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
      cells_m2 += step * step * x * x;
      const double rho2 = x * x + y * y;
      pan_tilt_j += std::sqrt(rho2) * (rho2 + z * z) / x;
    }
  }
  ScanParams p = cells_alone(0.006f, step);
  p.cells = CellModel::kPinhole;
  LevelScanner s;
  expect_one_plane(s, xyz, p, cells_m2, 0.005);
  // The pan/tilt step whose cells add up to the same area: at the centre the cells are half the
  // spacing, and the plane falls apart into rows and columns of them.
  p.cells = CellModel::kPanTilt;
  p.footprint_rad = static_cast<float>(std::sqrt(cells_m2 / pan_tilt_j));
  EXPECT_LT(p.footprint_rad, 0.6 * step);
  Capacities many;  // (room for all its pieces, a cell or a few each)
  many.max_components_per_level = kMaxComponentsLimit;
  LevelScanner pieces(many);
  ASSERT_EQ(run(pieces, xyz, p), Status::kOk);
  EXPECT_EQ(pieces.summary().points_unscanned, 0u);
  EXPECT_GT(pieces.summary().components, 1000u);
  EXPECT_LT(largest_area(pieces), 0.5 * cells_m2);
}

// A pan/tilt grid rolled 30 degrees about X (the scanner rolled, its cloud levelled), seen on
// the plane x = 3: cells turned with the grid tile the plane; cells along the axes leave gaps.
TEST(LevelScanner, FootprintsOfARolledGridCoverItsPlane) {
  const double step = 0.003, kDeg = 3.14159265358979 / 180.0, roll = 30 * kDeg;
  std::vector<float> xyz;
  double cells_m2 = 0;
  for (double t = -8 * kDeg; t <= 8 * kDeg + 1e-9; t += step) {
    for (double a = -12 * kDeg; a <= 12 * kDeg + 1e-9; a += step) {
      const double dx = std::cos(t) * std::cos(a), dy0 = std::cos(t) * std::sin(a), dz0 = std::sin(t);
      const double dy = std::cos(roll) * dy0 - std::sin(roll) * dz0, dz = std::sin(roll) * dy0 + std::cos(roll) * dz0;
      const double x = 3.0, y = 3.0 * dy / dx, z = 3.0 * dz / dx;
      xyz.insert(xyz.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
      const double y0 = 3.0 * dy0 / dx, rho2 = x * x + y0 * y0;  // (J in the grid's own frame)
      cells_m2 += step * step * std::sqrt(rho2) * (rho2 + 9.0 * dz0 * dz0 / (dx * dx)) / x;
    }
  }
  ScanParams p = cells_alone(0.003f, step);
  p.cell_roll_rad = static_cast<float>(roll);
  LevelScanner s;
  expect_one_plane(s, xyz, p, cells_m2);
  p.cell_roll_rad = 0;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  float total = 0;
  for (const PlaneStats& pl : s.planes()) total += pl.area_m2;
  EXPECT_LT(total, 0.95 * cells_m2);
  // Beyond a right angle's half (or NaN), a roll is no grid's.
  for (const float bad : {0.8f, -0.8f, std::numeric_limits<float>::quiet_NaN()}) {
    p.cell_roll_rad = bad;
    EXPECT_EQ(run(s, xyz, p), Status::kInvalidArgument);
  }
}

TEST(LevelScanner, AnUnknownCellModelIsRejected) {
  std::vector<float> xyz;
  add_wall_x(xyz, 2.0f, 0.0f, 0.0f, 1.2f, 0.8f, 0.01f);
  ScanParams p = fine_params();
  p.footprint_rad = 0.005f;
  std::uint8_t bad = 7;
  std::memcpy(&p.cells, &bad, 1);
  LevelScanner s;
  EXPECT_EQ(run(s, xyz, p), Status::kInvalidArgument);
}

TEST(LevelScanner, KnownSpacingGivesExactRectangleArea) {
  std::vector<float> xyz;
  add_wall_x(xyz, 2.0f, 0.0f, 0.0f, 1.2f, 0.8f, 0.01f);
  LevelScanner s;
  ScanParams p = fine_params();
  p.spacing_m = 0.01f;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_NEAR(s.planes()[0].area_m2, 0.96f, 0.96f * 0.005f);
  EXPECT_NEAR(s.planes()[0].raster_area_m2, 0.96f, 0.96f * 0.05f);
}

TEST(LevelScanner, PlanesAtTheSameLevelAreSeparateComponents) {
  std::vector<float> xyz;
  add_wall_x(xyz, 2.0f, -1.0f, 0.0f, 0.6f, 1.0f, 0.01f);
  add_wall_x(xyz, 2.0f, -0.3f, 0.0f, 0.5f, 1.0f, 0.01f);  // 10 cm gap
  add_wall_x(xyz, 2.0f, 0.3f, 0.0f, 0.5f, 1.0f, 0.01f);   // 10 cm gap
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(s.planes().size(), 3u);
  EXPECT_NEAR(s.planes()[0].area_m2, 0.6f, 0.6f * 0.01f);
  EXPECT_NEAR(s.planes()[1].area_m2, 0.5f, 0.5f * 0.01f);
  EXPECT_NEAR(s.planes()[2].area_m2, 0.5f, 0.5f * 0.01f);
  EXPECT_EQ(s.planes()[0].level_index, s.planes()[2].level_index);
}

TEST(LevelScanner, NoisyPlaneIsOnePlaneWithItsNoiseAsStd) {
  std::vector<float> xyz;
  add_wall_x(xyz, 4.0f, -1.5f, -0.5f, 3.0f, 2.0f, 0.01f, 0.005f, 7);
  LevelScanner s;
  ScanParams p = fine_params();
  p.lvlS_m = 0.03f;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_GE(s.planes().size(), 1u);
  const PlaneStats& pl = s.planes()[0];
  EXPECT_NEAR(pl.area_m2, 6.0f, 6.0f * 0.01f);
  EXPECT_NEAR(pl.std_m.x(), 0.005f, 0.001f);
  EXPECT_NEAR(pl.level_m, 4.0f, 0.002f);
  EXPECT_GT(pl.points, 59000u * 95u / 100u);
}

TEST(LevelScanner, PlanesAtSeveralDepthsComeOutInLevelOrder) {
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  add_wall_x(xyz, 1.5f, 0.0f, 0.0f, 0.7f, 0.5f, 0.01f);
  add_wall_x(xyz, 2.5f, 0.0f, 0.0f, 0.9f, 0.5f, 0.01f);
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(s.planes().size(), 3u);
  EXPECT_NEAR(s.planes()[0].level_m, 1.0f, 1e-4f);
  EXPECT_NEAR(s.planes()[1].level_m, 1.5f, 1e-4f);
  EXPECT_NEAR(s.planes()[2].level_m, 2.5f, 1e-4f);
  EXPECT_LT(s.planes()[0].level_index, s.planes()[1].level_index);
}

TEST(LevelScanner, ScansAlongYAndZ) {
  // The same rectangle, rotated so that it faces Y, then Z.
  std::vector<float> base;
  add_wall_x(base, 1.0f, 0.0f, 0.0f, 0.8f, 0.6f, 0.01f);
  for (Axis a : {Axis::kY, Axis::kZ}) {
    std::vector<float> xyz(base.size());
    const int ai = static_cast<int>(a);
    for (std::size_t i = 0; i < base.size(); i += 3) {
      float q[3] = {base[i + 1], base[i + 2], base[i + 1]};
      q[ai] = base[i];
      q[(ai + 1) % 3] = base[i + 1];
      q[(ai + 2) % 3] = base[i + 2];
      std::copy(q, q + 3, xyz.begin() + static_cast<long>(i));
    }
    LevelScanner s;
    ScanParams p = fine_params();
    p.axis = a;
    ASSERT_EQ(run(s, xyz, p), Status::kOk);
    ASSERT_EQ(s.planes().size(), 1u);
    EXPECT_NEAR(s.planes()[0].area_m2, 0.48f, 0.48f * 0.01f);
    EXPECT_NEAR(s.planes()[0].mean_m[ai], 1.0f, 1e-4f);
    EXPECT_EQ(s.planes()[0].axis, a);
  }
}

TEST(LevelScanner, EmptyInputIsOkWithNoPlanes) {
  LevelScanner s;
  std::vector<float> xyz;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  EXPECT_EQ(s.planes().size(), 0u);
  EXPECT_EQ(s.summary().points_in, 0u);
  EXPECT_EQ(s.summary().levels, 0u);
}

TEST(LevelScanner, OnePointIsOneLevelAndNoPlane) {
  LevelScanner s;
  std::vector<float> xyz{1.0f, 2.0f, 3.0f};
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  EXPECT_EQ(s.planes().size(), 0u);
  EXPECT_EQ(s.summary().levels, 1u);
  EXPECT_EQ(s.summary().points_scanned, 1u);
}

TEST(LevelScanner, AllPointsOnOneLevel) {
  std::vector<float> xyz;
  add_wall_x(xyz, 0.0f, 0.0f, 0.0f, 1.0f, 1.0f, 0.01f);
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  EXPECT_EQ(s.summary().levels, 1u);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_EQ(s.summary().points_in_planes, 10000u);
  EXPECT_NEAR(s.planes()[0].area_m2, 1.0f, 0.01f);
}

TEST(LevelScanner, BadParametersAreRejected) {
  std::vector<float> xyz{0, 0, 0};
  LevelScanner s;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto with = [](auto f) {
    ScanParams p;
    f(p);
    return p;
  };
  const ScanParams bad[] = {
      with([](ScanParams& p) { p.lvlS_m = 0; }),      with([](ScanParams& p) { p.lvlS_m = -1; }),
      with([&](ScanParams& p) { p.lvlS_m = nan; }),   with([](ScanParams& p) { p.qD_m = 0; }),
      with([](ScanParams& p) { p.qD_m = -0.01f; }),   with([](ScanParams& p) { p.lvlRS = 0.5f; }),
      with([&](ScanParams& p) { p.lvlRS = nan; }),    with([](ScanParams& p) { p.close_px = -1; }),
      with([](ScanParams& p) { p.open_px = 99; }),    with([](ScanParams& p) { p.min_area_m2 = -1; }),
      with([](ScanParams& p) {
        p.has_range = true;
        p.range_lo_m = 2;
        p.range_hi_m = 1;
      }),
      with([](ScanParams& p) { p.axis = static_cast<Axis>(7); }),
      with([](ScanParams& p) { p.footprint_tilt_rad = -0.01f; }),
      with([&](ScanParams& p) { p.footprint_tilt_rad = nan; }),
      with([](ScanParams& p) { p.footprint_tilt_rad = 0.3f; }),
  };
  for (const ScanParams& p : bad) {
    EXPECT_EQ(run(s, xyz, p), Status::kInvalidArgument);
    EXPECT_EQ(s.planes().size(), 0u);
  }
  EXPECT_EQ(run(s, xyz, ScanParams{}), Status::kOk);
}

TEST(LevelScanner, InvalidCapacitiesAreReported) {
  Capacities c;
  c.max_points = 0;
  LevelScanner s(c);
  EXPECT_FALSE(s.ok());
  std::vector<float> xyz{0, 0, 0};
  EXPECT_EQ(run(s, xyz, ScanParams{}), Status::kInvalidArgument);
}

TEST(LevelScanner, NonFinitePointsAreCountedAndSkipped) {
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const float bad[][3] = {{nan, 0, 0}, {0, nan, 0}, {0, 0, nan}, {inf, 0, 0}, {0, -inf, 0}};
  for (auto& q : bad) xyz.insert(xyz.end(), q, q + 3);
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  EXPECT_EQ(s.summary().points_rejected, 5u);
  EXPECT_EQ(s.summary().points_scanned, 2500u);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_EQ(s.labels()[2500], kNoLabel);
}

TEST(LevelScanner, PointsBeyondCapacityAreCounted) {
  Capacities c;
  c.max_points = 1000;
  LevelScanner s(c);
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);  // 2500 points
  EXPECT_EQ(run(s, xyz, fine_params()), Status::kResourceExhausted);
  EXPECT_EQ(s.summary().points_over_capacity, 1500u);
  EXPECT_EQ(s.summary().points_scanned, 1000u);
}

TEST(LevelScanner, ImageLargerThanTheWorkspaceIsReportedAndCounted) {
  Capacities c;
  c.max_image_side = 32;
  c.max_image_pixels = 1024;
  LevelScanner s(c);
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 1.0f, 1.0f, 0.01f);  // 100 x 100 pixels at 1 cm
  add_wall_x(xyz, 2.0f, 0.0f, 0.0f, 0.1f, 0.1f, 0.01f);  // fits
  ScanParams p = fine_params();
  EXPECT_EQ(run(s, xyz, p), Status::kResourceExhausted);
  EXPECT_EQ(s.summary().points_unscanned, 10000u);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_NEAR(s.planes()[0].level_m, 2.0f, 1e-4f);
}

TEST(LevelScanner, LevelsFitTellsWhichPixelSizesAScanCanImage) {
  // Walls at three depths, the largest 1.4 x 1 m, a footprint growing the frames further out:
  // levels_fit after a coarse scan must say exactly whether a scan at the trial qD images every
  // level, checked against that scan itself over a sweep of pixel sizes.
  Capacities c;
  c.max_image_pixels = 64 * 1024;
  c.max_image_side = 1024;
  LevelScanner s(c);
  std::vector<float> xyz;
  add_wall_x(xyz, 1.5f, -0.7f, -0.5f, 1.4f, 1.0f, 0.01f);
  add_wall_x(xyz, 2.5f, 0.2f, 0.1f, 0.5f, 0.6f, 0.01f);
  add_wall_x(xyz, 3.5f, -0.9f, 0.3f, 0.3f, 0.3f, 0.01f);
  ScanParams coarse = fine_params();
  coarse.qD_m = 0.04f;
  coarse.project_from_origin = true;
  int fits = 0, misses = 0;
  for (float qd = 0.003f; qd < 0.012f; qd *= 1.05f) {
    ScanParams trial = coarse;
    trial.qD_m = qd;
    trial.footprint_rad = 0.004f;
    trial.close_px = 2;
    ASSERT_EQ(run(s, xyz, coarse), Status::kOk);
    bool fit = false;
    ASSERT_EQ(s.levels_fit(trial, fit), Status::kOk);
    const Status scanned = run(s, xyz, trial);
    EXPECT_EQ(fit, scanned == Status::kOk) << "qD " << qd;
    EXPECT_EQ(fit, s.summary().points_unscanned == 0) << "qD " << qd;
    (fit ? fits : misses) += 1;
  }
  EXPECT_GT(fits, 3);  // the sweep crosses the capacity
  EXPECT_GT(misses, 3);
}

TEST(LevelScanner, LevelsFitRefusesOtherLevelsAndTickModeScans) {
  LevelScanner s;
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  ScanParams p = fine_params();
  ASSERT_EQ(run(s, xyz, p), Status::kOk);  // tick mode: pixel boxes of this qD only
  bool fit = true;
  EXPECT_EQ(s.levels_fit(p, fit), Status::kInvalidArgument);
  EXPECT_FALSE(fit);
  p.project_from_origin = true;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  EXPECT_EQ(s.levels_fit(p, fit), Status::kOk);
  EXPECT_TRUE(fit);
  ScanParams other = p;
  other.lvlS_m = 0.03f;  // other levels
  EXPECT_EQ(s.levels_fit(other, fit), Status::kInvalidArgument);
  other = p;
  other.axis = Axis::kY;
  EXPECT_EQ(s.levels_fit(other, fit), Status::kInvalidArgument);
  other = p;
  other.qD_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(s.levels_fit(other, fit), Status::kInvalidArgument);
  EXPECT_EQ(s.params().qD_m, p.qD_m);  // the scan's own parameters stay
}

TEST(LevelScanner, HolesOverflowingTheLabellingAreCounted) {
  // A wall with a one-pixel sampling hole every `pitch` cm: filling them labels the background,
  // one component per hole and the outside. More than the workspace holds, and the level cannot
  // be imaged: its points must be counted as unscanned and the scan reported exhausted (they were
  // lost silently before). The holes have room for at least kMinHoleComponents, whatever the
  // level's own component capacity (a noisy wall at fine pixels has more than 4,096 holes).
  auto wall = [](int side, int pitch) {
    std::vector<float> xyz;
    for (int j = 0; j < side; ++j) {
      for (int i = 0; i < side; ++i) {
        if (i % pitch == pitch / 2 && j % pitch == pitch / 2) continue;
        xyz.insert(xyz.end(), {1.0f, (static_cast<float>(i) + 0.5f) * 0.01f, (static_cast<float>(j) + 0.5f) * 0.01f});
      }
    }
    return xyz;
  };
  ScanParams p = fine_params();
  p.close_px = 0;
  p.open_px = 0;
  p.fill_holes_max_m2 = 0.001f;
  Capacities c;
  c.max_components_per_level = 16;
  // 100 holes in a level of at most 16 components: the holes still fit, and are filled.
  const std::vector<float> few = wall(100, 10);
  LevelScanner small(c);
  ASSERT_EQ(run(small, few, p), Status::kOk);
  ASSERT_EQ(small.planes().size(), 1u);
  EXPECT_EQ(small.planes()[0].pixels, 10000u);
  // 130 x 130 = 16,900 holes: more than kMinHoleComponents.
  static_assert(130u * 130u + 1u > kMinHoleComponents, "the holes overflow");
  const std::vector<float> many = wall(390, 3);
  EXPECT_EQ(run(small, many, p), Status::kResourceExhausted);
  EXPECT_EQ(small.summary().points_unscanned, 390u * 390u - 130u * 130u);
  EXPECT_EQ(small.planes().size(), 0u);
  // With room for the holes the same wall is one plane with its holes filled.
  Capacities roomy_caps;
  roomy_caps.max_components_per_level = 1u << 15;
  LevelScanner roomy(roomy_caps);
  ASSERT_EQ(run(roomy, many, p), Status::kOk);
  ASSERT_EQ(roomy.planes().size(), 1u);
  EXPECT_EQ(roomy.planes()[0].pixels, 390u * 390u);
}

TEST(LevelScanner, PlaneCapacityDropsAreCounted) {
  Capacities c;
  c.max_planes = 2;
  LevelScanner s(c);
  std::vector<float> xyz;
  for (int i = 0; i < 4; ++i) add_wall_x(xyz, 1.0f + 0.5f * static_cast<float>(i), 0.0f, 0.0f, 0.3f, 0.3f, 0.01f);
  EXPECT_EQ(run(s, xyz, fine_params()), Status::kResourceExhausted);
  EXPECT_EQ(s.planes().size(), 2u);
  EXPECT_EQ(s.summary().planes_dropped, 2u);
}

TEST(LevelScanner, GivenRangeLimitsTheScanAndCountsTheRest) {
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  add_wall_x(xyz, 3.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  ScanParams p = fine_params();
  p.has_range = true;
  p.range_lo_m = 2.5f;
  p.range_hi_m = 4.0f;
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_NEAR(s.planes()[0].level_m, 3.0f, 1e-4f);
  EXPECT_EQ(s.summary().points_outside_range, 2500u);
  EXPECT_FLOAT_EQ(s.summary().range_lo_m, 2.5f);
}

TEST(LevelScanner, FarOutliersWidenBucketsButKeepResults) {
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  xyz.insert(xyz.end(), {5000.0f, 0.0f, 0.0f});  // 250k level steps away
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  EXPECT_NEAR(s.planes()[0].area_m2, 0.25f, 0.25f * 0.01f);
  EXPECT_EQ(s.summary().levels, 2u);
}

TEST(LevelScanner, RangeTooLongForTicksIsOutOfRange) {
  std::vector<float> xyz{0, 0, 0, 1e9f, 0, 0};
  LevelScanner s;
  EXPECT_EQ(run(s, xyz, fine_params()), Status::kOutOfRange);
}

TEST(LevelScanner, LabelsKeepTheLargestPlane) {
  // Two planes 2.5 cm apart in X: their level windows overlap, so the overlap points belong to
  // both levels; Eq. 10 gives each point the larger plane.
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 1.0f, 1.0f, 0.01f);
  add_wall_x(xyz, 1.03f, 0.2f, 0.2f, 0.3f, 0.3f, 0.01f);
  LevelScanner s;
  ScanParams p = fine_params();
  ASSERT_EQ(run(s, xyz, p), Status::kOk);
  ASSERT_GE(s.planes().size(), 1u);
  std::uint32_t largest = 0;
  for (const PlaneStats& pl : s.planes()) {
    if (pl.area_m2 > s.planes()[largest].area_m2) largest = pl.id;
  }
  for (std::uint32_t i = 0; i < 10000; ++i) EXPECT_EQ(s.labels()[i], static_cast<std::int16_t>(largest));
}

TEST(LevelScanner, EigenViewsGiveTheSameResult) {
  std::vector<float> xyz;
  add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.6f, 0.4f, 0.01f, 0.002f);
  const std::size_t n = xyz.size() / 3;
  std::vector<Eigen::Vector3f> vecs(n);
  Eigen::Matrix3Xf m3(3, static_cast<Eigen::Index>(n));
  Eigen::MatrixX3f mx(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    vecs[i] = Eigen::Vector3f(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]);
    m3.col(static_cast<Eigen::Index>(i)) = vecs[i];
    mx.row(static_cast<Eigen::Index>(i)) = vecs[i].transpose();
  }
  LevelScanner a, b, c, d;
  ASSERT_EQ(run(a, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(b.scan(CloudView::from_vectors(vecs.data(), n), fine_params()), Status::kOk);
  ASSERT_EQ(c.scan(CloudView::from_matrix(m3), fine_params()), Status::kOk);
  ASSERT_EQ(d.scan(CloudView::from_matrix(mx), fine_params()), Status::kOk);
  for (LevelScanner* o : {&b, &c, &d}) {
    ASSERT_EQ(o->planes().size(), a.planes().size());
    EXPECT_EQ(o->planes()[0].area_m2, a.planes()[0].area_m2);
    EXPECT_EQ(o->planes()[0].mean_m, a.planes()[0].mean_m);
  }
}

void expect_identical(const PlaneStats& a, const PlaneStats& b) {
  EXPECT_EQ(a.level_m, b.level_m);
  EXPECT_EQ(a.area_m2, b.area_m2);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(a.mean_m, b.mean_m);
  EXPECT_EQ(a.var_m2, b.var_m2);
  EXPECT_EQ(a.mode_m, b.mode_m);
  EXPECT_EQ(a.bbox_min_m, b.bbox_min_m);
  EXPECT_EQ(a.bbox_max_m, b.bbox_max_m);
  EXPECT_EQ(a.origin_m, b.origin_m);
}

TEST(LevelScanner, ResultsAreIndependentOfPointOrder) {
  for (std::uint32_t seed = 1; seed <= 10; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed);
    const std::size_t n = xyz.size() / 3;
    std::vector<std::size_t> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), std::mt19937(seed));
    std::vector<float> shuffled(xyz.size());
    for (std::size_t i = 0; i < n; ++i) {
      std::copy_n(&xyz[3 * perm[i]], 3, &shuffled[3 * i]);
    }
    LevelScanner a, b;
    ASSERT_EQ(run(a, xyz, fine_params()), Status::kOk);
    ASSERT_EQ(run(b, shuffled, fine_params()), Status::kOk);
    ASSERT_EQ(a.planes().size(), b.planes().size()) << "seed " << seed;
    for (std::size_t i = 0; i < a.planes().size(); ++i) expect_identical(a.planes()[i], b.planes()[i]);
    for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(a.labels()[perm[i]], b.labels()[i]);
  }
}

TEST(LevelScanner, RepeatedScansAreIdentical) {
  std::vector<float> xyz = testing::random_cloud(42);
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  std::vector<PlaneStats> first(s.planes().begin(), s.planes().end());
  ASSERT_EQ(run(s, testing::random_cloud(43), fine_params()), Status::kOk);
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(first.size(), s.planes().size());
  for (std::size_t i = 0; i < first.size(); ++i) expect_identical(first[i], s.planes()[i]);
}

TEST(LevelScanner, MatchesTheSlowReferenceOnRandomClouds) {
  std::mt19937 prm(99);
  std::size_t compared = 0;
  for (std::uint32_t seed = 1; seed <= 60; ++seed) {
    const std::vector<float> xyz = testing::random_cloud(seed, 300);
    ScanParams p;
    p.axis = static_cast<Axis>(seed % 3);
    p.lvlS_m = std::uniform_real_distribution<float>(0.01f, 0.05f)(prm);
    p.lvlRS = std::uniform_real_distribution<float>(1.0f, 4.0f)(prm);
    p.qD_m = std::uniform_real_distribution<float>(0.01f, 0.05f)(prm);
    p.close_px = static_cast<int>(seed % 3);
    p.open_px = static_cast<int>((seed / 3) % 2);
    p.min_area_m2 = 0.01f;
    p.min_points = 5;
    p.fill_holes_max_m2 = (seed % 4 == 0) ? 0.0f : 0.002f * static_cast<float>(seed % 4);
    LevelScanner s;
    ASSERT_EQ(run(s, xyz, p), Status::kOk);
    const auto ref = testing::reference_scan(xyz, p);
    ASSERT_EQ(s.planes().size(), ref.size()) << "seed " << seed;
    for (std::size_t i = 0; i < ref.size(); ++i) {
      const PlaneStats& a = s.planes()[i];
      const testing::RefPlane& r = ref[i];
      EXPECT_EQ(a.level_index, r.level_index) << "seed " << seed << " plane " << i;
      EXPECT_EQ(a.points, r.points) << "seed " << seed << " plane " << i;
      EXPECT_EQ(a.pixels, r.pixels) << "seed " << seed << " plane " << i;
      EXPECT_NEAR(a.level_m, r.level_m, 1e-5);
      EXPECT_NEAR(a.raster_area_m2, r.raster_area_m2, 1e-6);
      EXPECT_NEAR(a.area_m2, r.area_m2, 1e-5 + 1e-5 * r.area_m2);
      for (int d = 0; d < 3; ++d) {
        EXPECT_NEAR(a.mean_m[d], r.mean[d], 2e-5) << "seed " << seed << " axis " << d;
        EXPECT_NEAR(a.std_m[d], r.std[d], 2e-5) << "seed " << seed << " axis " << d;
      }
      for (std::uint32_t m : r.members) {
        // Eq. 10: the point carries this plane or a larger one.
        const std::int16_t lab = s.labels()[m];
        ASSERT_NE(lab, kNoLabel);
        EXPECT_GE(s.planes()[static_cast<std::size_t>(lab)].area_m2, a.area_m2);
      }
      ++compared;
    }
  }
  EXPECT_GT(compared, 60u);  // the random clouds do contain planes
}

TEST(LevelScanner, RenderPlaneReproducesItsPixels) {
  std::vector<float> xyz;
  add_wall_x(xyz, 2.0f, -1.0f, 0.0f, 0.6f, 1.0f, 0.01f);
  add_wall_x(xyz, 2.0f, -0.3f, 0.0f, 0.5f, 1.0f, 0.01f);
  LevelScanner s;
  ASSERT_EQ(run(s, xyz, fine_params()), Status::kOk);
  ASSERT_EQ(s.planes().size(), 2u);
  std::vector<std::uint64_t> words(BitImage::words_for(s.planes()[1].image_width, s.planes()[1].image_height));
  BitImage img;
  ASSERT_EQ(s.render_plane(1, Span<std::uint64_t>(words), img), Status::kOk);
  EXPECT_EQ(img.count(), s.planes()[1].pixels);
  ASSERT_EQ(s.render_level(1, Span<std::uint64_t>(words), img), Status::kOk);
  EXPECT_EQ(img.count(), s.planes()[0].pixels + s.planes()[1].pixels);
  EXPECT_EQ(s.render_plane(7, Span<std::uint64_t>(words), img), Status::kNotFound);
  std::vector<std::uint32_t> idx(6000);
  EXPECT_EQ(s.plane_points(1, Span<std::uint32_t>(idx)), 5000u);
}

// keep_largest_level: every render equals a scanner's that keeps nothing, in tick and float
// mode, whether into the kept words (which uses them up) or elsewhere.
TEST(LevelScanner, KeptLargestLevelRendersTheSameImages) {
  std::vector<float> xyz;
  add_wall_x(xyz, 2.0f, -1.0f, 0.0f, 0.6f, 1.0f, 0.01f);
  add_wall_x(xyz, 3.0f, -1.0f, 0.0f, 0.8f, 1.2f, 0.01f);  // the largest, beside a smaller one
  add_wall_x(xyz, 3.0f, 0.2f, 0.0f, 0.5f, 1.0f, 0.01f);
  add_wall_x(xyz, 4.0f, -1.0f, 0.0f, 0.9f, 1.0f, 0.01f);
  for (bool project : {false, true}) {
    ScanParams p = fine_params();
    p.project_from_origin = project;
    LevelScanner plain, keeping;
    std::vector<std::uint64_t> kept(1u << 16), a(kept.size()), b(kept.size());
    keeping.keep_largest_level(Span<std::uint64_t>(kept));
    ASSERT_EQ(run(plain, xyz, p), Status::kOk);
    ASSERT_EQ(run(keeping, xyz, p), Status::kOk);
    ASSERT_EQ(plain.planes().size(), 4u);
    ASSERT_EQ(keeping.planes().size(), 4u);
    auto same = [&](std::uint16_t id, bool whole_level, Span<std::uint64_t> into) {
      BitImage x, y;
      std::fill(a.begin(), a.end(), 0u);
      if (whole_level) {
        ASSERT_EQ(plain.render_level(id, Span<std::uint64_t>(a), x), Status::kOk);
        ASSERT_EQ(keeping.render_level(id, into, y), Status::kOk);
      } else {
        ASSERT_EQ(plain.render_plane(id, Span<std::uint64_t>(a), x), Status::kOk);
        ASSERT_EQ(keeping.render_plane(id, into, y), Status::kOk);
      }
      ASSERT_EQ(x.width(), y.width());
      ASSERT_EQ(x.height(), y.height());
      const std::size_t n = BitImage::words_for(x.width(), x.height());
      EXPECT_TRUE(std::equal(a.begin(), a.begin() + static_cast<std::ptrdiff_t>(n), into.data()))
          << "project " << project << " plane " << id << " level " << whole_level;
    };
    for (std::uint16_t id = 0; id < 4; ++id) {
      for (bool whole_level : {true, false}) same(id, whole_level, Span<std::uint64_t>(b));
    }
    same(1, false, Span<std::uint64_t>(kept));  // from the kept image, using it up
    same(2, true, Span<std::uint64_t>(kept));   // built again
    same(1, false, Span<std::uint64_t>(b));
  }
}

}  // namespace
}  // namespace levelscan
