#include "levelscan/core/forward_view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <vector>

namespace levelscan {
namespace {

// Hand-built forward scenes: surfaces sampled on a regular grid, true areas known exactly. The scene generator's sweep (tests/scene) covers
// ray-cast scans with noise, dropouts and misalignment.
struct Scene {
  std::vector<float> xyz;
  float step;
  std::mt19937 rng{3};
  float noise = 0;

  explicit Scene(float s, float n = 0) : step(s), noise(n) {}
  float jitter() { return noise > 0 ? std::normal_distribution<float>(0, noise)(rng) : 0.0f; }
  /// The rectangle x = x0, y in [y0, y1), z in [z0, z1), minus where `hole(y, z)` holds.
  /// Samples lie on one global lattice (k + 0.37) * step, as a scanner's would, at an arbitrary
  /// phase to every edge.
  float first(float a) const { return (std::ceil(a / step - 0.37f) + 0.37f) * step; }
  /// The last lattice value below a.
  float last(float a) const { return first(a) - step; }
  void facing_x(float x0, float y0, float y1, float z0, float z1,
                const std::function<bool(float, float)>& hole = nullptr) {
    for (float z = first(z0); z < z1; z += step) {
      for (float y = first(y0); y < y1; y += step) {
        if (hole && hole(y, z)) continue;
        xyz.insert(xyz.end(), {x0 + jitter(), y, z});
      }
    }
  }
  void floor(float x0, float x1, float y0, float y1, float z) {
    for (float x = first(x0); x < x1; x += step) {
      for (float y = first(y0); y < y1; y += step) xyz.insert(xyz.end(), {x, y, z + jitter()});
    }
  }
  CloudView view() const { return CloudView::interleaved(xyz.data(), xyz.size() / 3); }
};

constexpr float kWallX = 3.0f, kY0 = -2.0f, kY1 = 2.0f, kZ0 = -1.2f, kZ1 = 1.3f;
constexpr float kDoorY0 = -0.45f, kDoorY1 = 0.45f, kDoorTop = kZ0 + 2.05f;

bool in_door(float y, float z, float grow = 0) {
  return y >= kDoorY0 - grow && y < kDoorY1 + grow && z < kDoorTop + grow;
}

Capacities big() {
  Capacities c;
  c.max_points = 1u << 21;  // a 4 m x 2.5 m wall at 5 mm is 400k points
  return c;
}

ForwardResult analyse(const Scene& s) {
  ForwardView fv(big());
  ForwardParams p;
  ForwardResult r;
  EXPECT_EQ(fv.analyse(s.view(), p, r), Status::kOk);
  return r;
}

TEST(ForwardView, BlankWallHasNoDoor) {
  for (float step : {0.005f, 0.01f, 0.02f}) {
    Scene s(step);
    s.facing_x(kWallX, kY0, kY1, kZ0, kZ1);
    s.floor(0.5f, kWallX, kY0, kY1, kZ0);
    const ForwardResult r = analyse(s);
    ASSERT_TRUE(r.wall.found);
    // The wall fills the view: the scan cannot tell where it ends beyond its outermost samples, so
    // it ends there (as the generator's truth does, ForwardSweep.WallsCutByTheFieldOfView...), and
    // at the floor's corner line below. (The lattice is even on the wall, a pinhole's grid.)
    const float seen = (s.last(kY1) - s.first(kY0)) * (s.last(kZ1) - kZ0);
    EXPECT_NEAR(r.wall.area_m2, seen, seen * 0.005f) << "step " << step;
    EXPECT_NEAR(r.wall.width_m, 4.0f, 0.03f);
    EXPECT_NEAR(r.wall.height_m, 2.5f, 0.03f);
    EXPECT_EQ(r.door.kind, DoorKind::kNone) << "step " << step;
  }
}

TEST(ForwardView, FlushLeafBehindAFrameGap) {
  for (float step : {0.005f, 0.01f, 0.02f}) {
    Scene s(step);
    constexpr float gap = 0.03f;
    s.facing_x(kWallX, kY0, kY1, kZ0, kZ1, [&](float y, float z) { return in_door(y, z, gap); });
    // The leaf is 1 cm behind the wall; the frame gap shows nothing at this level.
    s.facing_x(kWallX + 0.01f, kDoorY0, kDoorY1, kZ0, kDoorTop);
    s.floor(0.5f, kWallX, kY0, kY1, kZ0);
    const ForwardResult r = analyse(s);
    ASSERT_TRUE(r.wall.found);
    const float wall_true = 10.0f - (0.9f + 2 * gap) * (2.05f + gap);
    EXPECT_NEAR(r.wall.area_m2, wall_true, wall_true * 0.005f) << "step " << step;
    ASSERT_EQ(r.door.kind, DoorKind::kLeaf) << "step " << step;
    EXPECT_NEAR(r.door.area_m2, 0.9f * 2.05f, 0.9f * 2.05f * 0.015f) << "step " << step;
    EXPECT_NEAR(r.door.width_m, 0.9f, 0.02f);
    EXPECT_NEAR(r.door.height_m, 2.05f, 0.02f);
    EXPECT_NEAR(r.door.center_m.x(), 0.0f, 0.02f);
  }
}

TEST(ForwardView, RecessedLeaf) {
  Scene s(0.01f, 0.003f);
  s.facing_x(kWallX, kY0, kY1, kZ0, kZ1, [&](float y, float z) { return in_door(y, z); });
  s.facing_x(kWallX + 0.12f, kDoorY0 + 0.02f, kDoorY1 - 0.02f, kZ0, kDoorTop - 0.02f);
  s.floor(0.5f, kWallX, kY0, kY1, kZ0);
  const ForwardResult r = analyse(s);
  ASSERT_TRUE(r.wall.found);
  ASSERT_EQ(r.door.kind, DoorKind::kLeaf);
  // A regular y-z lattice is not the pan/tilt grid the sample cells model (the generator's
  // ray-cast scans in tests/forward are), so the leaf's edges carry up to a cell of error here.
  EXPECT_NEAR(r.door.area_m2, 0.86f * 2.03f, 0.86f * 2.03f * 0.03f);
  EXPECT_NEAR(r.door.level_m, kWallX + 0.12f, 0.005f);
}

TEST(ForwardView, OpenDoorwayIsAnOpening) {
  for (float step : {0.005f, 0.01f, 0.02f}) {
    Scene s(step);
    s.facing_x(kWallX, kY0, kY1, kZ0, kZ1, [&](float y, float z) { return in_door(y, z); });
    // Seen through the doorway: a wall of the next room, 2 m further.
    s.facing_x(kWallX + 2.0f, -0.8f, 0.8f, kZ0, kZ0 + 3.0f);
    s.floor(0.5f, kWallX, kY0, kY1, kZ0);
    const ForwardResult r = analyse(s);
    ASSERT_TRUE(r.wall.found);
    // One fixed sampling phase per edge: at 2 cm the phase error alone reaches ~0.5%.
    const float tol = step < 0.015f ? 0.005f : 0.01f;
    EXPECT_NEAR(r.wall.area_m2, 10.0f - 0.9f * 2.05f, (10.0f - 0.9f * 2.05f) * tol) << step;
    ASSERT_EQ(r.door.kind, DoorKind::kOpening) << "step " << step;
    EXPECT_NEAR(r.door.area_m2, 0.9f * 2.05f, 0.9f * 2.05f * 0.015f) << "step " << step;
    EXPECT_NEAR(r.door.width_m, 0.9f, 0.02f);
    EXPECT_NEAR(r.door.height_m, 2.05f, 0.02f);
  }
}

TEST(ForwardView, ShadowOfABoxIsNotADoor) {
  Scene s(0.01f);
  // A box front face at x = 1.5 m, 1 m wide and 1.2 m high, standing on the floor: its shadow
  // on the wall (seen from the origin) is twice as large and reaches the floor line.
  constexpr float bx = 1.5f, by0 = 0.2f, by1 = 0.7f, btop = kZ0 + 1.6f;
  const float k = kWallX / bx;
  s.facing_x(kWallX, kY0, kY1, kZ0, kZ1, [&](float y, float z) {
    return y >= by0 * k && y < by1 * k && z >= kZ0 * k && z < btop * k;
  });
  s.facing_x(bx, by0, by1, kZ0, btop);
  s.floor(0.5f, bx, kY0, kY1, kZ0);
  const ForwardResult r = analyse(s);
  ASSERT_TRUE(r.wall.found);
  EXPECT_EQ(r.door.kind, DoorKind::kNone);
  EXPECT_GE(r.shadowed, 1u);
}

TEST(ForwardView, TheWallIsInFrontOfTheScanner) {
  // A 360-degree scanner also sees the wall behind it (x = -3 m, larger than the one in front)
  // and the floor right below it, whose level strips projected along the rays spread into
  // large false planes: the wall in front is the wall.
  Scene s(0.01f);
  s.facing_x(kWallX, kY0, kY1, kZ0, kZ1);
  s.facing_x(-kWallX, -3.0f, 3.0f, kZ0, kZ1);
  s.floor(-kWallX, kWallX, kY0, kY1, kZ0);
  const ForwardResult r = analyse(s);
  ASSERT_TRUE(r.wall.found);
  EXPECT_NEAR(r.wall.level_m, kWallX, 0.05f);
  EXPECT_NEAR(r.wall.area_m2, 10.0f, 10.0f * 0.005f);
  // With only the wall behind there is none in front.
  Scene back(0.01f);
  back.facing_x(-kWallX, -3.0f, 3.0f, kZ0, kZ1);
  back.floor(-kWallX, 0.4f, kY0, kY1, kZ0);
  const ForwardResult b = analyse(back);
  EXPECT_FALSE(b.wall.found);
  EXPECT_EQ(b.door.kind, DoorKind::kNone);
}

// The fine pass re-sweeps the coarse pass's sort when their levels agree; that sort is this
// call's only. An untuned call after a tuned one once swept the earlier cloud again and reported
// its wall (fuzzing, session 14: fuzz/regressions/core_forward/stale-sort-*).
TEST(ForwardView, EachAnalyseScansItsOwnCloud) {
  Scene walled(0.01f);
  walled.facing_x(kWallX, kY0, kY1, kZ0, kZ1);
  walled.floor(0.5f, kWallX, kY0, kY1, kZ0);
  Scene floor_only(0.01f);  // no wall: the analysis ends right after the fine pass
  floor_only.floor(0.5f, kWallX, kY0, kY1, kZ0);
  Scene second(0.01f);
  second.facing_x(2.0f, -1.0f, 1.0f, kZ0, kZ1, [](float y, float z) { return in_door(y, z); });
  for (const Scene* first : {&walled, &floor_only}) {
  for (const float qd : {0.02f, 0.05f, 0.1f}) {
    ForwardParams tuned;
    ForwardParams untuned;
    untuned.auto_tune = false;
    untuned.self_align = false;  // (alignment would scan the cloud first and hide the fault)
    untuned.scan.qD_m = qd;
    untuned.scan.project_from_origin = true;  // as the tuned passes (the scanner's float mode)
    ForwardView fresh(big());
    ForwardResult want;
    ASSERT_EQ(fresh.analyse(second.view(), untuned, want), Status::kOk);
    ForwardView fv(big());
    ForwardResult r;
    ASSERT_EQ(fv.analyse(first->view(), tuned, r), Status::kOk);
    ASSERT_EQ(fv.analyse(second.view(), untuned, r), Status::kOk);
    EXPECT_EQ(fv.scanner().summary().points_in, second.xyz.size() / 3) << "qD " << qd;
    EXPECT_EQ(r.wall.found, want.wall.found) << "qD " << qd;
    EXPECT_EQ(r.wall.area_m2, want.wall.area_m2) << "qD " << qd;
    EXPECT_EQ(r.wall.level_m, want.wall.level_m) << "qD " << qd;
    EXPECT_EQ(r.door.kind, want.door.kind) << "qD " << qd;
  }
  }
}

TEST(ForwardView, EmptyCloudHasNoWall) {
  Scene s(0.01f);
  ForwardView fv;
  ForwardResult r;
  EXPECT_EQ(fv.analyse(s.view(), ForwardParams{}, r), Status::kOk);
  EXPECT_FALSE(r.wall.found);
  EXPECT_EQ(r.door.kind, DoorKind::kNone);
}

TEST(ForwardView, BadParametersAreRejected) {
  Scene s(0.01f);
  s.facing_x(kWallX, kY0, kY1, kZ0, kZ1);
  ForwardView fv;
  ForwardParams p;
  p.scan.lvlS_m = -1;
  ForwardResult r;
  EXPECT_EQ(fv.analyse(s.view(), p, r), Status::kInvalidArgument);
  // Self-alignment limits outside 0..45 degrees, or NaN.
  for (const float bad : {-1.0f, 46.0f, std::numeric_limits<float>::quiet_NaN()}) {
    for (int which = 0; which < 3; ++which) {
      ForwardParams q;
      (which == 0 ? q.max_yaw_deg : which == 1 ? q.max_pitch_deg : q.max_roll_deg) = bad;
      EXPECT_EQ(fv.analyse(s.view(), q, r), Status::kInvalidArgument) << which << " " << bad;
    }
  }
  ForwardParams off;  // without self-alignment its limits are not read
  off.self_align = false;
  off.max_roll_deg = -1;
  EXPECT_EQ(fv.analyse(s.view(), off, r), Status::kOk);
}

}  // namespace
}  // namespace levelscan
