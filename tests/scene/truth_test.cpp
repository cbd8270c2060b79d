// Ground truth: hand-computed cases, and the fast scanline integrator against the slow ray test.
#include <cmath>

#include <gtest/gtest.h>

#include "levelscan/sim/scene.hpp"

namespace levelscan::sim {
namespace {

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

ScannerSpec wide_scanner() {
  ScannerSpec s;
  s.position_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.pan_min_deg = -60.0;
  s.pan_max_deg = 60.0;
  s.tilt_min_deg = -60.0;
  s.tilt_max_deg = 60.0;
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
