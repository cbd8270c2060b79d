// The ray caster: determinism, points on surfaces, dropouts, noise, misalignment, spacing, and the
// points' coverage against the geometric truth.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "levelscan/sim/scene.hpp"

namespace levelscan::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Scan {
  std::vector<float> xyz;
  std::vector<SurfaceKind> labels;
  SceneTruth truth;
};

Scan run(const SceneSpec& scene, const ScannerSpec& scanner, std::uint64_t seed) {
  Scan s;
  EXPECT_EQ(generate(scene, scanner, seed, s.xyz, s.truth, &s.labels), Status::kOk);
  EXPECT_EQ(s.xyz.size(), 3 * s.truth.points);
  EXPECT_EQ(s.labels.size(), s.truth.points);
  return s;
}

Eigen::Vector3d point(const Scan& s, std::size_t i) {
  return Eigen::Vector3d(s.xyz[3 * i], s.xyz[3 * i + 1], s.xyz[3 * i + 2]);
}

double distance_to_surface(const Surface& f, const Eigen::Vector3d& p) {
  const int a = f.axis;
  const int u = (a + 1) % 3;
  const int v = (a + 2) % 3;
  const double du = std::max({f.lo_m[0] - p[u], 0.0, p[u] - f.hi_m[0]});
  const double dv = std::max({f.lo_m[1] - p[v], 0.0, p[v] - f.hi_m[1]});
  const double da = p[a] - f.offset_m;
  return std::sqrt(du * du + dv * dv + da * da);
}

RandomScene noise_free(std::uint64_t seed, DoorKind kind) {
  RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = kind;
  opt.noise_m = 0.0;
  opt.dropout_probability = 0.0;
  opt.max_yaw_deg = 8.0;
  opt.max_pitch_deg = 4.0;
  opt.max_roll_deg = 2.0;
  opt.spacing_min_m = 0.015;
  opt.spacing_max_m = 0.025;
  opt.fov_margin_deg = 15.0;  // see floor, ceiling, side walls too
  opt.occluders_min = 1;
  return draw_scene(seed, opt);
}

TEST(Generate, SameSeedSameCloudOtherSeedOtherCloud) {
  RandomSceneOptions opt;
  opt.noise_m = 0.005;
  opt.dropout_probability = 0.05;
  const RandomScene r = draw_scene(9, opt);
  const Scan a = run(r.scene, r.scanner, 1234);
  const Scan b = run(r.scene, r.scanner, 1234);
  ASSERT_EQ(a.xyz.size(), b.xyz.size());
  ASSERT_GT(a.xyz.size(), 0u);
  EXPECT_EQ(std::memcmp(a.xyz.data(), b.xyz.data(), a.xyz.size() * sizeof(float)), 0);
  EXPECT_EQ(a.labels, b.labels);
  const Scan c = run(r.scene, r.scanner, 1235);
  EXPECT_NE(a.truth.dropouts, c.truth.dropouts);
  EXPECT_TRUE(a.xyz.size() != c.xyz.size() ||
              std::memcmp(a.xyz.data(), c.xyz.data(), a.xyz.size() * sizeof(float)) != 0);
  // Pinned values: splitmix64 and Box-Muller are our own code, so these hold on every platform
  // (the float coordinates may differ in the last bit with another C library's log/cos).
  EXPECT_EQ(a.truth.rays, 64578u);
  EXPECT_EQ(a.truth.dropouts, 3191u);
  EXPECT_EQ(a.truth.points, 60658u);
  EXPECT_EQ(a.truth.misses, 729u);  // a flush leaf with nothing behind its frame gap
  EXPECT_NEAR(a.xyz[0], 2.51513577, 1e-6);
  EXPECT_NEAR(a.xyz[1], -1.252828, 1e-6);
  EXPECT_NEAR(a.xyz[2], -1.27871907, 1e-6);
}

TEST(Generate, NoiseFreePointsLieOnTheSurfaces) {
  const DoorKind kinds[4] = {DoorKind::kNone, DoorKind::kLeafRecessed, DoorKind::kLeafFlush,
                             DoorKind::kOpening};
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    const RandomScene r = noise_free(seed, kinds[seed % 4]);
    const Scan s = run(r.scene, r.scanner, seed);
    std::vector<Surface> surfaces;
    ASSERT_EQ(build_surfaces(r.scene, surfaces), Status::kOk);
    const Eigen::Matrix3d rot = room_from_sensor(r.scanner);
    double worst = 0.0;
    double worst_own = 0.0;
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      const Eigen::Vector3d p = r.scanner.position_m + rot * point(s, i);
      double nearest = std::numeric_limits<double>::infinity();
      double nearest_own = nearest;
      for (const Surface& f : surfaces) {
        const double d = distance_to_surface(f, p);
        nearest = std::min(nearest, d);
        if (f.kind == s.labels[i]) nearest_own = std::min(nearest_own, d);
      }
      worst = std::max(worst, nearest);
      worst_own = std::max(worst_own, nearest_own);
    }
    EXPECT_LT(worst, 1e-4) << "seed " << seed;
    EXPECT_LT(worst_own, 1e-4) << "seed " << seed << ": a label names another surface";
    EXPECT_EQ(s.truth.points + s.truth.dropouts + s.truth.misses, s.truth.rays);
  }
}

TEST(Generate, EverySurfaceKindShowsUp) {
  // A recessed door seen from the side shows its jamb; an opening shows the back room.
  RandomScene r = noise_free(3, DoorKind::kLeafRecessed);
  r.scene.door.leaf_offset_m = 0.2;
  r.scanner.position_m.y() = r.scene.door.center_y_m > 0 ? -0.3 : 0.3;
  Scan s = run(r.scene, r.scanner, 1);
  auto has = [&](SurfaceKind k) { return std::count(s.labels.begin(), s.labels.end(), k) > 0; };
  for (SurfaceKind k : {SurfaceKind::kFrontWall, SurfaceKind::kDoorLeaf, SurfaceKind::kReveal,
                        SurfaceKind::kFloor, SurfaceKind::kCeiling, SurfaceKind::kSideWall,
                        SurfaceKind::kOccluder}) {
    EXPECT_TRUE(has(k)) << to_string(k);
  }
  r = noise_free(4, DoorKind::kOpening);
  s = run(r.scene, r.scanner, 1);
  EXPECT_TRUE(has(SurfaceKind::kBackRoom));
  EXPECT_FALSE(has(SurfaceKind::kDoorLeaf));
}

TEST(Generate, FlushGapLetsRaysThroughOrNowhere) {
  RandomScene r = noise_free(5, DoorKind::kLeafFlush);
  r.scene.occluders.clear();
  r.scene.back_room_depth_m = 1.0;
  Scan s = run(r.scene, r.scanner, 1);
  const Eigen::Matrix3d rot = room_from_sensor(r.scanner);
  std::size_t behind = 0;
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    if (s.labels[i] != SurfaceKind::kBackRoom) continue;
    const Eigen::Vector3d p = r.scanner.position_m + rot * point(s, i);
    EXPECT_GT(p.x(), r.scene.wall_x_m);
    ++behind;
  }
  EXPECT_GT(behind, 0u);
  EXPECT_EQ(s.truth.misses, 0u);
  r.scene.back_room_depth_m = 0.0;
  s = run(r.scene, r.scanner, 1);
  EXPECT_EQ(std::count(s.labels.begin(), s.labels.end(), SurfaceKind::kBackRoom), 0);
  EXPECT_GT(s.truth.misses, 0u) << "rays through the gap find nothing";
}

TEST(Generate, DropoutRateHonoured) {
  SceneSpec scene;
  ScannerSpec scanner;
  scanner.spacing_m = 0.02;
  for (double p : {0.0, 0.01, 0.3, 0.75, 1.0}) {
    scanner.dropout_probability = p;
    SceneTruth t;
    std::vector<float> xyz;
    ASSERT_EQ(generate(scene, scanner, 77, xyz, t), Status::kOk);
    const double n = static_cast<double>(t.rays);
    const double sigma = std::sqrt(n * p * (1.0 - p));
    EXPECT_NEAR(static_cast<double>(t.dropouts), n * p, 5.0 * sigma + 0.5) << p;
    EXPECT_EQ(t.points + t.dropouts + t.misses, t.rays);
    if (p == 1.0) {
      EXPECT_TRUE(xyz.empty());
    }
  }
}

TEST(Generate, RangeNoiseIsGaussianAlongTheRay) {
  SceneSpec scene;
  ScannerSpec scanner;
  scanner.spacing_m = 0.01;
  scanner.dropout_probability = 0.1;
  const Scan clean = run(scene, scanner, 5);
  scanner.range_noise_m = 0.005;
  const Scan noisy = run(scene, scanner, 5);
  ASSERT_EQ(clean.truth.points, noisy.truth.points) << "noise must not change which rays hit";
  double sum = 0.0;
  double sum2 = 0.0;
  std::size_t beyond3 = 0;
  for (std::size_t i = 0; i < clean.truth.points; ++i) {
    const Eigen::Vector3d a = point(clean, i);
    const Eigen::Vector3d b = point(noisy, i);
    EXPECT_LT((b.normalized() - a.normalized()).norm(), 1e-5) << "noise moves along the ray";
    const double e = b.norm() - a.norm();
    sum += e;
    sum2 += e * e;
    beyond3 += std::fabs(e) > 0.015 ? 1u : 0u;
  }
  const double n = static_cast<double>(clean.truth.points);
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 5.0 * 0.005 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.005, 0.005 * 0.02);
  EXPECT_NEAR(static_cast<double>(beyond3) / n, 0.0027, 0.001);  // 3-sigma tails of a normal
}

TEST(Generate, MisalignmentRotatesTheWall) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  for (const auto& ypr : {Eigen::Vector3d(7.0, -4.0, 0.0), Eigen::Vector3d(-3.0, 2.5, 0.0),
                          Eigen::Vector3d(2.0, 1.0, 6.0)}) {
    ScannerSpec scanner;
    scanner.yaw_deg = ypr.x();
    scanner.pitch_deg = ypr.y();
    scanner.roll_deg = ypr.z();
    scanner.spacing_m = 0.03;
    scanner = fit_fov_to_wall(scene, scanner, -3.0);
    const Scan s = run(scene, scanner, 1);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    std::size_t n = 0;
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      if (s.labels[i] != SurfaceKind::kFrontWall) continue;
      mean += point(s, i);
      ++n;
    }
    ASSERT_GT(n, 1000u);
    mean /= static_cast<double>(n);
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      if (s.labels[i] != SurfaceKind::kFrontWall) continue;
      const Eigen::Vector3d d = point(s, i) - mean;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
    Eigen::Vector3d normal = eig.eigenvectors().col(0);
    if (normal.x() < 0) normal = -normal;
    const double y = ypr.x() * kPi / 180.0;
    const double p = ypr.y() * kPi / 180.0;
    if (ypr.z() == 0.0) {
      const Eigen::Vector3d want(std::cos(p) * std::cos(y), -std::sin(y),
                                 -std::sin(p) * std::cos(y));
      EXPECT_LT((normal - want).norm(), 1e-5) << ypr.transpose();
    }
    EXPECT_LT((normal - s.truth.wall_normal_sensor).norm(), 1e-5) << ypr.transpose();
    EXPECT_NEAR(normal.dot(mean), s.truth.wall_distance_m, 1e-5);
    EXPECT_GT(std::fabs(normal.y()) + std::fabs(normal.z()), 0.02) << "the cloud is not square";
  }
}

TEST(Generate, SpacingHonoured) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  for (double spacing : {0.005, 0.01, 0.025}) {
    ScannerSpec scanner;
    scanner.spacing_m = spacing;
    scanner.pan_min_deg = -10.0;
    scanner.pan_max_deg = 10.0;
    scanner.tilt_min_deg = -10.0;
    scanner.tilt_max_deg = 10.0;
    const Scan s = run(scene, scanner, 1);
    // The point straight ahead and its nearest neighbour.
    std::size_t centre = 0;
    double best = 1e9;
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      const Eigen::Vector3d p = point(s, i);
      const double off = std::hypot(p.y(), p.z());
      if (off < best) {
        best = off;
        centre = i;
      }
    }
    double nearest = 1e9;
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      if (i != centre) nearest = std::min(nearest, (point(s, i) - point(s, centre)).norm());
    }
    EXPECT_NEAR(nearest, spacing, 0.01 * spacing) << spacing;
    const double step = std::atan(spacing / 3.0) * 180.0 / kPi;
    EXPECT_NEAR(s.truth.pan_step_deg, step, 0.01 * step);
    EXPECT_EQ(s.truth.rays, s.truth.columns * s.truth.rows);
  }
}

/// Pan -12..17 deg, tilt -9..11 deg, steps of 0.7 deg, facing a blank wall.
ScannerSpec limited_scanner() {
  ScannerSpec scanner;
  scanner.pan_min_deg = -12.0;
  scanner.pan_max_deg = 17.0;
  scanner.tilt_min_deg = -9.0;
  scanner.tilt_max_deg = 11.0;
  scanner.step_deg = 0.7;
  return scanner;
}

TEST(Generate, GridSpansTheLimitsExactly) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  const ScannerSpec scanner = limited_scanner();
  const Scan s = run(scene, scanner, 1);
  double pan_lo = 1e9;
  double pan_hi = -1e9;
  double tilt_lo = 1e9;
  double tilt_hi = -1e9;
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    const Eigen::Vector3d p = point(s, i);
    pan_lo = std::min(pan_lo, std::atan2(p.y(), p.x()));
    pan_hi = std::max(pan_hi, std::atan2(p.y(), p.x()));
    const double t = std::atan2(p.z(), std::hypot(p.x(), p.y()));
    tilt_lo = std::min(tilt_lo, t);
    tilt_hi = std::max(tilt_hi, t);
  }
  const double r = kPi / 180.0;
  EXPECT_NEAR(pan_lo, -12.0 * r, 1e-6);
  EXPECT_NEAR(pan_hi, 17.0 * r, 1e-6);
  EXPECT_NEAR(tilt_lo, -9.0 * r, 1e-6);
  EXPECT_NEAR(tilt_hi, 11.0 * r, 1e-6);
  EXPECT_EQ(s.truth.columns, 42u);  // round(29 / 0.7) + 1
  EXPECT_EQ(s.truth.rows, 30u);     // round(20 / 0.7) + 1
}

TEST(Generate, RowsAndColumnsTakeTheirOwnSteps) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  ScannerSpec scanner = limited_scanner();
  scanner.tilt_per_pan_step = 2.5;
  const Scan s = run(scene, scanner, 1);
  EXPECT_EQ(s.truth.columns, 42u);  // round(29 / 0.7) + 1
  EXPECT_EQ(s.truth.rows, 12u);     // round(20 / 1.75) + 1
  EXPECT_NEAR(s.truth.tilt_step_deg, 20.0 / 11.0, 1e-9);
  // Every point's tilt is one of the rows'.
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    const Eigen::Vector3d p = point(s, i);
    const double t = std::atan2(p.z(), std::hypot(p.x(), p.y())) * 180.0 / kPi;
    const double row = (t + 9.0) / s.truth.tilt_step_deg;
    ASSERT_NEAR(row, std::round(row), 1e-5) << i;
  }
}

TEST(Generate, AngleJitterMovesEachRayWithinItsCell) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  ScannerSpec scanner = limited_scanner();
  const Scan exact = run(scene, scanner, 1);
  scanner.angle_jitter = 0.25;
  const Scan a = run(scene, scanner, 1);
  const Scan b = run(scene, scanner, 1);
  EXPECT_EQ(a.xyz, b.xyz);  // keyed draws: the same seed, the same scan
  ASSERT_EQ(a.truth.points, exact.truth.points);
  EXPECT_EQ(a.truth.wall_visible_area_m2, exact.truth.wall_visible_area_m2);  // the truth is the geometry's
  double pan_moved = 0.0, tilt_moved = 0.0;
  for (std::size_t i = 0; i < a.truth.points; ++i) {
    const Eigen::Vector3d p = point(a, i), q = point(exact, i);
    const double dpan = (std::atan2(p.y(), p.x()) - std::atan2(q.y(), q.x())) * 180.0 / kPi;
    const double dtilt = (std::atan2(p.z(), std::hypot(p.x(), p.y())) - std::atan2(q.z(), std::hypot(q.x(), q.y()))) * 180.0 / kPi;
    ASSERT_LE(std::fabs(dpan), 0.25 * a.truth.pan_step_deg + 1e-6) << i;
    ASSERT_LE(std::fabs(dtilt), 0.25 * a.truth.tilt_step_deg + 1e-6) << i;
    pan_moved = std::max(pan_moved, std::fabs(dpan));
    tilt_moved = std::max(tilt_moved, std::fabs(dtilt));
  }
  EXPECT_GT(pan_moved, 0.2 * a.truth.pan_step_deg);  // the draws span the range
  EXPECT_GT(tilt_moved, 0.2 * a.truth.tilt_step_deg);
  std::vector<float> xyz;
  SceneTruth truth;
  for (const double bad : {-0.1, 0.51, std::nan("")}) {
    scanner.angle_jitter = bad;
    EXPECT_EQ(generate(scene, scanner, 1, xyz, truth), Status::kInvalidArgument) << bad;
  }
}

TEST(Generate, RandomDirectionsSpreadTheGridsRaysEvenlyOverItsView) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  ScannerSpec scanner = limited_scanner();
  const Scan grid = run(scene, scanner, 1);
  scanner.random_directions = true;
  scanner.angle_jitter = 0.25;  // (moot)
  const Scan a = run(scene, scanner, 1);
  const Scan b = run(scene, scanner, 1);
  EXPECT_EQ(a.xyz, b.xyz);  // keyed draws: the same seed, the same scan
  ASSERT_EQ(a.truth.points, grid.truth.points);  // as many rays, every one on the wall
  EXPECT_EQ(a.truth.wall_visible_area_m2, grid.truth.wall_visible_area_m2);
  // Within the field of view (the outermost rays' angles, as the truth clips), pan and sin(tilt)
  // even: 4 x 4 bins each hold their share within 5 sigma; and off the grid (most rays far
  // from a column).
  const double step = a.truth.pan_step_deg;
  const double pan_lo = -12.0, pan_hi = 17.0;
  const double s_lo = std::sin(-9.0 * kPi / 180.0), s_hi = std::sin(11.0 * kPi / 180.0);
  int bins[4][4] = {};
  std::size_t off_column = 0;
  for (std::size_t i = 0; i < a.truth.points; ++i) {
    const Eigen::Vector3d p = point(a, i).normalized();
    const double pan = std::atan2(p.y(), p.x()) * 180.0 / kPi;
    ASSERT_GE(pan, pan_lo - 1e-6) << i;
    ASSERT_LE(pan, pan_hi + 1e-6) << i;
    ASSERT_GE(p.z(), s_lo - 1e-6) << i;
    ASSERT_LE(p.z(), s_hi + 1e-6) << i;
    const double col = (pan + 12.0) / step;
    off_column += std::fabs(col - std::round(col)) > 0.25 ? 1u : 0u;
    const int bu = std::min(3, static_cast<int>(4.0 * (pan - pan_lo) / (pan_hi - pan_lo)));
    const int bv = std::min(3, static_cast<int>(4.0 * (p.z() - s_lo) / (s_hi - s_lo)));
    ++bins[bu][bv];
  }
  const double share = static_cast<double>(a.truth.points) / 16.0;
  for (const auto& row : bins) {
    for (const int n : row) EXPECT_NEAR(n, share, 5.0 * std::sqrt(share));
  }
  EXPECT_GT(off_column, a.truth.points / 3);  // about half (a grid's: none)
}

TEST(Generate, MaxRangeDropsFarHits) {
  SceneSpec scene;
  ScannerSpec scanner;
  scanner.spacing_m = 0.03;
  scanner.max_range_m = 2.5;  // the wall is 3 m away
  const Scan s = run(scene, scanner, 1);
  EXPECT_EQ(std::count(s.labels.begin(), s.labels.end(), SurfaceKind::kFrontWall), 0);
  EXPECT_GT(s.truth.misses, 0u);
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    EXPECT_LE(point(s, i).norm(), 2.5 + 1e-6);
  }
}

// Each noise-free wall point stands for the patch its ray cell covers on the wall plane:
// r^2 cos(tilt) dpan dtilt / cos(incidence), halved for rays on a pan or tilt limit (the truth's
// field of view ends at them). Their sum is the area the rays see, which must match the geometric
// truth up to the cells along the outline.
double footprint_area(const Scan& s, const ScannerSpec& scanner, SurfaceKind kind) {
  const Eigen::Matrix3d rot = room_from_sensor(scanner);
  const double dp = s.truth.pan_step_deg * kPi / 180.0;
  const double dt = s.truth.tilt_step_deg * kPi / 180.0;
  double area = 0.0;
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    if (s.labels[i] != kind) continue;
    const Eigen::Vector3d p = point(s, i);
    const double r = p.norm();
    const double cos_tilt = std::hypot(p.x(), p.y()) / r;
    const double cos_inc = std::fabs((rot * p).x()) / r;
    const double pan = std::atan2(p.y(), p.x());
    const double tilt = std::atan2(p.z(), std::hypot(p.x(), p.y()));
    const double r2d = 180.0 / kPi;
    const bool pan_edge = std::fabs(pan * r2d - scanner.pan_min_deg) < 0.25 * s.truth.pan_step_deg ||
                          std::fabs(pan * r2d - scanner.pan_max_deg) < 0.25 * s.truth.pan_step_deg;
    const bool tilt_edge =
        std::fabs(tilt * r2d - scanner.tilt_min_deg) < 0.25 * s.truth.tilt_step_deg ||
        std::fabs(tilt * r2d - scanner.tilt_max_deg) < 0.25 * s.truth.tilt_step_deg;
    area += r * r * cos_tilt * dp * dt / cos_inc * (pan_edge ? 0.5 : 1.0) * (tilt_edge ? 0.5 : 1.0);
  }
  return area;
}

/// The points of scene `r` (drawn without noise or dropouts) against its truth: area(s, scanner,
/// surface), the footprints of one surface's points, within wall_tol of the visible wall and,
/// but for an opening, leaf_tol of the visible leaf (shares of them). Returns the scan.
template <class Area>
Scan expect_footprints_cover_truth(const RandomScene& r, DoorKind kind, Area&& area, double wall_tol,
                                   double leaf_tol) {
  Scan s = run(r.scene, r.scanner, 1);
  EXPECT_NEAR(area(s, r.scanner, SurfaceKind::kFrontWall), s.truth.wall_visible_area_m2,
              wall_tol * s.truth.wall_visible_area_m2)
      << to_string(kind);
  if (kind != DoorKind::kOpening) {
    EXPECT_NEAR(area(s, r.scanner, SurfaceKind::kDoorLeaf), s.truth.door_visible_area_m2,
                leaf_tol * s.truth.door_visible_area_m2)
        << to_string(kind);
  }
  return s;
}

TEST(Generate, PointsCoverTheTruthArea) {
  for (DoorKind kind : {DoorKind::kLeafFlush, DoorKind::kOpening, DoorKind::kLeafRecessed}) {
    RandomSceneOptions opt;
    opt.random_door = false;
    opt.door = kind;
    opt.noise_m = 0.0;
    opt.dropout_probability = 0.0;
    opt.spacing_m = 0.004;
    opt.occluders_min = 2;
    opt.occluders_may_shadow_door = true;
    opt.max_yaw_deg = 6.0;
    opt.fov_margin_deg = -4.0;  // the view cuts the wall
    const RandomScene r = draw_scene(31 + static_cast<std::uint64_t>(kind), opt);
    const Scan s = expect_footprints_cover_truth(r, kind, footprint_area, 0.003, 0.006);
    EXPECT_LT(s.truth.wall_visible_area_m2, s.truth.wall_full_area_m2 - 0.05);
  }
}

}  // namespace
}  // namespace levelscan::sim

namespace levelscan::sim {
namespace {

// A depth camera square to a blank wall 3 m ahead: image +-30 x +-20 degrees, 1 cm at the centre.
ScannerSpec square_camera() {
  ScannerSpec scanner;
  scanner.projection = Projection::kPinhole;
  scanner.pan_min_deg = -30.0;
  scanner.pan_max_deg = 30.0;
  scanner.tilt_min_deg = -20.0;
  scanner.tilt_max_deg = 20.0;
  scanner.spacing_m = 0.01;
  return scanner;
}

TEST(Generate, DefaultsArePanTilt) {
  EXPECT_EQ(ScannerSpec{}.projection, Projection::kPanTilt);
  EXPECT_EQ(RandomSceneOptions{}.projection, Projection::kPanTilt);
  EXPECT_STREQ(to_string(Projection::kPanTilt), "pan-tilt");
  EXPECT_STREQ(to_string(Projection::kPinhole), "pinhole");
  EXPECT_EQ(*parse_projection("pinhole"), Projection::kPinhole);
  EXPECT_EQ(*parse_projection("pan-tilt"), Projection::kPanTilt);
  EXPECT_FALSE(parse_projection("fisheye").ok());
}

TEST(Generate, PinholeRaysAreUniformInTan) {
  SceneSpec scene;
  scene.door.kind = DoorKind::kNone;
  const ScannerSpec scanner = square_camera();
  const Scan s = run(scene, scanner, 1);
  ASSERT_EQ(s.truth.points, s.truth.rays) << "the whole image lands on the wall";
  const double u0 = std::tan(-30.0 * kPi / 180.0);
  const double du = (std::tan(30.0 * kPi / 180.0) - u0) / static_cast<double>(s.truth.columns - 1);
  EXPECT_NEAR(s.truth.pan_step_deg, std::atan(du) * 180.0 / kPi, 1e-12);
  EXPECT_NEAR(3.0 * du, 0.01, 0.01 * 0.01) << "the spacing at the centre is spacing_m";
  // On the wall (x = 3 m) the columns sit 3 du apart all across the image, to float noise
  // (coordinates near 3 m carry ~2.4e-7 m of rounding), while a pan/tilt grid's spacing grows
  // by 1 / cos^2(30 deg) = 4/3 towards these edges.
  double gap_min = 1e9;
  double gap_max = 0.0;
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    const Eigen::Vector3d p = point(s, i);
    ASSERT_NEAR(p.x(), 3.0, 1e-6);
    const double col = (p.y() / p.x() - u0) / du;
    ASSERT_NEAR(col, std::round(col), 1e-4) << i;
    if (i + 1 < s.truth.points && (i + 1) % s.truth.columns != 0) {  // same row, next column
      const double gap = point(s, i + 1).y() - p.y();
      gap_min = std::min(gap_min, gap);
      gap_max = std::max(gap_max, gap);
    }
  }
  EXPECT_NEAR(gap_min, 3.0 * du, 1e-6);
  EXPECT_NEAR(gap_max, 3.0 * du, 1e-6);
  // The angular step shrinks by cos^2 towards the image's edge.
  const Eigen::Vector3d a = point(s, 0), b = point(s, 1);
  const double edge_step = std::atan2(b.y(), b.x()) - std::atan2(a.y(), a.x());
  const double cos30 = std::cos(30.0 * kPi / 180.0);
  EXPECT_NEAR(edge_step / std::atan(du), cos30 * cos30, 0.01);
}

TEST(Generate, PinholePointsStayInsideTheImagePyramid) {
  for (std::uint64_t seed = 40; seed < 46; ++seed) {
    RandomSceneOptions opt;
    opt.projection = Projection::kPinhole;
    opt.pinhole_full_image = seed % 2 == 0;
    opt.max_yaw_deg = 8.0;
    opt.max_pitch_deg = 4.0;
    opt.max_roll_deg = 3.0;
    opt.spacing_min_m = 0.015;
    opt.max_tilt_per_pan_step = 2.0;
    RandomScene r = draw_scene(seed, opt);
    ASSERT_EQ(r.scanner.projection, Projection::kPinhole);
    const ScannerSpec& sn = r.scanner;
    const double t = kPi / 180.0;
    const double u_lo = std::tan(sn.pan_min_deg * t), u_hi = std::tan(sn.pan_max_deg * t);
    const double v_lo = std::tan(sn.tilt_min_deg * t), v_hi = std::tan(sn.tilt_max_deg * t);
    EXPECT_GE(sn.pan_min_deg, -45.0);
    EXPECT_LE(sn.pan_max_deg, 45.0);
    EXPECT_GE(sn.tilt_min_deg, -35.0);
    EXPECT_LE(sn.tilt_max_deg, 35.0);
    const Scan s = run(r.scene, sn, seed);
    const double du = (u_hi - u_lo) / static_cast<double>(s.truth.columns - 1);
    const double dv = (v_hi - v_lo) / static_cast<double>(s.truth.rows - 1);
    EXPECT_NEAR(dv / du, sn.tilt_per_pan_step, 0.02 * sn.tilt_per_pan_step);
    double lo[2] = {1e9, 1e9}, hi[2] = {-1e9, -1e9};
    for (std::size_t i = 0; i < s.truth.points; ++i) {
      const Eigen::Vector3d p = point(s, i);
      ASSERT_GT(p.x(), 0.0);
      const double uv[2] = {p.y() / p.x(), p.z() / p.x()};
      for (int k = 0; k < 2; ++k) {
        lo[k] = std::min(lo[k], uv[k]);
        hi[k] = std::max(hi[k], uv[k]);
      }
      ASSERT_NEAR((uv[0] - u_lo) / du, std::round((uv[0] - u_lo) / du), 1e-3) << seed << " " << i;
      ASSERT_NEAR((uv[1] - v_lo) / dv, std::round((uv[1] - v_lo) / dv), 1e-3) << seed << " " << i;
    }
    // Inside the pyramid, and its edges reached (points hit the room's every side).
    EXPECT_NEAR(lo[0], u_lo, 1e-6) << seed;
    EXPECT_NEAR(hi[0], u_hi, 1e-6) << seed;
    EXPECT_NEAR(lo[1], v_lo, 1e-6) << seed;
    EXPECT_NEAR(hi[1], v_hi, 1e-6) << seed;
    // Jitter moves u and v by at most that share of the pixel.
    r.scanner.angle_jitter = 0.3;
    const Scan j = run(r.scene, r.scanner, seed);
    for (std::size_t i = 0; i < j.truth.points; ++i) {
      const Eigen::Vector3d p = point(j, i);
      const double cu = (p.y() / p.x() - u_lo) / du, cv = (p.z() / p.x() - v_lo) / dv;
      ASSERT_LE(std::fabs(cu - std::round(cu)), 0.3 + 1e-3) << seed << " " << i;
      ASSERT_LE(std::fabs(cv - std::round(cv)), 0.3 + 1e-3) << seed << " " << i;
    }
  }
}

TEST(Generate, PinholeDrawsTheSameRoom) {
  // The projection is not drawn: a seed's room, pose and error model stay put.
  RandomSceneOptions pin;
  pin.projection = Projection::kPinhole;
  for (std::uint64_t seed = 1; seed < 20; ++seed) {
    const RandomScene a = draw_scene(seed);
    const RandomScene b = draw_scene(seed, pin);
    EXPECT_EQ(a.scene.wall_x_m, b.scene.wall_x_m);
    EXPECT_EQ(a.scene.door.center_y_m, b.scene.door.center_y_m);
    EXPECT_EQ(a.scene.occluders.size(), b.scene.occluders.size());
    EXPECT_EQ(a.scanner.position_m, b.scanner.position_m);
    EXPECT_EQ(a.scanner.yaw_deg, b.scanner.yaw_deg);
    EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
    EXPECT_EQ(a.scanner.range_noise_m, b.scanner.range_noise_m);
  }
  SceneSpec scene;
  ScannerSpec bad = square_camera();
  bad.pan_max_deg = 86.0;  // beyond the image plane's reach
  EXPECT_EQ(validate(scene, bad), Status::kInvalidArgument);
  bad.pan_max_deg = 30.0;
  bad.projection = static_cast<Projection>(7);
  EXPECT_EQ(validate(scene, bad), Status::kInvalidArgument);
}

TEST(Generate, ADoorCanStandNextToACorner) {
  // door_side_m leaves that much wall beside the door's hole, on the side its drawn centre is
  // nearer; everything else of the seed stays as drawn.
  for (std::uint64_t seed = 1; seed < 40; ++seed) {
    RandomSceneOptions opt;
    opt.door_side_m = 0.07;
    const RandomScene a = draw_scene(seed), b = draw_scene(seed, opt);
    const DoorSpec& d = b.scene.door;
    const double gap = d.kind == DoorKind::kLeafFlush ? d.frame_gap_m : 0.0;
    const double hole_half = 0.5 * d.width_m + gap;
    EXPECT_NEAR(0.5 * b.scene.wall_width_m - std::fabs(d.center_y_m) - hole_half, 0.07, 1e-12) << seed;
    EXPECT_EQ(d.center_y_m < 0, a.scene.door.center_y_m < 0) << seed;
    EXPECT_EQ(a.scene.wall_x_m, b.scene.wall_x_m);
    EXPECT_EQ(a.scene.door.width_m, d.width_m);
    EXPECT_EQ(a.scanner.yaw_deg, b.scanner.yaw_deg);
    EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
    std::vector<float> xyz;
    SceneTruth truth;
    ASSERT_EQ(generate(b.scene, b.scanner, seed, xyz, truth), Status::kOk) << seed;
  }
}

TEST(Generate, RecessedLeavesCanStandDeeper) {
  // leaf_recess_m maps the 5-20 cm draw onto its range; everything else stays as drawn.
  RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = DoorKind::kLeafRecessed;
  RandomSceneOptions deep = opt;
  deep.leaf_recess_m = std::make_pair(0.2, 0.38);
  for (std::uint64_t seed = 1; seed < 40; ++seed) {
    const RandomScene a = draw_scene(seed, opt), b = draw_scene(seed, deep);
    const double t = (a.scene.door.leaf_offset_m - 0.05) / 0.15;
    EXPECT_GE(t, 0.0) << seed;
    EXPECT_LE(t, 1.0) << seed;
    EXPECT_NEAR(b.scene.door.leaf_offset_m, 0.2 + 0.18 * t, 1e-12) << seed;
    EXPECT_EQ(a.scene.door.width_m, b.scene.door.width_m);
    EXPECT_EQ(a.scene.back_room_depth_m, b.scene.back_room_depth_m);
    EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
  }
}

TEST(Generate, ADoorwayCanHaveNothingBehindIt) {
  // back_room_depth_m = 0: no back room, so rays through the doorway meet nothing; everything
  // else of the seed stays as drawn.
  RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = DoorKind::kOpening;
  RandomSceneOptions empty = opt;
  empty.back_room_depth_m = 0.0;
  for (std::uint64_t seed = 1; seed < 20; ++seed) {
    const RandomScene a = draw_scene(seed, opt), b = draw_scene(seed, empty);
    EXPECT_GT(a.scene.back_room_depth_m, 1.0) << seed;
    EXPECT_EQ(b.scene.back_room_depth_m, 0.0) << seed;
    EXPECT_EQ(a.scene.wall_x_m, b.scene.wall_x_m);
    EXPECT_EQ(a.scene.door.width_m, b.scene.door.width_m);
    EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
    std::vector<float> xyz;
    SceneTruth ta, tb;
    std::vector<SurfaceKind> labels;
    ASSERT_EQ(generate(a.scene, a.scanner, seed, xyz, ta, &labels), Status::kOk) << seed;
    EXPECT_GT(std::count(labels.begin(), labels.end(), SurfaceKind::kBackRoom), 0) << seed;
    ASSERT_EQ(generate(b.scene, b.scanner, seed, xyz, tb, &labels), Status::kOk) << seed;
    EXPECT_EQ(std::count(labels.begin(), labels.end(), SurfaceKind::kBackRoom), 0) << seed;
    EXPECT_GT(tb.misses, ta.misses) << seed;
    EXPECT_EQ(ta.door_visible_area_m2, tb.door_visible_area_m2) << seed;
    EXPECT_EQ(ta.wall_visible_area_m2, tb.wall_visible_area_m2) << seed;
  }
}

// The pinhole's footprint: a pixel du x dv at (u, v) spans the solid angle
// du dv / (1 + u^2 + v^2)^(3/2), which covers r^2 of it / cos(incidence) on the wall plane;
// halved on the image's edges, where the truth's field of view ends.
double pinhole_footprint_area(const Scan& s, const ScannerSpec& scanner, SurfaceKind kind) {
  const Eigen::Matrix3d rot = room_from_sensor(scanner);
  const double t = kPi / 180.0;
  const double u_lo = std::tan(scanner.pan_min_deg * t), u_hi = std::tan(scanner.pan_max_deg * t);
  const double v_lo = std::tan(scanner.tilt_min_deg * t), v_hi = std::tan(scanner.tilt_max_deg * t);
  const double du = (u_hi - u_lo) / static_cast<double>(s.truth.columns - 1);
  const double dv = (v_hi - v_lo) / static_cast<double>(s.truth.rows - 1);
  double area = 0.0;
  for (std::size_t i = 0; i < s.truth.points; ++i) {
    if (s.labels[i] != kind) continue;
    const Eigen::Vector3d p = point(s, i);
    const double r = p.norm();
    const double u = p.y() / p.x(), v = p.z() / p.x();
    const double omega = du * dv / std::pow(1.0 + u * u + v * v, 1.5);
    const double cos_inc = std::fabs((rot * p).x()) / r;
    const bool u_edge = std::fabs(u - u_lo) < 0.25 * du || std::fabs(u - u_hi) < 0.25 * du;
    const bool v_edge = std::fabs(v - v_lo) < 0.25 * dv || std::fabs(v - v_hi) < 0.25 * dv;
    area += r * r * omega / cos_inc * (u_edge ? 0.5 : 1.0) * (v_edge ? 0.5 : 1.0);
  }
  return area;
}

TEST(Generate, PinholePointsCoverTheTruthArea) {
  for (DoorKind kind : {DoorKind::kLeafFlush, DoorKind::kOpening, DoorKind::kLeafRecessed}) {
    RandomSceneOptions opt;
    opt.projection = Projection::kPinhole;
    opt.pinhole_max_pan_deg = 32.0;  // the image cuts the wall on every side
    opt.pinhole_max_tilt_deg = 18.0;
    opt.random_door = false;
    opt.door = kind;
    opt.noise_m = 0.0;
    opt.dropout_probability = 0.0;
    opt.spacing_m = 0.004;
    opt.occluders_min = 2;
    opt.occluders_may_shadow_door = true;
    opt.max_yaw_deg = 6.0;
    opt.max_roll_deg = 3.0;
    const RandomScene r = draw_scene(51 + static_cast<std::uint64_t>(kind), opt);
    // The footprints agree with the truth to 1e-4 here; the pan/tilt field of view with the same
    // limits (its tilt limits are cones, not planes) would be 4-8% off on these walls and 1-2% on
    // these leaves, far beyond the half cells along the outline these tolerances allow for.
    const Scan s = expect_footprints_cover_truth(r, kind, pinhole_footprint_area, 0.003, 0.004);
    if (kind != DoorKind::kOpening) {
      EXPECT_GT(s.truth.door_visible_area_m2, 1.0);
    }
    EXPECT_LT(s.truth.wall_visible_area_m2, s.truth.wall_full_area_m2 - 2.0);
  }
}

}  // namespace
}  // namespace levelscan::sim
