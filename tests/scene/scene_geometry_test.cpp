// Scene description: names, validation of bad input, surfaces, pose, random draws.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "levelscan/sim/scene.hpp"

namespace levelscan::sim {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

TEST(DoorKindNames, RoundTripAndRejectGarbage) {
  for (DoorKind k : {DoorKind::kNone, DoorKind::kLeafRecessed, DoorKind::kLeafFlush,
                     DoorKind::kOpening}) {
    const Result<DoorKind> parsed = parse_door_kind(to_string(k));
    ASSERT_TRUE(parsed.ok());
    EXPECT_EQ(*parsed, k);
  }
  EXPECT_STREQ(to_string(DoorKind::kLeafFlush), "leaf_flush");
  for (const char* bad : {"", "Leaf_Flush", "door", "leaf_flush ", "none\n"}) {
    EXPECT_EQ(parse_door_kind(bad).status(), Status::kInvalidArgument) << bad;
  }
  EXPECT_STREQ(to_string(SurfaceKind::kBackRoom), "back_room");
}

TEST(Validate, DefaultsAreValid) {
  EXPECT_EQ(validate(SceneSpec{}), Status::kOk);
  EXPECT_EQ(validate(SceneSpec{}, ScannerSpec{}), Status::kOk);
}

TEST(Validate, RejectsBadRooms) {
  auto expect_bad = [](const SceneSpec& s, const char* what) {
    EXPECT_EQ(validate(s), Status::kInvalidArgument) << what;
    std::vector<Surface> out(3);
    EXPECT_EQ(build_surfaces(s, out), Status::kInvalidArgument) << what;
    EXPECT_TRUE(out.empty()) << what;
  };
  SceneSpec s;
  s.wall_x_m = kNaN;
  expect_bad(s, "NaN wall");
  s = SceneSpec{};
  s.wall_width_m = -1.0;
  expect_bad(s, "negative width");
  s = SceneSpec{};
  s.room_height_m = std::numeric_limits<double>::infinity();
  expect_bad(s, "infinite height");
  s = SceneSpec{};
  s.back_x_m = 5.0;
  expect_bad(s, "back behind wall");
  s = SceneSpec{};
  s.door.width_m = 4.5;
  expect_bad(s, "door wider than wall");
  s = SceneSpec{};
  s.door.height_m = 2.7;
  expect_bad(s, "door as tall as the room");
  s = SceneSpec{};
  s.door.center_y_m = 1.8;
  expect_bad(s, "door past the side wall");
  s = SceneSpec{};
  s.door.kind = DoorKind::kLeafRecessed;
  s.door.leaf_offset_m = 0.0;
  expect_bad(s, "recess of zero");
  s = SceneSpec{};
  s.door.leaf_offset_m = -0.01;
  expect_bad(s, "leaf in front of wall");
  s = SceneSpec{};
  s.door.kind = static_cast<DoorKind>(9);
  expect_bad(s, "unknown door kind");
  s = SceneSpec{};
  s.back_room_depth_m = 0.005;  // shallower than the flush leaf's offset
  expect_bad(s, "back room inside the leaf");
  s = SceneSpec{};
  s.occluders.push_back(Box{{2.0, 0.0, 0.0}, {1.5, 0.5, 1.0}});
  expect_bad(s, "box min > max");
  s = SceneSpec{};
  s.occluders.push_back(Box{{2.5, 0.0, 0.0}, {3.5, 0.5, 1.0}});
  expect_bad(s, "box through the wall");
  s = SceneSpec{};
  s.occluders.push_back(Box{{1.5, 0.0, -0.5}, {2.0, 0.5, 1.0}});
  expect_bad(s, "box under the floor");
  s = SceneSpec{};
  s.occluders.push_back(Box{{1.5, 0.0, kNaN}, {2.0, 0.5, 1.0}});
  expect_bad(s, "NaN box");
}

TEST(Validate, RejectsBadScanners) {
  const SceneSpec scene;
  auto expect_status = [&](const ScannerSpec& s, Status want, const char* what) {
    EXPECT_EQ(validate(scene, s), want) << what;
    std::vector<float> xyz(6, 1.0f);
    SceneTruth truth;
    truth.points = 77;
    EXPECT_EQ(generate(scene, s, 1, xyz, truth), want) << what;
    EXPECT_TRUE(xyz.empty()) << what;
    EXPECT_EQ(truth.points, 0u) << what;
  };
  ScannerSpec s;
  s.position_m.x() = 3.5;
  expect_status(s, Status::kInvalidArgument, "behind the wall");
  s = ScannerSpec{};
  s.position_m.z() = -0.1;
  expect_status(s, Status::kInvalidArgument, "under the floor");
  s = ScannerSpec{};
  s.position_m.y() = kNaN;
  expect_status(s, Status::kInvalidArgument, "NaN position");
  s = ScannerSpec{};
  s.pan_min_deg = 10.0;
  s.pan_max_deg = 5.0;
  expect_status(s, Status::kInvalidArgument, "pan min > max");
  s = ScannerSpec{};
  s.pan_min_deg = -100.0;
  s.pan_max_deg = 100.0;
  expect_status(s, Status::kInvalidArgument, "pan span over 180");
  s = ScannerSpec{};
  s.tilt_max_deg = 89.0;
  expect_status(s, Status::kInvalidArgument, "tilt near zenith");
  s = ScannerSpec{};
  s.yaw_deg = 60.0;
  expect_status(s, Status::kInvalidArgument, "yaw beyond 45");
  s = ScannerSpec{};
  s.dropout_probability = 1.5;
  expect_status(s, Status::kInvalidArgument, "dropout > 1");
  s = ScannerSpec{};
  s.range_noise_m = -0.001;
  expect_status(s, Status::kInvalidArgument, "negative noise");
  s = ScannerSpec{};
  s.spacing_m = 0.0;
  expect_status(s, Status::kInvalidArgument, "no step, no spacing");
  s = ScannerSpec{};
  s.max_range_m = 0.0;
  expect_status(s, Status::kInvalidArgument, "max range 0");
  for (double ratio : {0.0, 0.005, 101.0, kNaN}) {
    s = ScannerSpec{};
    s.tilt_per_pan_step = ratio;
    expect_status(s, Status::kInvalidArgument, "tilt per pan step outside 0.01..100");
  }
  s = ScannerSpec{};
  s.step_deg = 1e-4;
  expect_status(s, Status::kOutOfRange, "too many rays");
  s = ScannerSpec{};
  s.step_deg = 1e-300;
  expect_status(s, Status::kOutOfRange, "absurd step");
  SceneSpec with_box;
  with_box.occluders.push_back(Box{{-0.5, -0.2, 0.0}, {0.5, 0.2, 0.5}});
  EXPECT_EQ(validate(with_box, ScannerSpec{}), Status::kInvalidArgument) << "box around sensor";
}

TEST(Surfaces, CountsPerDoorKind) {
  auto count = [](const std::vector<Surface>& v, SurfaceKind k) {
    std::size_t n = 0;
    for (const Surface& s : v) n += s.kind == k ? 1u : 0u;
    return n;
  };
  SceneSpec s;
  std::vector<Surface> v;
  s.door.kind = DoorKind::kNone;
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kFrontWall), 1u);
  EXPECT_EQ(count(v, SurfaceKind::kDoorLeaf), 0u);
  EXPECT_EQ(count(v, SurfaceKind::kBackRoom), 0u);
  EXPECT_EQ(count(v, SurfaceKind::kSideWall), 2u);
  s.door.kind = DoorKind::kLeafFlush;
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kFrontWall), 3u);
  EXPECT_EQ(count(v, SurfaceKind::kDoorLeaf), 1u);
  EXPECT_EQ(count(v, SurfaceKind::kBackRoom), 5u);
  s.back_room_depth_m = 0.0;
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kBackRoom), 0u);
  s.door.kind = DoorKind::kLeafRecessed;
  s.door.leaf_offset_m = 0.12;
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kReveal), 3u);
  EXPECT_EQ(count(v, SurfaceKind::kFloor), 2u);  // room floor + the recess floor
  s.door.reveal_surfaces = false;
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kReveal), 0u);
  s.door.kind = DoorKind::kOpening;
  s.back_room_depth_m = 2.0;
  s.occluders.push_back(Box{});
  ASSERT_EQ(build_surfaces(s, v), Status::kOk);
  EXPECT_EQ(count(v, SurfaceKind::kDoorLeaf), 0u);
  EXPECT_EQ(count(v, SurfaceKind::kBackRoom), 5u);
  EXPECT_EQ(count(v, SurfaceKind::kOccluder), 6u);
}

TEST(Pose, RotationConventions) {
  ScannerSpec s;
  s.yaw_deg = 90.0;
  Eigen::Vector3d fwd = room_from_sensor(s) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(fwd.y(), 1.0, 1e-12) << "positive yaw turns left";
  s = ScannerSpec{};
  s.pitch_deg = 30.0;
  fwd = room_from_sensor(s) * Eigen::Vector3d::UnitX();
  EXPECT_NEAR(fwd.z(), 0.5, 1e-12) << "positive pitch looks up";
  s = ScannerSpec{};
  s.roll_deg = 90.0;
  const Eigen::Vector3d left = room_from_sensor(s) * Eigen::Vector3d::UnitY();
  EXPECT_NEAR(left.z(), 1.0, 1e-12) << "positive roll lifts the left side";
  s.yaw_deg = 7.0;
  s.pitch_deg = -3.0;
  s.roll_deg = 2.0;
  const Eigen::Matrix3d r = room_from_sensor(s);
  EXPECT_TRUE((r * r.transpose()).isIdentity(1e-12));
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

TEST(Pose, StepFromSpacing) {
  SceneSpec scene;
  ScannerSpec s;
  s.spacing_m = 0.03;
  EXPECT_NEAR(requested_step_deg(scene, s), std::atan(0.01) * 180.0 / 3.14159265358979323846, 1e-12);
  s.step_deg = 0.25;
  EXPECT_DOUBLE_EQ(requested_step_deg(scene, s), 0.25);
}

TEST(RandomScene, AlwaysValidAndVaried) {
  std::set<DoorKind> kinds;
  std::set<std::size_t> box_counts;
  RandomSceneOptions opt;
  opt.max_yaw_deg = 10.0;
  opt.max_pitch_deg = 5.0;
  for (std::uint64_t seed = 0; seed < 400; ++seed) {
    const RandomScene r = draw_scene(seed, opt);
    ASSERT_EQ(validate(r.scene, r.scanner), Status::kOk) << "seed " << seed;
    EXPECT_GE(r.scene.wall_x_m - r.scanner.position_m.x(), opt.wall_distance_min_m);
    EXPECT_LE(r.scene.wall_x_m - r.scanner.position_m.x(), opt.wall_distance_max_m);
    EXPECT_LE(std::fabs(r.scanner.yaw_deg), 10.0);
    EXPECT_LE(std::fabs(r.scanner.pitch_deg), 5.0);
    EXPECT_LE(r.scanner.range_noise_m, opt.max_noise_m);
    EXPECT_GE(r.scanner.spacing_m, opt.spacing_min_m);
    EXPECT_LE(r.scanner.spacing_m, opt.spacing_max_m);
    EXPECT_LE(r.scene.occluders.size(), 2u);
    kinds.insert(r.scene.door.kind);
    box_counts.insert(r.scene.occluders.size());
    const RandomScene again = draw_scene(seed, opt);
    EXPECT_EQ(again.scene.wall_x_m, r.scene.wall_x_m);
    EXPECT_EQ(again.scanner.yaw_deg, r.scanner.yaw_deg);
    EXPECT_EQ(again.scene.occluders.size(), r.scene.occluders.size());
  }
  EXPECT_EQ(kinds.size(), 4u);
  EXPECT_EQ(box_counts.size(), 3u);
}

TEST(RandomScene, FixedValuesOverrideWithoutShiftingOtherDraws) {
  RandomSceneOptions opt;
  const RandomScene a = draw_scene(42, opt);
  opt.yaw_deg = 4.0;
  opt.noise_m = 0.002;
  opt.random_door = false;
  opt.door = DoorKind::kOpening;
  const RandomScene b = draw_scene(42, opt);
  EXPECT_EQ(b.scanner.yaw_deg, 4.0);
  EXPECT_EQ(b.scanner.range_noise_m, 0.002);
  EXPECT_EQ(b.scene.door.kind, DoorKind::kOpening);
  EXPECT_EQ(a.scene.wall_width_m, b.scene.wall_width_m);
  EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
  EXPECT_EQ(a.scanner.pitch_deg, b.scanner.pitch_deg);
  EXPECT_EQ(random_scene(42, opt).wall_x_m, b.scene.wall_x_m);
}

TEST(RandomScene, UnequalStepsKeepBothSpacingsInTheLimitsAndTheOtherDraws) {
  RandomSceneOptions opt;
  RandomSceneOptions uneven = opt;
  uneven.max_tilt_per_pan_step = 3.0;
  int tall = 0, wide = 0;
  for (std::uint64_t seed = 1; seed <= 200; ++seed) {
    const RandomScene a = draw_scene(seed, opt);
    const RandomScene b = draw_scene(seed, uneven);
    EXPECT_EQ(a.scanner.tilt_per_pan_step, 1.0);
    const double ratio = b.scanner.tilt_per_pan_step;
    ASSERT_GE(ratio, 1.0 / 3.0 - 1e-12);
    ASSERT_LE(ratio, 3.0 + 1e-12);
    tall += ratio > 1.5 ? 1 : 0;
    wide += ratio < 1.0 / 1.5 ? 1 : 0;
    const double pan = b.scanner.spacing_m, tilt = pan * ratio;
    EXPECT_GE(std::min(pan, tilt), opt.spacing_min_m - 1e-12) << seed;
    EXPECT_LE(std::max(pan, tilt), opt.spacing_max_m + 1e-12) << seed;
    EXPECT_EQ(a.scene.wall_width_m, b.scene.wall_width_m);
    EXPECT_EQ(a.scene.occluders.size(), b.scene.occluders.size());
    EXPECT_EQ(a.scanner.yaw_deg, b.scanner.yaw_deg);
    EXPECT_EQ(a.scanner.range_noise_m, b.scanner.range_noise_m);
  }
  EXPECT_GT(tall, 30);
  EXPECT_GT(wide, 30);
}

TEST(RandomScene, BoxesSpareTheDoorUnlessAllowed) {
  RandomSceneOptions opt;
  opt.occluders_min = 2;
  opt.occluders_max = 2;
  opt.random_door = false;
  opt.door = DoorKind::kOpening;
  int checked = 0;
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    RandomScene r = draw_scene(seed, opt);
    SceneTruth with;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, with), Status::kOk);
    r.scene.occluders.clear();
    SceneTruth without;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, without), Status::kOk);
    EXPECT_NEAR(with.door_visible_area_m2, without.door_visible_area_m2, 1e-9) << seed;
    ++checked;
  }
  EXPECT_EQ(checked, 60);
  opt.occluders_may_shadow_door = true;
  int shadowed = 0;
  for (std::uint64_t seed = 0; seed < 60; ++seed) {
    const RandomScene r = draw_scene(seed, opt);
    SceneTruth t;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, t), Status::kOk);
    if (t.door_visible_area_m2 < t.door_full_area_m2 - 1e-6) ++shadowed;
  }
  EXPECT_GT(shadowed, 0);
}

}  // namespace
}  // namespace levelscan::sim
