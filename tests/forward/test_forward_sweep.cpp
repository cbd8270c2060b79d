// The forward view against the scene generator's truth over sweeps of generated scenes: every
// door kind, occluders, 5-25 mm spacing, up to 1 cm range noise, dropouts. Prints the error
// distribution (the numbers in the issue notes come from here) and holds the goals.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <initializer_list>
#include <optional>
#include <utility>
#include <vector>

#include "sweep.hpp"

namespace levelscan {
namespace {

struct Dist {
  std::vector<double> abs_err;
  double signed_sum = 0;
  void add(double e) {
    abs_err.push_back(std::fabs(e));
    signed_sum += e;
  }
  double mean() const { return abs_err.empty() ? 0.0 : signed_sum / static_cast<double>(abs_err.size()); }
  double quantile(double q) {
    std::sort(abs_err.begin(), abs_err.end());
    if (abs_err.empty()) return 0;
    return abs_err[std::min(abs_err.size() - 1, static_cast<std::size_t>(q * static_cast<double>(abs_err.size())))];
  }
  double within(double t) const {
    if (abs_err.empty()) return 1;
    return static_cast<double>(std::count_if(abs_err.begin(), abs_err.end(), [&](double e) { return e <= t; })) /
           static_cast<double>(abs_err.size());
  }
  void print(const char* what) {
    std::printf("%-6s n=%3zu median %.2f%%  p90 %.2f%%  p95 %.2f%%  max %.2f%%  within 0.5%%: %.0f%%  within 1.5%%: %.0f%%  mean %+.3f%%\n",
                what, abs_err.size(), 100 * quantile(0.5), 100 * quantile(0.9), 100 * quantile(0.95),
                100 * quantile(1.0), 100 * within(0.005), 100 * within(0.015), 100 * mean());
  }
};

struct SweepResult {
  Dist wall, door;
  int scenes = 0, kind_errors = 0, false_doors = 0;
};

/// per_seed, when given, adjusts the options for each seed before its scene is drawn.
SweepResult sweep(std::uint64_t first, int count, sim::RandomSceneOptions opt,
                  const std::function<void(std::uint64_t, sim::RandomSceneOptions&)>& per_seed = {}) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  SweepResult r;
  for (int i = 0; i < count; ++i) {
    const std::uint64_t seed = first + static_cast<std::uint64_t>(i);
    if (per_seed) per_seed(seed, opt);
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    ++r.scenes;
    if (!c.kind_ok()) {
      ++r.kind_errors;
      if (c.truth_kind == sim::DoorKind::kNone) ++r.false_doors;
      std::printf("  kind miss: seed %llu truth %s found %s spacing %.1f mm\n",
                  static_cast<unsigned long long>(c.seed), sim::to_string(c.truth_kind),
                  to_string(c.found_kind), 1000 * c.spacing_m);
      continue;
    }
    r.wall.add(c.wall_err());
    if (c.door_true_m2 > 0) r.door.add(c.door_err());
  }
  std::printf("scenes %d, door kind wrong %d, doors where there is none %d\n", r.scenes,
              r.kind_errors, r.false_doors);
  r.wall.print("wall");
  r.door.print("door");
  return r;
}

/// A sweep's usual goals: no door where there is none, at most max_kind_errors wrong kinds, and
/// at least these shares of walls within 0.5% and doors within 1.5%.
void expect_goals(const SweepResult& r, int max_kind_errors, double walls, double doors) {
  EXPECT_EQ(r.false_doors, 0);
  EXPECT_LE(r.kind_errors, max_kind_errors);
  EXPECT_GE(r.wall.within(0.005), walls);
  EXPECT_GE(r.door.within(0.015), doors);
}

/// f(scene, truth, result) for scenes first .. first + count - 1, each generated and analysed
/// with the default parameters (both must succeed).
template <class F>
void for_each_scene(std::uint64_t first, int count, const sim::RandomSceneOptions& opt, F&& f) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (std::uint64_t seed = first; seed < first + static_cast<std::uint64_t>(count); ++seed) {
    sim::RandomScene rs;
    sim::SceneTruth truth;
    ForwardResult r;
    Status analysed = Status::kOk;
    ASSERT_EQ(testing::analyse_scene(fv, seed, opt, ForwardParams{}, rs, truth, r, &analysed), Status::kOk);
    ASSERT_EQ(analysed, Status::kOk) << seed;
    f(rs, truth, r);
  }
}

sim::RandomSceneOptions square_view() {
  sim::RandomSceneOptions opt;
  opt.max_yaw_deg = 0;
  opt.max_pitch_deg = 0;
  return opt;
}

/// Wide rooms (5-8 m walls), narrow ones (1.8-3 m), near walls (1.5-2.5 m) and strongly turned
/// scanners (yaw 15, pitch 8, roll 3 degrees), each from `opt` (the other draws by default).
sim::RandomSceneOptions wide_rooms() {
  sim::RandomSceneOptions opt;
  opt.wall_width_min_m = 5.0;
  opt.wall_width_max_m = 8.0;
  return opt;
}
sim::RandomSceneOptions narrow_rooms(sim::RandomSceneOptions opt = {}) {
  opt.wall_width_min_m = 1.8;
  opt.wall_width_max_m = 3.0;
  return opt;
}
sim::RandomSceneOptions near_walls(sim::RandomSceneOptions opt = {}) {
  opt.wall_distance_min_m = 1.5;
  opt.wall_distance_max_m = 2.5;
  return opt;
}
sim::RandomSceneOptions turned_scanners() {
  sim::RandomSceneOptions opt;
  opt.max_yaw_deg = 15;
  opt.max_pitch_deg = 8;
  opt.max_roll_deg = 3;
  return opt;
}

/// Scenes with a door of this kind only.
sim::RandomSceneOptions only_door(sim::DoorKind kind) {
  sim::RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = kind;
  return opt;
}

/// A square view of a blank wall, nothing in front of it, at this range noise and spacing.
sim::RandomSceneOptions blank_square_view(double noise_m, double spacing_min_m, double spacing_max_m) {
  sim::RandomSceneOptions opt = square_view();
  opt.random_door = false;
  opt.door = sim::DoorKind::kNone;
  opt.occluders_max = 0;
  opt.noise_m = noise_m;
  opt.spacing_min_m = spacing_min_m;
  opt.spacing_max_m = spacing_max_m;
  return opt;
}

TEST(ForwardSweep, AllDoorKindsAtEveryDensity) {
  SweepResult r = sweep(1, 120, square_view());
  EXPECT_EQ(r.false_doors, 0);
  // Flush leaves whose frame gap is narrower than the spacing are found through the gap's
  // broken slits (x86-64: all 120 kinds right); the margins allow for other targets' rounding.
  EXPECT_LE(r.kind_errors, 2);
  // x86-64: walls 96% within 0.5% (max 0.9%), doors 89% within 1.5% (max 3.2%).
  EXPECT_GE(r.wall.within(0.005), 0.93);
  EXPECT_GE(r.wall.within(0.015), 0.99);
  EXPECT_LE(r.wall.quantile(1.0), 0.012);
  EXPECT_GE(r.door.within(0.015), 0.85);
  EXPECT_LE(r.door.quantile(1.0), 0.04);
  EXPECT_LE(r.wall.quantile(0.5), 0.002);
  EXPECT_LE(r.door.quantile(0.5), 0.007);
}

TEST(ForwardSweep, BlankWallsNeverHaveADoor) {
  sim::RandomSceneOptions opt = square_view();
  opt.random_door = false;
  opt.door = sim::DoorKind::kNone;
  opt.occluders_max = 3;  // shadows reach the floor and look like doorways
  SweepResult r = sweep(1000, 40, opt);
  EXPECT_EQ(r.false_doors, 0);
  EXPECT_GE(r.wall.within(0.005), 0.92);  // x86-64: 98%
}

TEST(ForwardSweep, DenseScansAreTighter) {
  sim::RandomSceneOptions opt = square_view();
  opt.spacing_max_m = 0.012;
  SweepResult r = sweep(2000, 40, opt);
  EXPECT_LE(r.kind_errors, 1);
  EXPECT_GE(r.wall.within(0.005), 0.95);  // x86-64: 100%
  EXPECT_GE(r.door.within(0.015), 0.93);  // x86-64: 97%
}

TEST(ForwardSweep, NoisyWallsCutByTheirLevelWindowAreWhole) {
  // 8-10 mm range noise, leaves 5-7 cm behind: the level windows fall off-centre on the wall, which
  // splits it over two of them or shares one with the leaf behind (these scenes read -1.7%,
  // -33%, +6.1% and -4.0% when the wall was the level's plane alone, and the alignment then
  // turned 6143 by 0.7 degrees).
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {6026u, 6069u, 6143u, 6195u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, square_view());
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.01) << seed;  // x86-64: 0.06-0.24%
    EXPECT_LE(std::fabs(c.door_err()), 0.03) << seed;  // x86-64: 0.6-2.0%
  }
}

TEST(ForwardSweep, CornerLinesOfANoisyNearWallAreWhereTheSurfacesMeet) {
  // 10 mm range noise 1.6-2.2 m from a blank wall, square: the wall's box edges lie beyond the
  // floor, ceiling and side walls, and a window about them cut the surfaces' noise on one side
  // (extents 5-16 mm long, walls +0.49% to +0.71% in these six, when the corner lines were that
  // window's mean).
  sim::RandomSceneOptions opt = blank_square_view(0.01, 0.006, 0.01);
  opt.wall_distance_min_m = 1.6;
  opt.wall_distance_max_m = 2.2;
  for_each_scene(7100, 6, opt, [&](const sim::RandomScene& rs, const sim::SceneTruth& truth, const ForwardResult& r) {
    ASSERT_TRUE(r.wall.found);
    std::printf("  width %+.1f mm, height %+.1f mm, wall %+.2f%%\n", 1e3 * (static_cast<double>(r.wall.width_m) - rs.scene.wall_width_m),
                1e3 * (static_cast<double>(r.wall.height_m) - rs.scene.room_height_m),
                100 * (static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2 - 1));
    EXPECT_NEAR(static_cast<double>(r.wall.width_m), rs.scene.wall_width_m, 0.005);    // x86-64: within 2.8 mm
    EXPECT_NEAR(static_cast<double>(r.wall.height_m), rs.scene.room_height_m, 0.005);  // x86-64: within 2.6 mm
    EXPECT_NEAR(static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2, 1.0, 0.003);  // x86-64: within 0.04%
  });
}

TEST(ForwardSweep, ClippedSidesCountTheirPixelsShareUpToTheCornerLine) {
  // Blank walls at 20-25 mm spacing, no noise: 7-8 mm pixels, clipped at four corner lines. Whole
  // pixels alone put each side up to half a pixel off (these twelve read -0.19% to +0.01%).
  const sim::RandomSceneOptions opt = blank_square_view(0.0, 0.02, 0.025);
  double lo = 1, hi = -1;
  for_each_scene(7200, 12, opt, [&](const sim::RandomScene&, const sim::SceneTruth& truth, const ForwardResult& r) {
    ASSERT_TRUE(r.wall.found);
    const double e = static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2 - 1;
    lo = std::min(lo, e);
    hi = std::max(hi, e);
  });
  std::printf("  walls %+.3f%% .. %+.3f%%\n", 100 * lo, 100 * hi);
  EXPECT_GE(lo, -0.001);      // x86-64: -0.074%
  EXPECT_LE(hi, 0.001);       // x86-64: -0.034%
  EXPECT_LE(hi - lo, 0.0008);  // x86-64: 0.041 points
}

TEST(ForwardSweep, AShallowRecessDoesNotTurnTheAlignment) {
  // A leaf 5.8 cm behind the wall, no noise: turned by 1.5 degrees the wall and the leaf share a
  // coarse level and make a larger plane than the wall alone, and the search stops there; the
  // refinement must come back to the square view (it stayed at -1.2 degrees of yaw).
  const sim::RandomScene rs = sim::draw_scene(5014, square_view());
  std::vector<float> xyz;
  sim::SceneTruth truth;
  ASSERT_EQ(sim::generate(rs.scene, rs.scanner, 5014, xyz, truth), Status::kOk);
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  ForwardResult r;
  ASSERT_EQ(fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), ForwardParams{}, r), Status::kOk);
  EXPECT_LE(std::fabs(r.yaw_deg), 0.05f);
  EXPECT_LE(std::fabs(r.pitch_deg), 0.05f);
  EXPECT_LE(std::fabs(static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2 - 1), 0.005);
}

TEST(ForwardSweep, FlushLeavesJoinedToTheWallAreSplitByTheirDepth) {
  // Leaves 0.25-1.9 cm behind the wall at 14-25 mm spacing, their frame gap hidden on a side
  // (no ray through it) or a level window cut through the leaf: the leaf was in the wall's mask
  // (wall +16..32%), the door missed or only a part of it found (-26%). Found by their depth
  // behind the wall's fitted plane, they leave the wall.
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  sim::RandomSceneOptions turned;
  turned.max_yaw_deg = 10;
  turned.max_pitch_deg = 5;
  const struct {
    std::uint64_t seed;
    bool square;
  } cases[] = {{6120, true},  {7026, true},  {3011, false}, {6238, false}, {6256, false},
               {7319, false}, {7329, false}, {7353, false}, {7356, false}};
  for (const auto& k : cases) {
    const testing::SweepCase c = testing::run_case(fv, k.seed, k.square ? square_view() : turned);
    EXPECT_TRUE(c.kind_ok()) << k.seed;
    EXPECT_EQ(c.truth_kind, sim::DoorKind::kLeafFlush) << k.seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.01) << k.seed;  // x86-64: 0.04-0.55%
    EXPECT_LE(std::fabs(c.door_err()), 0.04) << k.seed;  // x86-64: 0.0-2.6%
  }
}

TEST(ForwardSweep, AWallShadowedBelowTheRoomBehindItsDoorwayIsStillTheWall) {
  // Two boxes shadow the wall down to 3.1 m2; the back room's wall seen through the doorway made
  // a larger plane (3.66 m2), taken for the wall: no door (wall +18%).
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  const testing::SweepCase c = testing::run_case(fv, 7069, square_view());
  EXPECT_EQ(c.truth_kind, sim::DoorKind::kOpening);
  EXPECT_TRUE(c.kind_ok());
  EXPECT_LE(std::fabs(c.wall_err()), 0.015);  // x86-64: 0.99%
  EXPECT_LE(std::fabs(c.door_err()), 0.03);   // x86-64: 1.5%
}

TEST(ForwardSweep, AWallCutInTwoByAShadowFromFloorToCeilingIsWhole) {
  // Wide rooms (5-8 m walls), 20186 and 20346: a box near the scanner shadows the wall from the
  // floor to the ceiling, and the piece beside it, a plane of its own at the wall's level, touched
  // none of the wall plane's pixels; the wall's mask dropped it (wall -39% and -16%).
  const sim::RandomSceneOptions opt = wide_rooms();
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {20186u, 20346u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    std::printf("seed %llu: wall %+.2f%%, door %+.2f%%\n", static_cast<unsigned long long>(seed), 100 * c.wall_err(),
                100 * c.door_err());
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.01) << seed;  // x86-64: +0.37%, +0.67%
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;
  }
}

TEST(ForwardSweep, ARecessedLeafInThePieceAShadowCutsOffIsTheDoor) {
  // A box near the scanner shadows the wall from the floor to the ceiling, and the recessed
  // leaf stands in the smaller piece: a leaf had to lie within the body's box (the larger
  // piece), so there was no door. It must lie within the box of all the wall's parts now. A part
  // of the wall's own level, or a plane at about its depth, beside the body is still wall: taken
  // for leaves with that box, they made doors of wall pieces in 60138 and 85034 (below).
  sim::RandomSceneOptions uneven;
  uneven.max_tilt_per_pan_step = 2.0;
  const sim::RandomSceneOptions wide = wide_rooms();
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const auto& [seed, opt] : {std::pair<std::uint64_t, sim::RandomSceneOptions>{83182, uneven}, {88055, wide}}) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    std::printf("seed %llu: wall %+.2f%%, door %+.2f%%\n", static_cast<unsigned long long>(seed), 100 * c.wall_err(),
                100 * c.door_err());
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kLeafRecessed) << seed;
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;  // x86-64: -0.01%, +0.02%
    // x86-64: +2.3% and +0.7%: the reveal's strips are cleared from the body alone, and the
    // corner lines are looked for along the wall plane's box.
    EXPECT_LE(std::fabs(c.wall_err()), 0.03) << seed;
  }
  sim::RandomSceneOptions blank_boxed, far;
  blank_boxed.random_door = false;
  blank_boxed.door = sim::DoorKind::kNone;
  blank_boxed.occluders_min = 2;
  blank_boxed.occluders_max = 4;
  far.wall_distance_min_m = 5.0;
  far.wall_distance_max_m = 8.0;
  for (const auto& [seed, opt] : {std::pair<std::uint64_t, sim::RandomSceneOptions>{60138, blank_boxed}, {85034, far}}) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kNone) << seed;
    EXPECT_TRUE(c.kind_ok()) << seed;  // no door
  }
}

/// Scenes whose boxes (at least min_boxes) may stand in front of the door.
sim::RandomSceneOptions boxes_before_the_door(int min_boxes = 0) {
  sim::RandomSceneOptions opt;
  opt.occluders_may_shadow_door = true;
  opt.occluders_min = min_boxes;
  return opt;
}

/// f(case, truth, result) for each seed's scene of boxes_before_the_door(min_boxes), its errors
/// and what of the door is seen and hidden printed first.
template <class F>
void for_each_boxed_door(std::initializer_list<std::uint64_t> seeds, F&& f, int min_boxes = 0) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : seeds) {
    sim::RandomScene rs;
    sim::SceneTruth truth;
    ForwardResult r;
    ASSERT_EQ(testing::analyse_scene(fv, seed, boxes_before_the_door(min_boxes), ForwardParams{}, rs, truth, r),
              Status::kOk);
    const testing::SweepCase c = testing::case_of(seed, rs, truth, r);
    std::printf("seed %llu: wall %+.2f%%, door %+.2f%%, seen + hidden %.3f + %.3f m2 of %.3f m2, height %.3f m\n",
                static_cast<unsigned long long>(seed), 100 * c.wall_err(), 100 * c.door_err(),
                static_cast<double>(r.door.area_m2), static_cast<double>(r.door.hidden_m2),
                truth.door_full_area_m2, static_cast<double>(r.door.height_m));
    f(c, truth, r);
  }
}

TEST(ForwardSweep, FlushLeavesWhoseLowerPartABoxHidesAreDoors) {
  // A box in front of the door hides the leaf's lower part, so its visible part, ringed by the
  // frame gap, ends above the floor. It was no door and counted as wall (walls +4.7% to +19%;
  // 50020 an opening). It stands on the floor behind the box: a leaf, with the area the scan
  // sees and its height down to the floor.
  for_each_boxed_door({50020, 50037, 50095, 50099, 50101, 50186, 50260, 50356, 50464, 50498},
                      [](const testing::SweepCase& c, const sim::SceneTruth& truth, const ForwardResult& r) {
    const std::uint64_t seed = c.seed;
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kLeafFlush) << seed;
    EXPECT_LT(truth.door_visible_area_m2, 0.8 * truth.door_full_area_m2) << seed;  // really hidden
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;  // x86-64: -0.23% to +0.20%
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;  // x86-64: -1.38% to +0.63%
    // Its height reaches the floor behind the box, within a few spacings of the leaf's, and what
    // it sees and what is hidden below make up the leaf.
    EXPECT_NEAR(r.door.height_m, truth.door_height_m, 0.1) << seed;
    EXPECT_NEAR(r.door.area_m2 + r.door.hidden_m2, truth.door_full_area_m2, 0.05 * truth.door_full_area_m2) << seed;
  });
}

TEST(ForwardSweep, FlushLeavesABoxHidesAtTheSideOrInTheMiddleAreDoors) {
  // Less than the least door width shows of the first three, between the frame gap and a box's
  // shadow; of the last two, an L along a jamb and the lintel fills a fifth of their box. The
  // part was no door and counted as wall (walls +14%, +18%, +9.0%, +5.5%, +7.3%).
  for_each_boxed_door({50220, 50447, 50512, 50162, 50542},
                      [](const testing::SweepCase& c, const sim::SceneTruth&, const ForwardResult&) {
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kLeafFlush) << c.seed;
    EXPECT_TRUE(c.kind_ok()) << c.seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << c.seed;  // x86-64: -0.26% to +0.12%
    EXPECT_LE(std::fabs(c.door_err()), 0.02) << c.seed;   // x86-64: -1.79% to +0.32%
  });
}

/// An opening that closer objects really hide in part (less than max_seen of it shows), found.
void expect_hidden_opening(const testing::SweepCase& c, const sim::SceneTruth& truth, double max_seen) {
  ASSERT_EQ(c.truth_kind, sim::DoorKind::kOpening) << c.seed;
  EXPECT_LT(truth.door_visible_area_m2, max_seen * truth.door_full_area_m2) << c.seed;
  EXPECT_TRUE(c.kind_ok()) << c.seed;
}

TEST(ForwardSweep, OpeningsABoxPartlyShadowsCountWhatTheScanSees) {
  // Up to DoorLimits::max_shadowed of an opening may be shadowed; its hole counted the shadow
  // too (doors +14% to +42%). Now the pixels the box's own sample cells cover at the wall's
  // level are hidden_m2, not area_m2.
  for_each_boxed_door({50019, 50143, 50163, 50305, 50313, 50331, 50401, 50543},
                      [](const testing::SweepCase& c, const sim::SceneTruth& truth, const ForwardResult& r) {
    const std::uint64_t seed = c.seed;
    expect_hidden_opening(c, truth, 0.95);
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;  // x86-64: -0.07% to +0.94%
    EXPECT_NEAR(r.door.area_m2 + r.door.hidden_m2, truth.door_full_area_m2, 0.05 * truth.door_full_area_m2) << seed;
  });
}

TEST(ForwardSweep, OpeningsABoxHidesAtTheSideAreOpenings) {
  // More than max_shadowed of the notch is hidden, by a box's shadow beside the doorway and up
  // to its top: it was taken for a shadow (no door). What shows is seen through from the floor
  // to the lintel, over at least half a door's least width, and the rays through it meet the
  // room beyond: a doorway, with the area the scan sees.
  for_each_boxed_door({112043, 112052, 112075, 112112, 112166, 112193, 112304, 112396},
                      [](const testing::SweepCase& c, const sim::SceneTruth& truth, const ForwardResult& r) {
    const std::uint64_t seed = c.seed;
    expect_hidden_opening(c, truth, 0.9);
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;  // x86-64: -0.22% to +0.27%
    // x86-64: -2.2% to +5.4%; the shadow's edge lies within half a spacing of the truth along
    // the whole height, and as little as 0.38 m of width shows.
    EXPECT_LE(std::fabs(c.door_err()), 0.06) << seed;
    EXPECT_NEAR(r.door.height_m, truth.door_height_m, 0.05) << seed;
    EXPECT_LE(r.door.width_m, truth.door_width_m + 0.05) << seed;  // the part that shows
  }, 1);
}

TEST(ForwardSweep, AWindowOverABoxsShadowIsNoDoorway) {
  // A window whose sill and the wall below it a box's shadow hides (and, in 109081, the box's
  // side near the wall) leaves a hole from the floor up to the window's top, partly shadowed.
  // The rays through its lower part meet the box or nothing beyond the wall: no doorway.
  // 121258 was an opening before (1.76 m2).
  sim::RandomSceneOptions opt = only_door(sim::DoorKind::kNone);
  opt.windows_min = 1;
  opt.windows_max = 3;
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {121258u, 109081u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    EXPECT_EQ(c.found_kind, DoorKind::kNone) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;  // x86-64: +0.35%, -0.05%
  }
  // And no doorway in door-less rooms whose boxes shadow the wall anywhere.
  sim::RandomSceneOptions boxed = boxes_before_the_door(1);
  boxed.random_door = false;
  boxed.door = sim::DoorKind::kNone;
  EXPECT_EQ(sweep(120000, 100, boxed).false_doors, 0);
}

TEST(ForwardSweep, RecessedLeavesWhoseLowerPartABoxHidesAreNoDoor) {
  // A plane behind the wall whose foot a box hides looks just like a niche or a window's back
  // above a box (ANicheAboveABoxIsNoDoor): no door, and the wall is right all the same.
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {50018u, 50149u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, boxes_before_the_door());
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kLeafRecessed) << seed;
    EXPECT_GT(c.door_true_m2, 0.5) << seed;
    EXPECT_EQ(c.found_kind, DoorKind::kNone) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;  // x86-64: +0.18%, +0.31%
  }
}

TEST(ForwardSweep, SelfAlignmentKeepsTheSquareViewsAccuracy) {
  // Up to 10 degrees of yaw and 5 of pitch: unaligned, the wall smears over several levels.
  sim::RandomSceneOptions opt;
  opt.max_yaw_deg = 10;
  opt.max_pitch_deg = 5;
  int angle_ok = 0, level = 0, n = 0;
  for_each_scene(3000, 40, opt, [&](const sim::RandomScene& rs, const sim::SceneTruth&, const ForwardResult& r) {
    // The correction undoes the misalignment: yaw alike, pitch opposite (the scene's pitch
    // looks up; the correction turns the cloud down).
    const bool ok = std::fabs(static_cast<double>(r.yaw_deg) - rs.scanner.yaw_deg) < 0.2 &&
                    std::fabs(static_cast<double>(r.pitch_deg) + rs.scanner.pitch_deg) < 0.2;
    angle_ok += ok ? 1 : 0;
    level += r.roll_deg == 0.0f ? 1 : 0;  // no roll in these scenes: none corrected
    ++n;
  });
  std::printf("alignment within 0.2 deg: %d of %d, roll left alone: %d\n", angle_ok, n, level);
  EXPECT_GE(angle_ok, n * 9 / 10);
  EXPECT_EQ(level, n);
  SweepResult r = sweep(3000, 40, opt);
  expect_goals(r, 1, 0.92, 0.9);  // x86-64: no kind wrong, walls and doors 100%
}

TEST(ForwardSweep, UnevenScanGridsKeepTheAccuracy) {
  // Rows up to three times further apart than columns, or closer, both spacings in 5-25 mm:
  // square sample cells of the mean step would leave gaps between the rows (or columns).
  sim::RandomSceneOptions opt;
  opt.max_tilt_per_pan_step = 3.0;
  int ratio_ok = 0, n = 0;
  for_each_scene(4000, 40, opt, [&](const sim::RandomScene& rs, const sim::SceneTruth&, const ForwardResult& r) {
    const double truth = rs.scanner.tilt_per_pan_step, found = static_cast<double>(r.tilt_per_pan_step);
    // Within 10% of square counts as square (the mean step's cells then close the gaps).
    const bool ok = std::fabs(found / truth - 1.0) <= 0.03 || (found == 1.0 && truth < 1.12 && truth > 1.0 / 1.12);
    if (!ok) std::printf("  seed %d: tilt/pan step %.3f found %.3f\n", 4000 + n, truth, found);
    ratio_ok += ok ? 1 : 0;
    ++n;
  });
  EXPECT_EQ(ratio_ok, n);
  SweepResult r = sweep(4000, 40, opt);
  expect_goals(r, 1, 0.92, 0.9);
}

TEST(ForwardSweep, JitteredScanGridsKeepTheAccuracy) {
  // Encoder jitter: each ray up to 0.3 of a step off its grid position, both axes. The sample
  // cells then overlap on one side and leave cracks on the other, which the close fills.
  sim::RandomSceneOptions opt;
  opt.angle_jitter = 0.3;
  SweepResult r = sweep(5000, 40, opt);
  // x86-64: no kind wrong, walls 100% (the exact grid: 95%), doors 97% (93%)
  expect_goals(r, 1, 0.92, 0.89);
}

TEST(ForwardSweep, GridsJitteredByHalfAStepGetCellsThatTileTheWall) {
  // Each ray anywhere in its cell: the cells cover 0.75 of the wall's share and are scaled by
  // about 1.12 (unscaled, walls came out 0.3% small on average).
  sim::RandomSceneOptions opt;
  opt.angle_jitter = 0.5;
  SweepResult r = sweep(6000, 40, opt);
  // x86-64: no kind wrong, walls 98% (cells unscaled: 85%), doors 100% (unscaled: 97%)
  expect_goals(r, 1, 0.9, 0.9);
  EXPECT_LE(r.wall.quantile(0.5), 0.0015);  // x86-64: 0.11% (unscaled: 0.27%)
}

TEST(ForwardSweep, SamplesInRandomDirectionsGetCellsThatCoverTheWall) {
  // Rays in random directions, as many as the grid's: the cells cover 1 - 1/e of the wall's
  // share and are scaled by about 1.8, which overshoot every outline; the rays that missed the
  // wall trim them back (trim_by_rays). A flush leaf's frame gap is not sampled evenly enough to
  // be told from the wall at every spacing.
  sim::RandomSceneOptions opt;
  opt.random_directions = true;
  SweepResult r = sweep(7000, 40, opt);
  // x86-64: no kind wrong, walls 98% (untrimmed, the door's outline corrected: 90%; unscaled:
  // 0%), doors 97% (untrimmed 91%, unscaled 30%)
  expect_goals(r, 1, 0.9, 0.88);
  EXPECT_LE(r.wall.quantile(0.5), 0.0015);  // x86-64: 0.10% (untrimmed 0.20%, unscaled 13%)
}

TEST(ForwardSweep, RaysThatMissTheWallTrimScaledCellsAtEveryOutline) {
  // Windows and boxes before the wall, sampled in random directions: the scaled cells overshoot
  // into each window and each box's shadow (no door-outline correction reaches those), and the
  // rays through a window (onto a wall 0.8 m beyond it) or onto a box take the overshoot back.
  // (A window onto the open sky returns no rays: its overshoot stays.)
  sim::RandomSceneOptions opt;
  opt.random_directions = true;
  opt.windows_min = 1;
  opt.windows_max = 3;
  opt.window_back_m = 0.8;
  opt.occluders_min = 1;
  opt.occluders_max = 3;
  SweepResult r = sweep(7100, 40, opt);
  // x86-64: no kind wrong, walls 95% (untrimmed: 35%), doors 100% (90%), the walls' mean error
  // -0.06% (untrimmed: +0.72%)
  expect_goals(r, 2, 0.85, 0.85);
  // (the rays onto the boxes alone: the mean error went to +0.2% without them)
  EXPECT_LE(std::fabs(r.wall.mean()), 0.001);
}

TEST(ForwardSweep, ADoorOutlineWithNothingBehindItIsCorrectedInstead) {
  // Flush leaves and doorways in random directions with no room behind the wall (dark, or out of
  // range): no ray passes the frame gap or the doorway, nothing trims the cells overshooting
  // them, and the door's outline is corrected for the cells' scale as without a trim.
  sim::RandomSceneOptions opt;
  opt.random_directions = true;
  opt.random_door = false;
  opt.back_room_depth_m = 0.0;
  SweepResult r = sweep(7200, 40, opt, [](std::uint64_t seed, sim::RandomSceneOptions& o) {
    o.door = seed % 2 == 0 ? sim::DoorKind::kLeafFlush : sim::DoorKind::kOpening;
  });
  // x86-64: no kind wrong, walls 92% (no correction: 52%), doors 92% (15%: flush leaves 2-5%
  // large, doorways 2% small)
  expect_goals(r, 3, 0.8, 0.7);
  EXPECT_LE(std::fabs(r.door.mean()), 0.01);
}

/// A depth camera up to +-65 x +-50 degrees wide before near, wide walls (1.5-2.5 m, 4-7 m).
sim::RandomSceneOptions wide_depth_camera() {
  sim::RandomSceneOptions opt = near_walls();
  opt.projection = sim::Projection::kPinhole;
  opt.pinhole_max_pan_deg = 65;
  opt.pinhole_max_tilt_deg = 50;
  opt.wall_width_min_m = 4;
  opt.wall_width_max_m = 7;
  return opt;
}

TEST(ForwardSweep, WideDepthCamerasGetAPinholesCells) {
  // A pinhole's rays are even in y/x and z/x, so its samples are even on a wall that faces it.
  // Pan/tilt cells of the same total area are half that at the centre and twice it at +-60
  // degrees: the wall broke up (walls within 0.5% 87%, 9 of 200 door kinds wrong). The rows,
  // even in z/x but not in tilt, tell the grid.
  SweepResult r = sweep(8000, 40, wide_depth_camera());
  // x86-64: no kind wrong, walls 100%, doors 97%
  expect_goals(r, 1, 0.92, 0.9);
  int pinhole = 0;
  for_each_scene(8000, 10, wide_depth_camera(), [&](const sim::RandomScene&, const sim::SceneTruth&, const ForwardResult& f) {
    pinhole += f.used.cells == CellModel::kPinhole ? 1 : 0;
  });
  EXPECT_EQ(pinhole, 10);
  // Pan/tilt grids and lidar rings (rows 1.5x further apart than columns, or the other way)
  // keep the pan/tilt cells, and so do rays in random directions (rows neither way); a narrow
  // depth camera (+-20 x +-15 degrees) is told too.
  sim::RandomSceneOptions uneven, random, narrow_camera;
  uneven.max_tilt_per_pan_step = 1.5;
  random.random_directions = true;
  narrow_camera.projection = sim::Projection::kPinhole;
  narrow_camera.pinhole_max_pan_deg = 20;
  narrow_camera.pinhole_max_tilt_deg = 15;
  for (const sim::RandomSceneOptions& opt : {sim::RandomSceneOptions{}, uneven, random, narrow_camera}) {
    const CellModel expected = opt.projection == sim::Projection::kPinhole ? CellModel::kPinhole : CellModel::kPanTilt;
    for_each_scene(8100, 5, opt, [&](const sim::RandomScene& rs, const sim::SceneTruth&, const ForwardResult& f) {
      EXPECT_EQ(f.used.cells, expected) << sim::to_string(rs.scanner.projection) << " " << rs.scanner.tilt_per_pan_step;
    });
  }
}

TEST(ForwardSweep, GridsRolledAgainstALevelledCloudGetTurnedCells) {
  // A scanner rolled 10-40 degrees about its forward axis whose cloud was levelled afterwards
  // (an IMU's attitude, say): its grid's rows and columns run at the roll on the wall, and cells
  // along the axes overlap them and leave gaps (they tiled 0.84-0.90 at 30-40 degrees; in the
  // helper's rolled scans walls came out 1-2% small and a flush leaf was missed). The tiling
  // probe's points give the grid's roll, and the cells turn with it.
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  SweepResult r;
  int roll_ok = 0;
  for (std::uint64_t seed = 8200; seed < 8230; ++seed) {
    sim::RandomSceneOptions opt;
    const double roll_deg = (seed % 2 == 0 ? 1.0 : -1.0) * (10.0 + static_cast<double>(seed * 7 % 31));
    opt.roll_deg = roll_deg;
    const sim::RandomScene rs = sim::draw_scene(seed, opt);
    std::vector<float> xyz;
    sim::SceneTruth truth;
    ASSERT_EQ(sim::generate(rs.scene, rs.scanner, seed, xyz, truth), Status::kOk);
    // Levelled: turned by the roll about X (the yaw and pitch stay for the self-alignment).
    const Eigen::Matrix3f level = Eigen::AngleAxisf(static_cast<float>(roll_deg * 3.14159265358979 / 180.0),
                                                    Eigen::Vector3f::UnitX()).toRotationMatrix();
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
      const Eigen::Vector3f p = level * Eigen::Vector3f(xyz[i], xyz[i + 1], xyz[i + 2]);
      xyz[i] = p.x();
      xyz[i + 1] = p.y();
      xyz[i + 2] = p.z();
    }
    ForwardResult f;
    ASSERT_EQ(fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), ForwardParams{}, f), Status::kOk);
    const double turned_deg = static_cast<double>(f.used.cell_roll_rad) * 180.0 / 3.14159265358979;
    if (std::fabs(turned_deg - roll_deg) < 5.0) {  // (off the axis a pan/tilt grid's rows curve)
      ++roll_ok;
    } else {
      std::printf("  seed %llu roll %.1f deg, cells turned %.1f (tiling %.3f)\n", static_cast<unsigned long long>(seed), roll_deg,
                  turned_deg, static_cast<double>(f.cell_tiling));
    }
    const testing::SweepCase c = testing::case_of(seed, rs, truth, f);
    ++r.scenes;
    if (!c.kind_ok()) {
      ++r.kind_errors;
      r.false_doors += c.truth_kind == sim::DoorKind::kNone ? 1 : 0;
      continue;
    }
    r.wall.add(c.wall_err());
    if (c.door_true_m2 > 0) r.door.add(c.door_err());
  }
  r.wall.print("wall");
  r.door.print("door");
  std::printf("cells turned within 5 deg of the roll: %d of %d\n", roll_ok, r.scenes);
  EXPECT_GE(roll_ok, r.scenes - 1);  // x86-64: all, 28 within 1.5 deg
  // x86-64: no kind wrong, walls 97%, doors 95% (cells along the axes: 100%, 100% here; of 200
  // such scenes, 160000+, walls 195 -> 196 of 197 and doors 146 -> 148 of 152)
  expect_goals(r, 1, 0.9, 0.9);
}

/// Near walls (1.5-2.5 m) seen through a +-45 x +-35 degree field of view, which cuts most of
/// them: scene `seed` generated and analysed (the result in `r`).
testing::SweepCase near_scene_cut_by_the_view(ForwardView& fv, std::uint64_t seed, sim::Projection projection,
                                              ForwardResult& r) {
  sim::RandomSceneOptions opt = near_walls();
  opt.projection = projection;
  sim::RandomScene rs = sim::draw_scene(seed, opt);
  rs.scanner.pan_min_deg = std::max(rs.scanner.pan_min_deg, -45.0);  // (a pinhole's already are)
  rs.scanner.pan_max_deg = std::min(rs.scanner.pan_max_deg, 45.0);
  rs.scanner.tilt_min_deg = std::max(rs.scanner.tilt_min_deg, -35.0);
  rs.scanner.tilt_max_deg = std::min(rs.scanner.tilt_max_deg, 35.0);
  sim::SceneTruth truth;
  std::vector<float> xyz;
  EXPECT_EQ(sim::generate(rs.scene, rs.scanner, seed, xyz, truth), Status::kOk);
  EXPECT_EQ(fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), ForwardParams{}, r), Status::kOk);
  return testing::case_of(seed, rs, truth, r);
}

TEST(ForwardSweep, WallsCutByTheFieldOfViewEndAtTheOutermostRays) {
  // The cells of the outermost rays reach half a step past them, where the scan covers nothing:
  // before the clip at the field of view about 40% of these walls were within 0.5%, all too
  // large.
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const sim::Projection projection : {sim::Projection::kPanTilt, sim::Projection::kPinhole}) {
    Dist wall;
    int cut = 0;
    for (std::uint64_t seed = 6000; seed < 6040; ++seed) {
      ForwardResult r;
      const testing::SweepCase c = near_scene_cut_by_the_view(fv, seed, projection, r);
      if (!c.kind_ok()) continue;  // (a door the view cuts can be missed: not this test's)
      cut += r.fov_clipped_px > 0 ? 1 : 0;
      wall.add(c.wall_err());
    }
    std::printf("%s: %d walls cut\n", sim::to_string(projection), cut);
    wall.print("wall");
    EXPECT_GE(cut, 30);
    EXPECT_GE(wall.within(0.005), 0.7);     // x86-64: 80% both (without the clip: 42%, 28%)
    EXPECT_LE(wall.quantile(0.5), 0.003);  // x86-64: 0.18%, 0.15% (without: 0.75%, 0.99%)
  }
}

TEST(ForwardSweep, AnOpeningTheViewCutsAtItsSideIsAnOpening) {
  // Doorways at the view's edge: the wall beside them is out of view, so the hole is open to the
  // side of the wall's image. It is still a doorway when the wall goes on past the view there
  // (the pixels beyond its lintel are outside the view); before, no door was found.
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {20047u, 20081u, 20204u}) {
    ForwardResult r;
    const testing::SweepCase c = near_scene_cut_by_the_view(fv, seed, sim::Projection::kPanTilt, r);
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kOpening) << seed;
    std::printf("seed %llu: door %+.2f%%\n", static_cast<unsigned long long>(seed), 100 * c.door_err());
    EXPECT_EQ(c.found_kind, DoorKind::kOpening) << seed;
    EXPECT_LE(std::fabs(c.door_err()), 0.06) << seed;  // x86-64: +0.43%, -3.6%, +4.0%
  }
}

TEST(ForwardSweep, UnalignedViewsNeedTheAlignment) {
  // The same turned scenes without self-alignment lose much of the wall: the test above is
  // not vacuous.
  sim::RandomSceneOptions opt;
  opt.max_yaw_deg = 10;
  opt.max_pitch_deg = 5;
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  ForwardParams off;
  off.self_align = false;
  int bad = 0;
  for (std::uint64_t seed = 3000; seed < 3010; ++seed) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt, off);
    bad += std::fabs(c.wall_err()) > 0.05 ? 1 : 0;
  }
  EXPECT_GE(bad, 5);
}

TEST(ForwardSweep, StronglyTurnedScannersAreStillAligned) {
  // Up to 15 degrees of yaw, 8 of pitch and 3 of roll: beyond a first step of 4 degrees, within
  // the default limits of 20 and 10.
  const sim::RandomSceneOptions opt = turned_scanners();
  // With roll, yaw and pitch depend on the order of the rotations: compare the wall's normal
  // instead, which the found rotation turns onto +X.
  int normal_ok = 0, n = 0;
  for_each_scene(3200, 40, opt, [&](const sim::RandomScene&, const sim::SceneTruth& truth, const ForwardResult& r) {
    const Eigen::Vector3d found = (forward_rotation(r).transpose() * Eigen::Vector3f::UnitX()).cast<double>();
    const double cos_angle = std::clamp(found.dot(truth.wall_normal_sensor.normalized()), -1.0, 1.0);
    normal_ok += std::acos(cos_angle) < 0.3 * 3.14159265358979 / 180.0 ? 1 : 0;
    ++n;
  });
  std::printf("wall normal within 0.3 deg: %d of %d\n", normal_ok, n);
  // Every one. 3202's search ends 6 degrees off in yaw (a local optimum), and the fits that refine
  // it take four to reach the wall's normal (two stopped 3 degrees short); the fits from the
  // square view now reach it without the search.
  EXPECT_EQ(normal_ok, n);
  SweepResult r = sweep(3200, 40, opt);
  expect_goals(r, 1, 0.9, 0.9);
}

// A scanner rolled by the limit itself: the fits land within a few hundredths of a degree of it,
// on either side, and one just beyond is kept (kRollLimitMargin_deg). Fuzzing (session 14) found
// a roll of 8.0066 deg under a limit of 8, which the fuzz invariant had held to the limit alone.
TEST(ForwardSweep, ARollAtTheLimitIsCorrectedUpToTheMargin) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  sim::RandomSceneOptions opt = square_view();
  const ForwardParams params;  // max_roll_deg 8
  int beyond = 0;
  for (std::uint64_t seed = 3400; seed < 3406; ++seed) {
    for (const double roll : {-8.0, 8.0}) {
      sim::RandomScene rs = sim::draw_scene(seed, opt);
      rs.scanner.roll_deg = roll;
      std::vector<float> xyz;
      sim::SceneTruth truth;
      ASSERT_EQ(sim::generate(rs.scene, rs.scanner, seed, xyz, truth), Status::kOk);
      ForwardResult r;
      ASSERT_EQ(fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), params, r), Status::kOk);
      EXPECT_NEAR(r.roll_deg, roll, 0.05) << seed;
      EXPECT_LE(std::fabs(r.roll_deg), params.max_roll_deg + kRollLimitMargin_deg) << seed;
      beyond += std::fabs(r.roll_deg) > params.max_roll_deg ? 1 : 0;
    }
  }
  std::printf("rolls found beyond the 8 deg limit: %d of 12\n", beyond);
}

TEST(ForwardSweep, FitsFromTheSquareViewSpareTheSearch) {
  // A scanner square to the wall: the fits from the square view's largest plane settle at once
  // (two scans along X, one along Z for the roll), where the search alone ran 13.
  int square_few = 0, n_square = 0;
  for_each_scene(1, 20, square_view(), [&](const sim::RandomScene&, const sim::SceneTruth&, const ForwardResult& r) {
    square_few += r.align_scans <= 3 && std::fabs(r.yaw_deg) < 0.2f && std::fabs(r.pitch_deg) < 0.2f ? 1 : 0;
    ++n_square;
  });
  EXPECT_EQ(square_few, n_square);  // x86-64: 2 scans in 19, 3 in 1
  // Up to 15 degrees of yaw and 8 of pitch: the fits turn the view onto the wall in a few scans
  // too (the search took 20 or more), and the scenes where they do not settle tightly fall back
  // to it (StronglyTurnedScannersAreStillAligned checks the normals of the same scenes).
  const sim::RandomSceneOptions opt = turned_scanners();
  int turned_few = 0, n_turned = 0;
  for_each_scene(3200, 20, opt, [&](const sim::RandomScene&, const sim::SceneTruth&, const ForwardResult& r) {
    turned_few += r.align_scans <= 10 ? 1 : 0;
    ++n_turned;
  });
  std::printf("square views in 3 scans: %d of %d, turned ones in 10: %d of %d\n", square_few, n_square, turned_few,
              n_turned);
  EXPECT_GE(turned_few, n_turned * 3 / 4);  // x86-64: 18 in 4-8 scans, 2 searched (19, 30)
}

TEST(ForwardSweep, AWallFitHeldOnABandFindsTheWallByItsDensestLayer) {
  // Default options, each with a recessed leaf. 4024: yaw 2.3, pitch 1.3, a leaf 7.4 cm behind a
  // 5 m2 wall, 9 mm range noise; the search ended at yaw 1.5, pitch 0.5 and every fit from there
  // settled on a band of the turned wall (robust sigma 25 mm) and took it for square: wall -15%,
  // door -37%. 4179: 1 mm noise, the fits settled 1.9 deg off in pitch (sigma 16 mm): the leaf
  // came out as an opening.
  int ok = 0, n = 0;
  for (const std::uint64_t seed : {4024u, 4179u}) {
    for_each_scene(seed, 1, sim::RandomSceneOptions{}, [&](const sim::RandomScene& rs, const sim::SceneTruth& truth, const ForwardResult& r) {
      const bool angles = std::fabs(static_cast<double>(r.yaw_deg) - rs.scanner.yaw_deg) < 0.2 &&
                          std::fabs(static_cast<double>(r.pitch_deg) + rs.scanner.pitch_deg) < 0.2;
      const bool wall = std::fabs(static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2 - 1.0) < 0.01;
      const bool door = r.door.kind == DoorKind::kLeaf &&
                        std::fabs(static_cast<double>(r.door.area_m2) / truth.door_visible_area_m2 - 1.0) < 0.015;
      EXPECT_TRUE(angles && wall && door) << seed << ": yaw " << r.yaw_deg << " pitch " << r.pitch_deg << " wall "
                                          << r.wall.area_m2 << " door " << r.door.area_m2;
      ok += angles && wall && door ? 1 : 0;
      ++n;
    });
  }
  EXPECT_EQ(ok, n);
}

TEST(ForwardSweep, PixelsAsFineAsTheCapacityAllowsKeepAFlushLeafsFrameGap) {
  // 9262 (yaw 15, pitch 8, roll 3 options): a flush leaf in an 11 m2 wall at 12.8 mm spacing.
  // Sized from the planes' extents with a fixed margin under the image capacity, the pixels came
  // out at 0.39 of the spacing, the one-sample frame gap left a slit of 2 to 3 pixels, and the
  // 3 x 3 close bridged it: no door, wall +15%. Tried on the coarse pass's levels, the frames fit
  // at a third of the spacing, the pixel size of every scan the capacity does not limit.
  const sim::RandomSceneOptions opt = turned_scanners();
  int n = 0;
  for_each_scene(9262, 1, opt, [&](const sim::RandomScene&, const sim::SceneTruth& truth, const ForwardResult& r) {
    const double spacing_m = static_cast<double>(r.step_rad) * static_cast<double>(r.wall.level_m);
    std::printf("qD %.2f mm, %.3f of the spacing\n", static_cast<double>(r.used.qD_m) * 1e3,
                static_cast<double>(r.used.qD_m) / spacing_m);
    EXPECT_LT(static_cast<double>(r.used.qD_m), 0.37 * spacing_m);
    EXPECT_EQ(r.door.kind, DoorKind::kLeaf);
    EXPECT_NEAR(static_cast<double>(r.wall.area_m2) / truth.wall_visible_area_m2, 1.0, 0.005);
    EXPECT_NEAR(static_cast<double>(r.door.area_m2) / truth.door_visible_area_m2, 1.0, 0.015);
    ++n;
  });
  EXPECT_EQ(n, 1);
}

struct SeedCase {
  std::uint64_t seed;
  sim::RandomSceneOptions opt;
};

// Each scene's door kind is found right (its truth `kind` when one is given), its wall and door
// within max_wall and max_door.
template <std::size_t N>
void expect_cases(const SeedCase (&cases)[N], double max_wall, double max_door,
                  std::optional<sim::DoorKind> kind = std::nullopt) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const SeedCase& k : cases) {
    const testing::SweepCase c = testing::run_case(fv, k.seed, k.opt);
    std::printf("seed %llu: %.1f mm spacing, wall %+.2f%%, door %+.2f%%\n", static_cast<unsigned long long>(k.seed),
                1000 * c.spacing_m, 100 * c.wall_err(), 100 * c.door_err());
    if (kind) {
      ASSERT_EQ(c.truth_kind, *kind) << k.seed;
    }
    EXPECT_TRUE(c.kind_ok()) << k.seed;
    EXPECT_LE(std::fabs(c.wall_err()), max_wall) << k.seed;
    EXPECT_LE(std::fabs(c.door_err()), max_door) << k.seed;
  }
}

// Each scene's flush leaf is found, its wall and door within max_wall and max_door.
template <std::size_t N>
void expect_flush_leaves(const SeedCase (&cases)[N], double max_wall, double max_door) {
  expect_cases(cases, max_wall, max_door, sim::DoorKind::kLeafFlush);
}

TEST(ForwardSweep, ALeafJustBehindANoisyWallLeavesTheWallsNoiseBehind) {
  // A leaf 1-6 cm behind the wall, with up to 1 cm of range noise: the wall's points that the
  // noise carries into the leaf's level window lie on the wall's body along the rays and joined
  // the leaf in tendrils, which widened its box by up to 0.56 m (doors +13.6%, +6.8%, +4.6%).
  sim::RandomSceneOptions pinhole, fov1;
  pinhole.projection = sim::Projection::kPinhole;
  fov1.fov_margin_deg = 1.0;
  const SeedCase cases[] = {{130291, pinhole}, {133296, fov1}, {100121, {}}};
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const SeedCase& k : cases) {
    sim::RandomScene rs;
    sim::SceneTruth truth;
    ForwardResult r;
    ASSERT_EQ(testing::analyse_scene(fv, k.seed, k.opt, ForwardParams{}, rs, truth, r), Status::kOk);
    const testing::SweepCase c = testing::case_of(k.seed, rs, truth, r);
    std::printf("seed %llu: door %+.2f%%, width %.3f of %.3f m\n", static_cast<unsigned long long>(k.seed),
                100 * c.door_err(), static_cast<double>(r.door.width_m), truth.door_width_m);
    ASSERT_TRUE(c.kind_ok()) << k.seed;
    EXPECT_LE(std::fabs(c.door_err()), 0.025) << k.seed;  // x86-64: +0.54%, +1.97%, +2.06%
    EXPECT_NEAR(r.door.width_m, truth.door_width_m, 0.05) << k.seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << k.seed;
  }
}

TEST(ForwardSweep, ALeafSplitOffByItsDepthStandsItsOffsetBehindTheWallsPlane) {
  // A flush leaf whose frame gap the cells bridge is told from the wall by its residuals against
  // the wall's fitted plane. Its depth was the wall's level plus that offset, but the level lies
  // up to half a level step off the plane: 104219's leaf at 1.590 m, 2.2 cm behind where it
  // stands (door +2.6%), 111018's 1.8 cm before it.
  sim::RandomSceneOptions jittered;
  jittered.angle_jitter = 0.3;
  const SeedCase cases[] = {{104219, near_walls()}, {111018, jittered}, {111012, jittered}, {100010, {}},
                            {105094, {}}};
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const SeedCase& k : cases) {
    sim::RandomScene rs;
    sim::SceneTruth truth;
    ForwardResult r;
    ASSERT_EQ(testing::analyse_scene(fv, k.seed, k.opt, ForwardParams{}, rs, truth, r), Status::kOk);
    const testing::SweepCase c = testing::case_of(k.seed, rs, truth, r);
    std::printf("seed %llu: leaf at %.4f m, truly %.4f m; door %+.2f%%\n", static_cast<unsigned long long>(k.seed),
                static_cast<double>(r.door.level_m), truth.door_distance_m, 100 * c.door_err());
    ASSERT_TRUE(c.kind_ok()) << k.seed;
    ASSERT_EQ(r.door.plane, r.wall.plane) << k.seed;  // split off the wall's own image
    EXPECT_NEAR(r.door.level_m, truth.door_distance_m, 0.005) << k.seed;
  }
}

TEST(ForwardSweep, FlushLeavesWhoseFrameGapIsBridgedForLongStretchesAreFound) {
  // At a spacing near the frame gap's width (2-4 cm) the rays drift into and out of the gap
  // along its length, and where none passes through it the cells of the wall and the leaf abut:
  // the slits break for 10-50 cm, at the foot too, more than their widening cuts. Leaf and wall
  // were one part: no door, walls +12% to +57%. With no door found, the slits are carried on
  // along their lines over the breaks and the parts told apart again.
  const sim::RandomSceneOptions near = near_walls(), wide = wide_rooms(), turned = turned_scanners();
  const sim::RandomSceneOptions narrow = narrow_rooms();
  const SeedCase cases[] = {{84056, near}, {84176, near}, {20161, near},  {88029, wide},   {88040, wide},
                        {88155, wide}, {80372, {}},   {4096, {}},     {20161, {}},     {82109, turned},
                        {9176, turned}, {20321, turned}, {20041, narrow}};
  expect_flush_leaves(cases, 0.005, 0.02);  // x86-64: walls -0.36% to +0.07%, doors -0.31% to +1.65%
}

TEST(ForwardSweep, FlushLeavesWhoseTopGapOrASideIsBridgedAreFoundByTheirFrame) {
  // Where the scan's rows run along the top gap and miss it, at a spacing near its width, the
  // top is bridged from end to end, and one side often for most of its length or all of it:
  // no carry rings the leaf (no door, walls +19% to +29%). The frame is drawn from the slits
  // that show: two sides, or one side and the lintel from its top.
  sim::RandomSceneOptions flush = only_door(sim::DoorKind::kLeafFlush);  // coarse
  flush.spacing_min_m = 0.015;
  flush.spacing_max_m = 0.025;
  const sim::RandomSceneOptions flush_near = near_walls(flush);
  const sim::RandomSceneOptions near = near_walls();
  const SeedCase cases[] = {{84024, near},       {84120, near},       {91024, flush_near}, {91084, flush_near},
                        {91196, flush_near}, {91273, flush_near}, {91298, flush_near}, {84024, flush_near},
                        {91196, flush},      {91298, flush}};
  expect_flush_leaves(cases, 0.01, 0.02);  // x86-64: walls -0.42% to +0.78%, doors -1.66% to +1.61%
}

TEST(ForwardSweep, AFlushLeafLargerThanWhatAShadowLeavesOfANarrowWallIsTheDoor) {
  // A 0.98 x 2.10 m leaf in a wall 1.97 m wide, a 1.7 m box's shadow beside it: the leaf has
  // more pixels than the wall around it, and was taken for the wall's body (the largest part),
  // its frame's wall for a part beside it: no door, wall +82%. A part that others hold within
  // their boxes on the left, right and top is not the body.
  const sim::RandomSceneOptions narrow = narrow_rooms(only_door(sim::DoorKind::kLeafFlush));
  const SeedCase cases[] = {{96013, narrow}};
  // x86-64: door +1.87%; the wall still misses 0.22 m2 beside the box's shadow that its mask
  // never holds (the whole mask lacked them before too): -9.9%.
  expect_flush_leaves(cases, 0.12, 0.025);
}

TEST(ForwardSweep, CoarseBlankWallsBehindBoxesNeverHaveADoor) {
  // Where no door is found the slits are carried over breaks and looked at again: at 15-25 mm
  // spacing the cells of box shadows' edges and of the wall's border leave thin holes too.
  sim::RandomSceneOptions opt = only_door(sim::DoorKind::kNone);
  opt.spacing_min_m = 0.015;
  opt.spacing_max_m = 0.025;
  opt.occluders_max = 3;
  const SweepResult r = sweep(91000, 60, opt);
  EXPECT_EQ(r.false_doors, 0);
  EXPECT_GE(r.wall.within(0.005), 0.9);  // x86-64: 98%
}

sim::RandomSceneOptions rolled_view() {
  // A scanner mounted with up to 5 degrees of roll (and the usual small yaw and pitch).
  sim::RandomSceneOptions opt;
  opt.max_roll_deg = 5;
  return opt;
}

TEST(ForwardSweep, RolledScannersAreLevelledByTheirHorizontalSurfaces) {
  // Rolled, the wall's edges, the floor line and a doorway's sides lie slanted in the level
  // image; the self-alignment levels the cloud from the floor and ceiling first.
  const sim::RandomSceneOptions opt = rolled_view();
  int roll_ok = 0, n = 0;
  for_each_scene(3100, 30, opt, [&](const sim::RandomScene& rs, const sim::SceneTruth&, const ForwardResult& r) {
    // Rolls below the correction's threshold are left alone (reported as 0).
    const double want = std::fabs(rs.scanner.roll_deg) < static_cast<double>(kMinRollCorrection_deg) ? 0.0 : rs.scanner.roll_deg;
    roll_ok += std::fabs(static_cast<double>(r.roll_deg) - want) < 0.1 ? 1 : 0;
    ++n;
  });
  std::printf("roll within 0.1 deg: %d of %d\n", roll_ok, n);
  EXPECT_GE(roll_ok, n - 1);
  SweepResult r = sweep(3100, 30, opt);
  expect_goals(r, 1, 0.92, 0.9);  // x86-64: no kind wrong, walls 100%
}

TEST(ForwardSweep, LargeRollsAreLevelledToo) {
  // Rolled by 5-8 degrees, a 4 m floor spans several coarse level windows and the Z scan's
  // planes are strips of it too thin for a fit (30005, 30008, 30025, 30027 here were left
  // unrolled, their walls 1.4-2.4% off and two doorways missed): the roll is searched first.
  // Then scanners rolled by the limit itself, whose fits land either side of it.
  sim::RandomSceneOptions opt = rolled_view();
  opt.max_roll_deg = 8;
  int roll_ok = 0, n = 0;
  auto count = [&](const sim::RandomScene& rs, const sim::SceneTruth&, const ForwardResult& r) {
    const double truth = rs.scanner.roll_deg;
    const double want = std::fabs(truth) < static_cast<double>(kMinRollCorrection_deg) ? 0.0 : truth;
    const bool ok = std::fabs(static_cast<double>(r.roll_deg) - want) < 0.1;
    if (!ok) std::printf("  roll %.3f found %.3f\n", truth, static_cast<double>(r.roll_deg));
    roll_ok += ok ? 1 : 0;
    ++n;
  };
  for_each_scene(30000, 30, opt, count);
  SweepResult r = sweep(30000, 30, opt);
  opt.roll_deg = 8.0;
  for_each_scene(30100, 5, opt, count);
  opt.roll_deg = -8.0;
  for_each_scene(30105, 5, opt, count);
  std::printf("roll within 0.1 deg: %d of %d\n", roll_ok, n);
  EXPECT_GE(roll_ok, n - 1);  // x86-64: all
  expect_goals(r, 1, 0.92, 0.9);  // x86-64: no kind wrong, walls 100%
}

TEST(ForwardSweep, RolledViewsNeedTheRollCorrection) {
  // The same rolled scenes without the roll correction: walls off by 1-3%, doorways missed.
  const sim::RandomSceneOptions opt = rolled_view();
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  ForwardParams no_roll;
  no_roll.max_roll_deg = 0;
  int bad = 0;
  for (std::uint64_t seed = 3100; seed < 3112; ++seed) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt, no_roll);
    bad += !c.kind_ok() || std::fabs(c.wall_err()) > 0.005 ? 1 : 0;
  }
  EXPECT_GE(bad, 6);
}

// ---- Windows: holes in the wall above the floor, through which the scanner sees a plane behind
// the wall (0.5-5 m) or nothing. The wall is what the scan covers (a window is no wall area, as
// in the truth) and a window is never a door (an opening reaches the wall's lower edge).

sim::RandomSceneOptions with_windows(sim::RandomSceneOptions opt) {
  opt.windows_min = 1;
  opt.windows_max = 2;
  return opt;
}

/// sweep() over scenes with windows, also counting found doors that are not where the true door
/// is (a window taken for one, or for a part of one).
SweepResult window_sweep(std::uint64_t first, int count, const sim::RandomSceneOptions& opt, int& misplaced) {
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  SweepResult r;
  misplaced = 0;
  int windows = 0;
  for (std::uint64_t seed = first; seed < first + static_cast<std::uint64_t>(count); ++seed) {
    sim::RandomScene rs;
    sim::SceneTruth truth;
    ForwardResult fr;
    if (testing::analyse_scene(fv, seed, opt, ForwardParams{}, rs, truth, fr) != Status::kOk) {
      ADD_FAILURE() << seed;
      continue;
    }
    windows += static_cast<int>(rs.scene.windows.size());
    const testing::SweepCase c = testing::case_of(seed, rs, truth, fr);
    ++r.scenes;
    // Windows stand at least 15 cm of wall plus half their 0.6 m width beside the door's hole.
    const bool door_there = fr.door.kind == DoorKind::kNone || truth.door_kind == sim::DoorKind::kNone ||
                            std::fabs(static_cast<double>(fr.door.center_m.x()) - truth.door_center_sensor_m.y()) < 0.3;
    if (!door_there) {
      ++misplaced;
      std::printf("  door not where it is: seed %llu found at y %.2f m, truth %.2f m\n", static_cast<unsigned long long>(seed),
                  static_cast<double>(fr.door.center_m.x()), truth.door_center_sensor_m.y());
    }
    if (!c.kind_ok()) {
      ++r.kind_errors;
      if (c.truth_kind == sim::DoorKind::kNone) ++r.false_doors;
      std::printf("  kind miss: seed %llu truth %s found %s\n", static_cast<unsigned long long>(seed),
                  sim::to_string(c.truth_kind), to_string(c.found_kind));
      continue;
    }
    r.wall.add(c.wall_err());
    if (c.door_true_m2 > 0) r.door.add(c.door_err());
  }
  std::printf("scenes %d (%d windows), door kind wrong %d, doors where there is none %d, doors elsewhere %d\n", r.scenes,
              windows, r.kind_errors, r.false_doors, misplaced);
  r.wall.print("wall");
  r.door.print("door");
  return r;
}

TEST(ForwardSweep, WindowsAreNeitherWallNorDoor) {
  // Every door kind (or none), up to two boxes, a scanner within 3 deg of yaw and 2 of pitch.
  int misplaced = 0;
  SweepResult r = window_sweep(30000, 100, with_windows({}), misplaced);
  EXPECT_EQ(r.false_doors, 0);
  EXPECT_EQ(misplaced, 0);
  EXPECT_LE(r.kind_errors, 1);  // x86-64: none
  // x86-64: walls 95% within 0.5% (median 0.10%, max 1.19%), doors 99% within 1.5% (max 1.51%).
  // A window's sides lie anywhere between two samples, so each costs up to half a spacing along
  // its length (no corner line pins them, as it does the wall's outline): at 25 mm spacing two
  // large windows alone put a wall up to 0.4% off.
  EXPECT_GE(r.wall.within(0.005), 0.9);
  EXPECT_GE(r.wall.within(0.015), 0.99);
  EXPECT_LE(r.wall.quantile(1.0), 0.02);
  EXPECT_LE(r.wall.quantile(0.5), 0.0016);
  EXPECT_GE(r.door.within(0.015), 0.93);
  EXPECT_LE(r.door.quantile(1.0), 0.03);
  EXPECT_LE(r.door.quantile(0.5), 0.005);
}

TEST(ForwardSweep, WindowsInSquareViews) {
  // Square to the wall the grid's columns run along a window's sides: each side's error is one
  // draw over its whole length, which widens the spread (x86-64: walls 93% within 0.5%, median
  // 0.12%, max 0.70%; doors 87% within 1.5%, max 2.5%; without the windows 97% and 89%).
  int misplaced = 0;
  SweepResult r = window_sweep(31000, 60, with_windows(square_view()), misplaced);
  EXPECT_EQ(r.false_doors, 0);
  EXPECT_EQ(misplaced, 0);
  EXPECT_LE(r.kind_errors, 1);  // x86-64: none
  EXPECT_GE(r.wall.within(0.005), 0.88);
  EXPECT_LE(r.wall.quantile(1.0), 0.015);
  EXPECT_LE(r.wall.quantile(0.5), 0.002);
  EXPECT_GE(r.door.within(0.015), 0.8);
  EXPECT_LE(r.door.quantile(1.0), 0.04);
}

TEST(ForwardSweep, WallPiecesThatWindowsAndShadowsRingAreWall) {
  // Below a sill, between two box shadows: a piece of wall that touches none of the wall plane's
  // pixels. The redrawn mask dropped it (walls -5.1%, -7.8%, -3.2%, -2.1%).
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {30129u, 30260u, 30311u, 30325u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, with_windows({}));
    std::printf("seed %llu: wall %+.2f%%, door %+.2f%%\n", static_cast<unsigned long long>(seed), 100 * c.wall_err(),
                100 * c.door_err());
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;  // x86-64: -0.15% to +0.06%
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;
  }
}

TEST(ForwardSweep, WallPiecesThatShadowsRingBesideThePlanesBoxAreWall) {
  // Such a piece was kept only inside the wall plane's box. Beyond it, between a box's shadow
  // from floor almost to ceiling and the wall's end, or below a window between two shadows, it
  // was dropped: 101311 -12.0%, 109383 -12.9%, 140346 -26.5%, 140283 -18.4% (the last two with
  // the windows' back 0.2 m behind them, three boxes and no door).
  sim::RandomSceneOptions coarse;
  coarse.spacing_min_m = 0.015;
  sim::RandomSceneOptions windows = with_windows({});
  windows.windows_max = 3;
  sim::RandomSceneOptions niche = windows;
  niche.window_back_m = 0.2;
  niche.occluders_min = niche.occluders_max = 3;
  niche.random_door = false;
  niche.door = sim::DoorKind::kNone;
  const SeedCase cases[] = {{101311, coarse}, {109383, windows}, {140346, niche}, {140283, niche}};
  expect_cases(cases, 0.01, 0.015);  // x86-64: walls -0.04%, +0.08%, +0.84%, -0.24%
}

TEST(ForwardSweep, ANicheAboveABoxIsNoDoor) {
  // Windows with a surface 0.2 m behind them, three boxes: a box hides the wall below the sill,
  // and the window's back is a plane a door's recess behind the wall, door-tall with the hidden
  // part. Taken for leaves standing behind the box, these made doors in 25 of 250 such scenes.
  sim::RandomSceneOptions opt = with_windows({});
  opt.window_back_m = 0.2;
  opt.occluders_min = opt.occluders_max = 3;
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {36002u, 36038u, 36050u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, opt);
    ASSERT_EQ(c.truth_kind, sim::DoorKind::kNone) << seed;
    EXPECT_EQ(c.found_kind, DoorKind::kNone) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.005) << seed;
  }
}

TEST(ForwardSweep, AStripOfWallBetweenAShadowAndACornerIsNoDoor) {
  // Three boxes before a narrow wall with a window: a 5 cm strip of wall by the side corner, wall
  // above it and a box's shadow beside it, passed for a leaf the box hides at its side.
  sim::RandomSceneOptions opt = with_windows({});
  opt.occluders_may_shadow_door = true;
  opt.occluders_min = opt.occluders_max = 3;
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  const testing::SweepCase c = testing::run_case(fv, 37431, opt);
  ASSERT_EQ(c.truth_kind, sim::DoorKind::kNone);
  EXPECT_EQ(c.found_kind, DoorKind::kNone);
  EXPECT_LE(std::fabs(c.wall_err()), 0.005);  // x86-64: +0.29%
}

TEST(ForwardSweep, APlaneFarBehindTheWindowsIsNotTheWall) {
  // Seen through windows, a plane 4.2-4.8 m behind the wall spreads over 9.4 and 12.6 m2, more
  // than the wall (3.4 and 5.6 m2) but less than half of it in the wall's own projection: the
  // plane was taken for the wall (walls +176%, +125%, and 30276's recessed leaf missed).
  Capacities caps;
  caps.max_points = 1u << 21;
  ForwardView fv(caps);
  for (const std::uint64_t seed : {30276u, 30302u}) {
    const testing::SweepCase c = testing::run_case(fv, seed, with_windows({}));
    std::printf("seed %llu: wall %+.2f%%, door %+.2f%%\n", static_cast<unsigned long long>(seed), 100 * c.wall_err(),
                100 * c.door_err());
    EXPECT_TRUE(c.kind_ok()) << seed;
    EXPECT_LE(std::fabs(c.wall_err()), 0.01) << seed;  // x86-64: -0.07%, +0.42%
    EXPECT_LE(std::fabs(c.door_err()), 0.015) << seed;
  }
  // But a box's face 0.5 m in front of the wall, its level's plane boxed by strips of floor and
  // side walls, covers less of the view than the wall does (2.4 m2 against 5.9 m2, 4.4 m2 at the
  // face's depth): it is no wall seen through (wall -62% when the depths' ratio alone scaled
  // the share).
  sim::RandomSceneOptions back = with_windows({});
  back.window_outdoors_probability = 0;
  const testing::SweepCase c = testing::run_case(fv, 35114, back);
  EXPECT_TRUE(c.kind_ok());
  EXPECT_LE(std::fabs(c.wall_err()), 0.005);  // x86-64: +0.11%
}

// ---- Doors next to a corner: 5-15 cm of wall beside the hole (the other sweeps keep 30 cm or
// more). A flush leaf's frame gap is then seen at a slant, its far side narrowed by the leaf's
// own points projected along the rays onto the wall's plane, and the depth split judged a leaf
// only with 25 cm of wall on both sides: such leaves were taken for wall (walls +16% to +23%).
SweepResult corner_sweep(std::uint64_t first, int count, sim::RandomSceneOptions opt) {
  opt.occluders_max = 0;
  return sweep(first, count, opt, [](std::uint64_t seed, sim::RandomSceneOptions& o) {
    o.door_side_m = 0.05 + 0.10 * std::fmod(static_cast<double>(seed) * 0.618033988749895, 1.0);
  });
}

TEST(ForwardSweep, APlaneFarBehindWindowsUnderTheCeilingIsNotTheWall) {
  // The wall held the plane seen through it only with 15 cm of its pixels above the plane's box
  // (along the rays), and a window 8-15 cm under the ceiling leaves less: the plane 3-5 m behind
  // was the wall (narrow walls: 170047 +224%, 170159 +594%, 170244 +171%; 170046 and 170141
  // their leaves missed, walls -79% and +85%). So was the back room seen through 102209's
  // doorway, boxes hiding most of the wall (wall +24%, the opening missed).
  sim::RandomSceneOptions high = narrow_rooms(with_windows({}));
  high.windows_max = 3;
  high.window_clearance_m = 0.08;
  high.window_back_min_m = 3.0;
  high.window_back_max_m = 5.0;
  high.window_outdoors_probability = 0;
  const SeedCase cases[] = {{170047, high}, {170159, high}, {170244, high}, {170046, high},
                            {170141, high}, {102209, turned_scanners()}};
  expect_cases(cases, 0.01, 0.015);  // x86-64: walls +0.08%, +0.23%, +0.11%, +0.41%, +0.23%, -0.13%
}

TEST(ForwardSweep, RecessedLeavesTheirRevealHidesAtASideAreDoors) {
  // A leaf 20-38 cm behind the wall, its door 15 cm from a corner of a wide, near wall, is seen
  // at up to 60 degrees: the reveal's jamb hides 40% of its width and less than min_width_m
  // shows. It was no door, and the wall's hole in front of it an opening (15 of 200). The hole is
  // door-wide, so the leaf is the door.
  sim::RandomSceneOptions deep = only_door(sim::DoorKind::kLeafRecessed);
  deep.leaf_recess_m = std::make_pair(0.2, 0.38);
  deep.wall_width_min_m = 4.0;
  deep.wall_width_max_m = 7.0;
  deep.wall_distance_min_m = 1.5;
  deep.wall_distance_max_m = 3.0;
  deep.door_side_m = 0.15;
  const SeedCase cases[] = {{180006, deep}, {180016, deep}, {180054, deep}, {180060, deep}, {180124, deep}};
  // x86-64: walls -0.07% to +0.23%, doors -0.60% to +1.95%
  expect_cases(cases, 0.005, 0.025, sim::DoorKind::kLeafRecessed);
}

TEST(ForwardSweep, FlushLeavesNextToACornerAreFound) {
  sim::RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = sim::DoorKind::kLeafFlush;
  const SweepResult r = corner_sweep(40000, 60, opt);
  // x86-64: 2 of 60 taken for wall (6 before), both at over 2 cm spacing; walls all within
  // 0.5% (max 0.40%), doors 97% within 1.5%.
  EXPECT_LE(r.kind_errors, 3);
  EXPECT_GE(r.wall.within(0.005), 0.95);
  EXPECT_GE(r.door.within(0.015), 0.93);
}

TEST(ForwardSweep, DoorsNextToACornerAreFound) {
  // Every kind, or none: no door where there is none, and the others as in the middle of a wall.
  const SweepResult r = corner_sweep(41000, 60, {});
  EXPECT_EQ(r.false_doors, 0);
  // x86-64: every kind right (a flush leaf 6 cm from the side was wall before), walls all within
  // 0.5% (max 0.37%), doors 98% within 1.5%.
  EXPECT_LE(r.kind_errors, 1);
  EXPECT_GE(r.wall.within(0.005), 0.95);
  EXPECT_GE(r.door.within(0.015), 0.93);
}

// ---- Door sizes beyond the usual 0.8-1.0 m: wide double doors and passages, narrow WC doors.
// A wide doorway's edge strips were taken for a leaf of a few hundredths of a square metre (a
// leaf must now fill 30% of its box), and doors of 0.6 m measured a little under DoorLimits'
// least width, then 0.6 m (now 0.5 m).
TEST(ForwardSweep, DoorwaysWithNothingBehindThemAreOpenings) {
  // A doorway onto the dark (or beyond the scanner's range) returns no point through it. The
  // floor before the wall, projected along its rays, covered a sliver of blocks across the floor
  // line: 0.03-0.3% of the notch counted as shadowed, and a partly shadowed notch must be seen
  // through to points beyond it, which there are none of. 24 of the first 100 such doorways
  // were no door.
  sim::RandomSceneOptions opt = only_door(sim::DoorKind::kOpening);
  opt.back_room_depth_m = 0.0;
  const SweepResult r = sweep(150000, 80, opt);
  // x86-64: every one an opening, walls 99% within 0.5%, doors 99% within 1.5%.
  EXPECT_LE(r.kind_errors, 1);
  EXPECT_GE(r.wall.within(0.005), 0.93);
  EXPECT_GE(r.door.within(0.015), 0.93);
}

TEST(ForwardSweep, WideDoorwaysAreOpenings) {
  sim::RandomSceneOptions opt;
  opt.random_door = false;
  opt.door = sim::DoorKind::kOpening;
  opt.door_width_min_m = 1.3;
  opt.door_width_max_m = 1.9;
  const SweepResult r = sweep(42000, 60, opt);
  // x86-64: every one an opening (3 taken for a leaf before), walls 95% within 0.5%, doors all
  // within 1.5%.
  EXPECT_LE(r.kind_errors, 1);
  EXPECT_GE(r.wall.within(0.005), 0.9);
  EXPECT_GE(r.door.within(0.015), 0.95);
}

TEST(ForwardSweep, WideAndNarrowDoorsOfEveryKind) {
  for (const auto& size : {std::pair<double, double>{1.2, 1.9}, std::pair<double, double>{0.58, 0.66}}) {
    sim::RandomSceneOptions opt;
    opt.door_width_min_m = size.first;
    opt.door_width_max_m = size.second;
    const SweepResult r = sweep(size.first > 1 ? 43000 : 44000, 60, opt);
    EXPECT_EQ(r.false_doors, 0);
    // x86-64: 1.2-1.9 m, one flush leaf taken for wall (2 wrong kinds before); 0.58-0.66 m,
    // every kind right (12 wrong before). Walls 93% and 97% within 0.5%; doors 98% and 89%
    // within 1.5% (a narrow door's edges weigh more: each is known to half a spacing).
    EXPECT_LE(r.kind_errors, 2) << size.first;
    EXPECT_GE(r.wall.within(0.005), 0.9) << size.first;
    EXPECT_GE(r.door.within(0.015), 0.85) << size.first;
  }
}

}  // namespace
}  // namespace levelscan
