// Ground truth: hand-computed cases, and the fast scanline integrator against the slow ray test.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "levelscan/sim/scene.hpp"
#include "scene_fixtures.hpp"

namespace levelscan::sim {
namespace {

using testing::wide_scanner;

constexpr double kPi = 3.14159265358979323846;
double tan_deg(double d) { return std::tan(d * kPi / 180.0); }

// A 4 m x 2.5 m wall 4 m ahead of a sensor at (0, 0, 1), no door, nothing in the way.
SceneSpec plain_room() {
  SceneSpec s;
  s.wall_x_m = 4.0;
  s.wall_width_m = 4.0;
  s.room_height_m = 2.5;
  s.door.kind = DoorKind::kNone;
  return s;
}

TEST(Truth, UnobstructedWallIsWallMinusHole) {
  for (DoorKind kind : {DoorKind::kNone, DoorKind::kLeafRecessed, DoorKind::kLeafFlush,
                        DoorKind::kOpening}) {
    SceneSpec scene = plain_room();
    scene.door.kind = kind;
    scene.door.center_y_m = 0.2;
    scene.door.width_m = 0.9;
    scene.door.height_m = 2.05;
    scene.door.frame_gap_m = 0.03;
    scene.door.leaf_offset_m = kind == DoorKind::kLeafRecessed ? 0.15 : 0.01;
    ScannerSpec scanner = wide_scanner();
    for (double yaw : {0.0, 6.0, -9.0}) {
      scanner.yaw_deg = yaw;
      scanner.pitch_deg = yaw / 3.0;
      scanner.roll_deg = yaw / 5.0;
      SceneTruth t;
      ASSERT_EQ(compute_truth(scene, scanner, t), Status::kOk);
      double hole = 0.0;
      if (kind == DoorKind::kLeafFlush) {
        hole = (0.9 + 0.06) * (2.05 + 0.03);
      } else if (kind != DoorKind::kNone) {
        hole = 0.9 * 2.05;
      }
      EXPECT_NEAR(t.wall_visible_area_m2, 4.0 * 2.5 - hole, 1e-9) << to_string(kind) << yaw;
      EXPECT_NEAR(t.wall_full_area_m2, 4.0 * 2.5 - hole, 1e-12);
      // Straight ahead of the sensor (y = 0 and z = 1 lie inside the door) nothing of the
      // leaf hides behind the reveal.
      EXPECT_NEAR(t.door_visible_area_m2, kind == DoorKind::kNone ? 0.0 : 0.9 * 2.05, 1e-9)
          << to_string(kind) << yaw;
      EXPECT_EQ(t.door_kind, kind);
      EXPECT_NEAR(t.wall_distance_m, 4.0, 1e-12);
    }
  }
}

TEST(Truth, BoxShadowByHand) {
  // Sensor (0,0,1); box y in [-0.5, 0.5], z in [0, 0.6], x in [2, 2.5]. Projected onto x = 4 the
  // front face scales by 2 about the sensor, the back face by 1.6: above the floor the shadow is
  // [-1, 1] x [0, 0.2] plus a trapezoid from width 2 at z = 0.2 to width 1.6 at z = 0.36.
  SceneSpec scene = plain_room();
  scene.occluders.push_back(Box{{2.0, -0.5, 0.0}, {2.5, 0.5, 0.6}});
  const ScannerSpec scanner = wide_scanner();
  const double shadow = 2.0 * 0.2 + 0.5 * (2.0 + 1.6) * 0.16;
  SceneTruth t;
  ASSERT_EQ(compute_truth(scene, scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, 10.0 - shadow, 1e-9);
  SceneTruth ref;
  ASSERT_EQ(compute_truth_by_rays(scene, scanner, ref, 0.004), Status::kOk);
  EXPECT_NEAR(ref.wall_visible_area_m2, 10.0 - shadow, 2e-3);
}

TEST(Truth, OverlappingShadowsAreCountedOnce) {
  SceneSpec scene = plain_room();
  const Box box{{2.0, -0.5, 0.0}, {2.5, 0.5, 0.6}};
  scene.occluders = {box, box};  // the very same box twice
  SceneTruth t;
  ASSERT_EQ(compute_truth(scene, wide_scanner(), t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, 10.0 - 0.688, 1e-9);
}

TEST(Truth, PanLimitsCutVerticalStrips) {
  // On the plane x = 4 a pan limit of +-20 degrees is the line y = +-4 tan 20.
  ScannerSpec scanner = wide_scanner();
  scanner.pan_min_deg = -20.0;
  scanner.pan_max_deg = 20.0;
  SceneTruth t;
  ASSERT_EQ(compute_truth(plain_room(), scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, 8.0 * tan_deg(20.0) * 2.5, 1e-9);
  scanner.pan_min_deg = 5.0;  // asymmetric, one-sided
  EXPECT_EQ(compute_truth(plain_room(), scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, 4.0 * (tan_deg(20.0) - tan_deg(5.0)) * 2.5, 1e-9);
}

TEST(Truth, TiltLimitsCutHyperbolae) {
  // Tilt +-10 degrees bounds z - 1 = +-tan10 * sqrt(16 + y^2) on x = 4 (inside the wall):
  // area = 2 tan10 * integral of sqrt(16 + y^2) over y in [-2, 2].
  ScannerSpec scanner = wide_scanner();
  scanner.tilt_min_deg = -10.0;
  scanner.tilt_max_deg = 10.0;
  auto prim = [](double y) {
    const double r = std::sqrt(16.0 + y * y);
    return 0.5 * y * r + 8.0 * std::log(y + r);
  };
  const double want = 2.0 * tan_deg(10.0) * (prim(2.0) - prim(-2.0));
  SceneTruth t;
  ASSERT_EQ(compute_truth(plain_room(), scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, want, 1e-6);
  SceneTruth fine;
  ASSERT_EQ(compute_truth(plain_room(), scanner, fine, 0.0005), Status::kOk);
  EXPECT_NEAR(fine.wall_visible_area_m2, want, 5e-7);
}

TEST(Truth, RecessedLeafHiddenByTheJamb) {
  // Door y in [1.1, 1.9], recess 0.2 m; the sensor at y = 0 sees the leaf plane x = 4.2 through
  // the hole scaled by 4.2 / 4 about it: y from 1.155 on. Visible leaf: (1.9 - 1.155) * 2.
  SceneSpec scene = plain_room();
  scene.door.kind = DoorKind::kLeafRecessed;
  scene.door.center_y_m = 1.5;
  scene.door.width_m = 0.8;
  scene.door.height_m = 2.0;
  scene.door.leaf_offset_m = 0.2;
  const ScannerSpec scanner = wide_scanner();
  SceneTruth t;
  ASSERT_EQ(compute_truth(scene, scanner, t), Status::kOk);
  EXPECT_NEAR(t.door_visible_area_m2, (1.9 - 1.155) * 2.0, 1e-9);
  EXPECT_NEAR(t.door_full_area_m2, 1.6, 1e-12);
  EXPECT_NEAR(t.door_distance_m, 4.2, 1e-12);
  SceneTruth ref;
  ASSERT_EQ(compute_truth_by_rays(scene, scanner, ref, 0.004), Status::kOk);
  EXPECT_NEAR(ref.door_visible_area_m2, t.door_visible_area_m2, 2e-3);
}

TEST(Truth, DoorGeometryInSensorFrame) {
  SceneSpec scene = plain_room();
  scene.door.kind = DoorKind::kOpening;
  scene.door.center_y_m = -0.5;
  scene.door.height_m = 2.0;
  ScannerSpec scanner = wide_scanner();
  scanner.yaw_deg = 10.0;
  SceneTruth t;
  ASSERT_EQ(compute_truth(scene, scanner, t), Status::kOk);
  EXPECT_TRUE(t.door_center_room_m.isApprox(Eigen::Vector3d(4.0, -0.5, 1.0)));
  const Eigen::Vector3d back = room_from_sensor(scanner) * t.door_center_sensor_m +
                               scanner.position_m;
  EXPECT_TRUE(back.isApprox(t.door_center_room_m, 1e-12));
  const double c = std::cos(10.0 * kPi / 180.0);
  const double s = std::sin(10.0 * kPi / 180.0);
  EXPECT_TRUE(t.wall_normal_sensor.isApprox(Eigen::Vector3d(c, -s, 0.0), 1e-12));
}

// Scenes that stress every part: misaligned, FOV cutting the wall, boxes over the door.
RandomScene stress_scene(std::uint64_t seed) {
  RandomSceneOptions opt;
  opt.max_yaw_deg = 10.0;
  opt.max_pitch_deg = 5.0;
  opt.max_roll_deg = 3.0;
  opt.occluders_min = 1;
  opt.occluders_max = 3;
  opt.occluders_may_shadow_door = true;
  opt.fov_margin_deg = (seed % 3 == 0) ? -8.0 : 2.0;
  return draw_scene(seed, opt);
}

TEST(Truth, ScanlineAgreesWithRayTestOnRandomScenes) {
  double worst_wall = 0.0;
  double worst_door = 0.0;
  for (std::uint64_t seed = 100; seed < 112; ++seed) {
    RandomScene r = stress_scene(seed);
    if (seed % 4 == 1) {  // a leaf the sensor sees from the side
      r.scene.door.kind = DoorKind::kLeafRecessed;
      r.scene.door.leaf_offset_m = 0.18;
      r.scanner.position_m.y() = r.scene.door.center_y_m > 0 ? -0.5 : 0.5;
    }
    ASSERT_EQ(validate(r.scene, r.scanner), Status::kOk) << seed;
    SceneTruth fast;
    SceneTruth ref;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, fast), Status::kOk);
    ASSERT_EQ(compute_truth_by_rays(r.scene, r.scanner, ref, 0.004), Status::kOk);
    // Cell-centre sampling errs by a fraction of a cell along each boundary.
    EXPECT_NEAR(fast.wall_visible_area_m2, ref.wall_visible_area_m2,
                2e-4 * fast.wall_full_area_m2 + 1e-3)
        << "seed " << seed;
    EXPECT_NEAR(fast.door_visible_area_m2, ref.door_visible_area_m2, 1e-3) << "seed " << seed;
    worst_wall = std::max(worst_wall,
                          std::fabs(fast.wall_visible_area_m2 - ref.wall_visible_area_m2));
    worst_door = std::max(worst_door,
                          std::fabs(fast.door_visible_area_m2 - ref.door_visible_area_m2));
    EXPECT_LE(fast.wall_visible_area_m2, fast.wall_full_area_m2 + 1e-9);
    EXPECT_LE(fast.door_visible_area_m2, fast.door_full_area_m2 + 1e-9);
  }
  RecordProperty("worst_wall_diff_m2", std::to_string(worst_wall));
  RecordProperty("worst_door_diff_m2", std::to_string(worst_door));
}

TEST(Truth, ConvergesWithSliceSize) {
  for (std::uint64_t seed = 200; seed < 206; ++seed) {
    const RandomScene r = stress_scene(seed);
    SceneTruth coarse;
    SceneTruth fine;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, coarse, 0.002), Status::kOk);
    ASSERT_EQ(compute_truth(r.scene, r.scanner, fine, 0.0002), Status::kOk);
    EXPECT_NEAR(coarse.wall_visible_area_m2, fine.wall_visible_area_m2, 1e-6) << seed;
    EXPECT_NEAR(coarse.door_visible_area_m2, fine.door_visible_area_m2, 1e-6) << seed;
  }
}

// ---- Pinhole cameras: the field of view is a pyramid with four planar sides.

ScannerSpec pinhole_scanner(double pan_deg, double tilt_deg) {
  ScannerSpec s = wide_scanner();
  s.projection = Projection::kPinhole;
  s.pan_min_deg = -pan_deg;
  s.pan_max_deg = pan_deg;
  s.tilt_min_deg = -tilt_deg;
  s.tilt_max_deg = tilt_deg;
  return s;
}

TEST(Truth, PinholeImageCutsARectangleFromASquareWall) {
  // On the plane x = 4 the image +-20 x +-10 degrees is |y| <= 4 tan20, |z - 1| <= 4 tan10: a
  // rectangle, where a pan/tilt scanner's tilt limits are hyperbolae (TiltLimitsCutHyperbolae).
  ScannerSpec scanner = pinhole_scanner(20.0, 10.0);
  SceneTruth t;
  ASSERT_EQ(compute_truth(plain_room(), scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2, 8.0 * tan_deg(20.0) * 8.0 * tan_deg(10.0), 1e-9);
  scanner.pan_min_deg = 5.0;  // asymmetric
  scanner.tilt_max_deg = 30.0;  // beyond the ceiling: 1.5 m above the sensor
  ASSERT_EQ(compute_truth(plain_room(), scanner, t), Status::kOk);
  EXPECT_NEAR(t.wall_visible_area_m2,
              4.0 * (tan_deg(20.0) - tan_deg(5.0)) * (1.5 + 4.0 * tan_deg(10.0)), 1e-9);
  ScannerSpec pan_tilt = scanner;
  pan_tilt.projection = Projection::kPanTilt;
  SceneTruth cone;
  ASSERT_EQ(compute_truth(plain_room(), pan_tilt, cone), Status::kOk);
  EXPECT_GT(cone.wall_visible_area_m2, t.wall_visible_area_m2 + 0.01);
}

// A segment from s to p meets an axis-aligned box (slab test), p itself excluded.
bool segment_hits_box(const Eigen::Vector3d& s, const Eigen::Vector3d& p, const Box& b) {
  double t0 = 0.0;
  double t1 = 1.0 - 1e-12;
  for (int a = 0; a < 3; ++a) {
    const double d = p[a] - s[a];
    if (d == 0.0) {
      if (s[a] < b.min_m[a] || s[a] > b.max_m[a]) return false;
      continue;
    }
    double lo = (b.min_m[a] - s[a]) / d;
    double hi = (b.max_m[a] - s[a]) / d;
    if (lo > hi) std::swap(lo, hi);
    t0 = std::max(t0, lo);
    t1 = std::min(t1, hi);
    if (t0 > t1) return false;
  }
  return true;
}

struct GridEstimate {
  double visible_m2 = 0.0;
  double unclipped_m2 = 0.0;  // the same without the field of view
};

// The FOV-clipped visible area by brute force, written apart from the generator: one jittered
// sample per cell_m cell of the rectangle in plane x (room frame); a sample counts when on the
// surface, not behind a box, seen through the wall's hole when behind the wall, and inside the
// image pyramid: x' > 0, tan(pan_min) <= y'/x' <= tan(pan_max), tan(tilt_min) <= z'/x' <=
// tan(tilt_max) for its sensor-frame direction (x', y', z').
GridEstimate pinhole_grid_estimate(const SceneSpec& scene, const ScannerSpec& sn, double x,
                                   double y0, double y1, double z0, double z1, bool wall,
                                   double cell_m) {
  const Eigen::Matrix3d rt = room_from_sensor(sn).transpose();
  const Eigen::Vector3d& s = sn.position_m;
  const DoorSpec& d = scene.door;
  const double gap = d.kind == DoorKind::kLeafFlush ? d.frame_gap_m : 0.0;
  const double hy0 = d.center_y_m - 0.5 * d.width_m - gap;
  const double hy1 = d.center_y_m + 0.5 * d.width_m + gap;
  const double hz1 = d.height_m + gap;
  const bool has_hole = d.kind != DoorKind::kNone;
  auto in_hole = [&](double y, double z) { return has_hole && y >= hy0 && y <= hy1 && z <= hz1; };
  const double k[4] = {tan_deg(sn.pan_min_deg), tan_deg(sn.pan_max_deg), tan_deg(sn.tilt_min_deg),
                       tan_deg(sn.tilt_max_deg)};
  const auto ny = static_cast<std::size_t>(std::ceil((y1 - y0) / cell_m));
  const auto nz = static_cast<std::size_t>(std::ceil((z1 - z0) / cell_m));
  const double cy = (y1 - y0) / static_cast<double>(ny), cz = (z1 - z0) / static_cast<double>(nz);
  std::mt19937_64 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::size_t seen = 0, open = 0;
  for (std::size_t j = 0; j < nz; ++j) {
    for (std::size_t i = 0; i < ny; ++i) {
      const double y = y0 + (static_cast<double>(i) + unit(rng)) * cy;
      const double z = z0 + (static_cast<double>(j) + unit(rng)) * cz;
      if (wall && in_hole(y, z)) continue;
      const Eigen::Vector3d p(x, y, z);
      if (!wall) {  // behind the wall: the ray must pass through the hole
        const double f = (scene.wall_x_m - s.x()) / (x - s.x());
        if (!in_hole(s.y() + (y - s.y()) * f, s.z() + (z - s.z()) * f)) continue;
      }
      bool shadowed = false;
      for (const Box& b : scene.occluders) shadowed = shadowed || segment_hits_box(s, p, b);
      if (shadowed) continue;
      ++open;
      const Eigen::Vector3d q = rt * (p - s);
      if (q.x() > 0.0 && q.y() >= k[0] * q.x() && q.y() <= k[1] * q.x() && q.z() >= k[2] * q.x() &&
          q.z() <= k[3] * q.x()) {
        ++seen;
      }
    }
  }
  return GridEstimate{static_cast<double>(seen) * cy * cz, static_cast<double>(open) * cy * cz};
}

TEST(Truth, PinholeAgreesWithAFineGridOnRandomScenes) {
  const DoorKind kinds[4] = {DoorKind::kLeafFlush, DoorKind::kOpening, DoorKind::kLeafRecessed,
                             DoorKind::kNone};
  for (std::uint64_t seed = 300; seed < 306; ++seed) {
    RandomSceneOptions opt;
    opt.projection = Projection::kPinhole;
    opt.pinhole_max_pan_deg = 30.0;  // the image cuts the wall (and the door, often)
    opt.pinhole_max_tilt_deg = 20.0;
    opt.random_door = false;
    opt.door = kinds[seed % 4];
    opt.max_yaw_deg = 10.0;
    opt.max_pitch_deg = 5.0;
    opt.max_roll_deg = 4.0;  // tilted image edges
    opt.occluders_min = 1;
    opt.occluders_max = 3;
    opt.occluders_may_shadow_door = true;
    RandomScene r = draw_scene(seed, opt);
    if (seed == 302) {  // a recessed leaf partly behind its jamb
      r.scanner.position_m.y() = r.scene.door.center_y_m > 0 ? 0.5 : -0.5;
    }
    SceneTruth t;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, t), Status::kOk) << seed;
    const SceneSpec& sc = r.scene;
    const double half = 0.5 * sc.wall_width_m;
    const GridEstimate wall = pinhole_grid_estimate(sc, r.scanner, sc.wall_x_m, -half, half, 0.0,
                                                    sc.room_height_m, true, 0.0025);
    // Jittered stratified samples err only in the cells a boundary crosses, each by at most one
    // cell's area with variance <= 1/4 of its square: over the ~20 m of outline (wall, hole,
    // shadows, image edges) of ~8,000 such 2.5 mm cells, sigma ~ 0.5 * 6.25e-6 * sqrt(8000)
    // = 3e-4 m^2; 2e-3 is ~6 sigma, and ~1/50 of what the image's edges cut off here.
    EXPECT_NEAR(t.wall_visible_area_m2, wall.visible_m2, 2e-3) << seed;
    EXPECT_GT(wall.unclipped_m2 - wall.visible_m2, 0.1) << seed << ": the image must cut the wall";
    if (sc.door.kind != DoorKind::kNone) {
      // The leaf, or the opening in the wall plane (both width x height).
      const double dx = sc.door.kind == DoorKind::kOpening ? sc.wall_x_m
                                                           : sc.wall_x_m + sc.door.leaf_offset_m;
      const double dy = 0.5 * sc.door.width_m;
      const GridEstimate door =
          pinhole_grid_estimate(sc, r.scanner, dx, sc.door.center_y_m - dy,
                                sc.door.center_y_m + dy, 0.0, sc.door.height_m, false, 0.0025);
      // ~6 m of outline: sigma ~ 1.5e-4 m^2.
      EXPECT_NEAR(t.door_visible_area_m2, door.visible_m2, 1e-3) << seed;
    }
    // Lines for edges: the integrator's bisection settles on their kinks as it does on curves.
    SceneTruth fine;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, fine, 0.0002), Status::kOk);
    EXPECT_NEAR(t.wall_visible_area_m2, fine.wall_visible_area_m2, 1e-6) << seed;
    EXPECT_NEAR(t.door_visible_area_m2, fine.door_visible_area_m2, 1e-6) << seed;
  }
}

TEST(Truth, RejectsBadArguments) {
  SceneTruth t;
  EXPECT_EQ(compute_truth(plain_room(), wide_scanner(), t, 0.0), Status::kInvalidArgument);
  EXPECT_EQ(compute_truth(plain_room(), wide_scanner(), t, std::nan("")),
            Status::kInvalidArgument);
  EXPECT_EQ(compute_truth_by_rays(plain_room(), wide_scanner(), t, -1.0),
            Status::kInvalidArgument);
  SceneSpec bad = plain_room();
  bad.wall_width_m = 0.0;
  EXPECT_EQ(compute_truth(bad, wide_scanner(), t), Status::kInvalidArgument);
  EXPECT_EQ(t.wall_visible_area_m2, 0.0);
}

}  // namespace
}  // namespace levelscan::sim
