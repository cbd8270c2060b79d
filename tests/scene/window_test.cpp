// Windows in the front wall: validation, the truth (holes that are not wall), the ray caster (the
// wall's points stop at the window, rays through it meet the surface behind or nothing) and the
// drawer (placed clear of the door and of each other, no draw at all when there are none).
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include "levelscan/sim/scene.hpp"
#include "scene_fixtures.hpp"

namespace levelscan::sim {
namespace {

using testing::wide_scanner;

// A 4 m x 2.5 m wall 4 m ahead of a sensor at (0, 0, 1), a flush leaf at y = 0.8, two windows.
SceneSpec window_room() {
  SceneSpec s;
  s.wall_x_m = 4.0;
  s.wall_width_m = 4.0;
  s.room_height_m = 2.5;
  s.door.kind = DoorKind::kLeafFlush;
  s.door.center_y_m = 0.8;
  s.door.width_m = 0.9;
  s.door.height_m = 2.05;
  s.door.frame_gap_m = 0.03;
  s.windows.push_back(WindowSpec{-0.9, 1.2, 0.9, 1.1});
  s.windows.push_back(WindowSpec{1.75, 0.3, 1.0, 0.8});
  return s;
}

TEST(Windows, ValidateKeepsThemInTheWallAboveTheFloorAndApart) {
  EXPECT_EQ(validate(window_room()), Status::kOk);
  auto with = [](WindowSpec w) {
    SceneSpec s = window_room();
    s.windows.push_back(w);
    return validate(s);
  };
  EXPECT_EQ(with(WindowSpec{-1.2, 0.4, 0.1, 0.3}), Status::kOk);              // below the first one
  EXPECT_EQ(with(WindowSpec{-1.2, 0.4, 0.0, 0.5}), Status::kInvalidArgument);  // down to the floor
  EXPECT_EQ(with(WindowSpec{-1.2, 0.4, 2.2, 0.3}), Status::kInvalidArgument);  // up to the ceiling
  EXPECT_EQ(with(WindowSpec{-1.9, 0.4, 0.1, 0.3}), Status::kInvalidArgument);  // past the wall's side
  EXPECT_EQ(with(WindowSpec{0.5, 0.4, 1.0, 0.5}), Status::kInvalidArgument);   // into the door's hole
  EXPECT_EQ(with(WindowSpec{-0.5, 0.4, 1.5, 0.2}), Status::kInvalidArgument);  // over the first one
  EXPECT_EQ(with(WindowSpec{-1.2, 0.0, 0.1, 0.3}), Status::kInvalidArgument);  // no width
  EXPECT_EQ(with(WindowSpec{-1.2, NAN, 0.1, 0.3}), Status::kInvalidArgument);
  SceneSpec s = window_room();
  s.window_back_depth_m = -1.0;
  EXPECT_EQ(validate(s), Status::kInvalidArgument);
}

TEST(Windows, TruthIsTheWallWithoutDoorAndWindowsByHand) {
  const double door_hole = (0.9 + 0.06) * (2.05 + 0.03);
  const double windows = 1.2 * 1.1 + 0.3 * 0.8;
  for (double back : {0.0, 2.0}) {
    SceneSpec scene = window_room();
    scene.window_back_depth_m = back;
    ScannerSpec scanner = wide_scanner();
    for (double yaw : {0.0, 6.0, -9.0}) {
      scanner.yaw_deg = yaw;
      scanner.pitch_deg = yaw / 3.0;
      scanner.roll_deg = yaw / 5.0;
      SceneTruth t;
      ASSERT_EQ(compute_truth(scene, scanner, t), Status::kOk);
      EXPECT_NEAR(t.window_area_m2, windows, 1e-12);
      EXPECT_NEAR(t.wall_full_area_m2, 10.0 - door_hole - windows, 1e-12);
      EXPECT_NEAR(t.wall_visible_area_m2, 10.0 - door_hole - windows, 1e-9) << yaw;
      EXPECT_NEAR(t.door_visible_area_m2, 0.9 * 2.05, 1e-9) << yaw;  // windows leave the door alone
    }
  }
}

TEST(Windows, TruthAgreesWithTheRayTestUnderShadowsAndACutView) {
  RandomSceneOptions opt;
  opt.windows_min = 1;
  opt.windows_max = 2;
  opt.max_yaw_deg = 8.0;
  opt.max_pitch_deg = 4.0;
  opt.max_roll_deg = 3.0;
  opt.occluders_min = 1;
  opt.occluders_max = 3;
  int with_windows = 0;
  for (std::uint64_t seed = 300; seed < 308; ++seed) {
    opt.fov_margin_deg = (seed % 3 == 0) ? -8.0 : 2.0;  // some views cut the wall (and a window)
    const RandomScene r = draw_scene(seed, opt);
    ASSERT_EQ(validate(r.scene, r.scanner), Status::kOk) << seed;
    with_windows += r.scene.windows.empty() ? 0 : 1;
    SceneTruth fast;
    SceneTruth ref;
    ASSERT_EQ(compute_truth(r.scene, r.scanner, fast), Status::kOk);
    ASSERT_EQ(compute_truth_by_rays(r.scene, r.scanner, ref, 0.004), Status::kOk);
    EXPECT_NEAR(fast.wall_visible_area_m2, ref.wall_visible_area_m2, 2e-4 * fast.wall_full_area_m2 + 1e-3) << seed;
    EXPECT_NEAR(fast.door_visible_area_m2, ref.door_visible_area_m2, 1e-3) << seed;
    // The same room without its windows has at most their area more wall, and the same door.
    SceneSpec closed = r.scene;
    closed.windows.clear();
    SceneTruth without;
    ASSERT_EQ(compute_truth(closed, r.scanner, without), Status::kOk);
    EXPECT_GT(without.wall_visible_area_m2 - fast.wall_visible_area_m2, 0.0) << seed;
    EXPECT_LE(without.wall_visible_area_m2 - fast.wall_visible_area_m2, fast.window_area_m2 + 1e-9) << seed;
    EXPECT_EQ(fast.door_visible_area_m2, without.door_visible_area_m2) << seed;
  }
  EXPECT_EQ(with_windows, 8);
}

bool in_window(const SceneSpec& scene, const Eigen::Vector3d& p_room) {
  for (const WindowSpec& w : scene.windows) {
    if (std::fabs(p_room.y() - w.center_y_m) < 0.5 * w.width_m && p_room.z() > w.sill_m &&
        p_room.z() < w.sill_m + w.height_m) {
      return true;
    }
  }
  return false;
}

std::size_t count_kind(const std::vector<SurfaceKind>& labels, SurfaceKind kind) {
  return static_cast<std::size_t>(std::count(labels.begin(), labels.end(), kind));
}

TEST(Windows, TheWallsPointsStopAtTheWindowAndRaysGoThrough) {
  ScannerSpec scanner = wide_scanner();
  scanner.spacing_m = 0.02;
  scanner.yaw_deg = 2.0;
  // No door: its back room stands behind the wall too, and rays through a window meet it first.
  SceneSpec room = window_room();
  room.door.kind = DoorKind::kNone;
  SceneSpec closed = room;
  closed.windows.clear();
  std::vector<float> xyz;
  std::vector<SurfaceKind> labels;
  SceneTruth tc;
  ASSERT_EQ(generate(closed, scanner, 5, xyz, tc, &labels), Status::kOk);
  const std::size_t wall_closed = count_kind(labels, SurfaceKind::kFrontWall);
  const std::size_t back_closed = count_kind(labels, SurfaceKind::kBackRoom);
  std::size_t through[2] = {0, 0};
  for (int k = 0; k < 2; ++k) {
    SceneSpec scene = room;
    scene.window_back_depth_m = k == 0 ? 0.0 : 2.5;
    SceneTruth t;
    ASSERT_EQ(generate(scene, scanner, 5, xyz, t, &labels), Status::kOk);
    const Eigen::Matrix3d r = room_from_sensor(scanner);
    std::size_t in_hole = 0, around = 0, behind = 0;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const Eigen::Vector3d p = r * Eigen::Vector3d(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]) + scanner.position_m;
      if (labels[i] == SurfaceKind::kFrontWall) {
        if (in_window(scene, p)) ++in_hole;
        // Beside the first window: the wall goes right up to it.
        if (p.z() > 0.9 && p.z() < 2.0 && std::fabs(std::fabs(p.y() + 0.9) - 0.61) < 0.02) ++around;
      }
      if (labels[i] == SurfaceKind::kBackRoom && std::fabs(p.x() - 6.5) < 1e-4) {
        // On the plane behind: the ray back to the sensor crosses the wall inside a window.
        const Eigen::Vector3d d = p - scanner.position_m;
        if (in_window(scene, scanner.position_m + d * ((4.0 - scanner.position_m.x()) / d.x()))) ++behind;
      }
    }
    EXPECT_EQ(in_hole, 0u) << k;
    EXPECT_GT(around, 100u) << k;  // 0.088 m2 at 2 cm: about 220
    // The rays that met the wall where the windows are now go through them: lost (nothing
    // behind) or on the plane behind, every one.
    through[k] = wall_closed - count_kind(labels, SurfaceKind::kFrontWall);
    if (k == 0) {
      EXPECT_EQ(tc.points - t.points, through[k]);
      EXPECT_EQ(count_kind(labels, SurfaceKind::kBackRoom), back_closed);
    } else {
      EXPECT_EQ(t.points, tc.points);
      EXPECT_EQ(behind, through[k]);
    }
  }
  EXPECT_EQ(through[0], through[1]);
  // 1.56 m2 of windows 4 m away at 2 cm (fewer off the axis, where a pan/tilt grid spreads out).
  EXPECT_GT(through[0], 3300u);
  EXPECT_LT(through[0], 3950u);
}

TEST(Windows, DrawnClearOfTheDoorAndEachOtherWithoutMovingOtherDraws) {
  RandomSceneOptions opt;
  opt.windows_min = 1;
  opt.windows_max = 2;
  int two = 0, outdoors = 0;
  for (std::uint64_t seed = 0; seed < 80; ++seed) {
    const RandomScene a = draw_scene(seed, RandomSceneOptions{});
    const RandomScene b = draw_scene(seed, opt);
    EXPECT_TRUE(a.scene.windows.empty());
    EXPECT_EQ(a.scene.window_back_depth_m, 0.0);
    // Windows are drawn last: the room, door, boxes and scanner are the seed's as without them.
    EXPECT_EQ(a.scene.wall_width_m, b.scene.wall_width_m);
    EXPECT_EQ(a.scene.door.center_y_m, b.scene.door.center_y_m);
    EXPECT_EQ(a.scene.occluders.size(), b.scene.occluders.size());
    EXPECT_EQ(a.scanner.spacing_m, b.scanner.spacing_m);
    EXPECT_EQ(a.scanner.pan_min_deg, b.scanner.pan_min_deg);
    ASSERT_EQ(validate(b.scene, b.scanner), Status::kOk) << seed;
    ASSERT_GE(b.scene.windows.size(), 1u) << seed;
    ASSERT_LE(b.scene.windows.size(), 2u) << seed;
    two += b.scene.windows.size() == 2 ? 1 : 0;
    outdoors += b.scene.window_back_depth_m == 0.0 ? 1 : 0;
    const double half = 0.5 * b.scene.wall_width_m;
    for (std::size_t i = 0; i < b.scene.windows.size(); ++i) {
      const WindowSpec& w = b.scene.windows[i];
      EXPECT_GE(w.width_m, 0.6);
      EXPECT_LE(w.width_m, 1.5);
      EXPECT_GE(w.sill_m, 0.6);
      EXPECT_LE(w.sill_m, 1.2);
      EXPECT_LE(w.height_m, 1.5);
      EXPECT_GE(w.height_m, 0.8) << seed;  // rooms are at least 2.5 m tall
      EXPECT_LE(w.sill_m + w.height_m, b.scene.room_height_m - 0.15 + 1e-12);
      EXPECT_LE(std::fabs(w.center_y_m) + 0.5 * w.width_m, half - 0.15 + 1e-12);
      // 15 cm of wall between it and the door's hole (a flush leaf's gap included) and the others.
      if (b.scene.door.kind != DoorKind::kNone) {
        const double gap = b.scene.door.kind == DoorKind::kLeafFlush ? b.scene.door.frame_gap_m : 0.0;
        const double apart = std::fabs(w.center_y_m - b.scene.door.center_y_m) - 0.5 * w.width_m -
                             0.5 * b.scene.door.width_m - gap;
        const bool above = w.sill_m >= b.scene.door.height_m + gap + 0.15;
        EXPECT_TRUE(apart >= 0.15 - 1e-12 || above) << seed;
      }
      for (std::size_t j = 0; j < i; ++j) {
        const WindowSpec& o = b.scene.windows[j];
        const double apart = std::fabs(w.center_y_m - o.center_y_m) - 0.5 * (w.width_m + o.width_m);
        const double over = std::max(w.sill_m, o.sill_m) - std::min(w.sill_m + w.height_m, o.sill_m + o.height_m);
        EXPECT_TRUE(apart >= 0.15 - 1e-12 || over >= 0.15 - 1e-12) << seed;
      }
    }
  }
  EXPECT_GT(two, 20);
  EXPECT_GT(outdoors, 10);
  EXPECT_LT(outdoors, 40);
  opt.window_back_m = 3.0;
  EXPECT_EQ(draw_scene(7, opt).scene.window_back_depth_m, 3.0);
}

}  // namespace
}  // namespace levelscan::sim
