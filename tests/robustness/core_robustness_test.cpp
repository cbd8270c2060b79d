// Regression tests for fuzz findings in the core (fuzz targets core_scan, core_forward,
// core_decompose), each the crashing input reduced to what it needs, through the public API.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/level_scanner.hpp"

namespace levelscan {
namespace {

Capacities small_caps() { return Capacities{2048, 1u << 16, 512, 16, 64, 64}; }

// Found by all three core targets: finite but absurd in-plane coordinates (|y| ~ 1e30 m) put the
// level image's grid origin beyond int64; level_frame() cast it anyway (UB, float-cast-overflow
// at core/src/level/images.cpp "f.grid_u = ..."). Such a level cannot be imaged: it is counted as
// unscanned and the scan reports kResourceExhausted, as for any level too large for the image.
TEST(RobustCore, LevelFarBeyondTheGridIsUnscannedNotCast) {
  std::vector<float> xyz;
  for (int i = 0; i < 30; ++i) {
    xyz.insert(xyz.end(), {1.0f, -1.0e30f, 0.01f * static_cast<float>(i)});
  }
  LevelScanner scanner(small_caps());
  ScanParams p;
  p.min_points = 1;
  p.min_area_m2 = 0;
  const Status s = scanner.scan(CloudView::interleaved(xyz.data(), 30), p);
  EXPECT_EQ(s, Status::kResourceExhausted);
  EXPECT_EQ(scanner.summary().points_unscanned, 30u);
  EXPECT_EQ(scanner.planes().size(), 0u);
}

// Found by core_scan: one point 2e38 m out with a (denormal) footprint. Its squared range
// overflowed float to inf, the footprint's half height came out inf / inf = NaN, and floor_i64()
// cast that to int64 (UB). A NaN edge now makes an empty footprint; the point itself still counts.
TEST(RobustCore, FootprintOfAPointAtFloatMaxIsNotNan) {
  const float xyz[3] = {2.0337306e38f, 0.0f, 1.06078e-42f};  // one point: its level is its own
  ScanParams p;
  p.lvlS_m = 0.01f;
  p.lvlRS = 1.0f;
  p.qD_m = 0.05f;
  p.close_px = 1;
  p.open_px = 0;
  p.min_points = 0;
  p.min_area_m2 = 0;
  p.footprint_rad = 3.94e-42f;
  p.fill_holes_max_m2 = 0.01f;
  LevelScanner scanner(small_caps());
  ASSERT_EQ(scanner.scan(CloudView::interleaved(xyz, 1), p), Status::kOk);
  EXPECT_EQ(scanner.summary().points_in, 1u);
  EXPECT_EQ(scanner.summary().points_scanned + scanner.summary().points_unscanned, 1u);
  for (const PlaneStats& pl : scanner.planes()) EXPECT_TRUE(std::isfinite(pl.area_m2));
}

// Found by core_scan (session 7): a given spacing of 1.7e38 m. The area's boundary correction
// (qD - spacing) / 2 * perimeter came out -inf, and the plane's area +inf. A spacing beyond
// kMaxLengthParam_m is now an invalid argument, as lvlS and qD are; 1 km still gives finite areas.
TEST(RobustCore, AbsurdSpacingIsAnInvalidArgument) {
  std::vector<float> xyz;
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 9; ++j) {
      xyz.insert(xyz.end(), {-3.9f, -1.4f + 0.092f * static_cast<float>(i), 2.75f + 0.092f * static_cast<float>(j)});
    }
  }
  ScanParams p;
  p.lvlS_m = 0.1f;
  p.qD_m = 0.02f;
  p.close_px = 2;
  p.open_px = 2;
  p.min_points = 3;
  p.min_area_m2 = 0.1f;
  p.project_from_origin = true;
  p.footprint_tilt_rad = 0.003f;
  p.spacing_m = 1.70145e38f;
  LevelScanner scanner(small_caps());
  EXPECT_EQ(scanner.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p), Status::kInvalidArgument);
  EXPECT_EQ(scanner.planes().size(), 0u);
  p.spacing_m = kMaxLengthParam_m;
  ASSERT_EQ(scanner.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p), Status::kOk);
  ASSERT_EQ(scanner.planes().size(), 1u);
  EXPECT_TRUE(std::isfinite(scanner.planes()[0].area_m2));
}

// Found by core_forward: qD = 7.6e-39 m (valid: positive, finite, if denormal) made the sample spacing 1e36
// pixels, and complete_frame_gaps() cast 1.5 of that to uint32 (UB). No slit fits an image less
// than three samples across, so it now stops there.
TEST(RobustCore, ForwardViewWithASubAtomicPixel) {
  const float xyz[3] = {0x1.6p-136f, 0.0f, 0.0f};  // the fuzz input's exact (denormal) values
  ForwardParams p;
  p.auto_tune = false;
  p.scan = ScanParams{};
  p.scan.spacing_m = 0.01f;
  p.scan.axis = Axis::kZ;
  p.scan.lvlS_m = 0.01f;
  p.scan.lvlRS = 3.0f;
  p.scan.qD_m = 0x1.4a2548p-127f;
  p.scan.close_px = 0;
  p.scan.open_px = 0;
  p.scan.min_points = 0;
  p.scan.min_area_m2 = 0;
  p.scan.fill_holes_max_m2 = 0;
  p.scan.has_range = false;
  p.scan.project_from_origin = false;
  p.scan.footprint_rad = 0;
  p.scan.label_points = true;
  p.door.min_width_m = 0;
  p.door.max_width_m = 0.5f;
  p.door.min_height_m = 0;
  p.door.max_height_m = 1.0f;
  p.door.max_recess_m = 1.0f;
  ForwardView view(small_caps());
  ForwardResult out;
  const Status s = view.analyse(CloudView::interleaved(xyz, 1), p, out);
  EXPECT_TRUE(s == Status::kOk || s == Status::kResourceExhausted) << to_string(s);
  EXPECT_TRUE(std::isfinite(out.wall.area_m2));
  EXPECT_EQ(out.door.kind, DoorKind::kNone);
}

// Found by core_forward (a timeout): a NaN minimum door height made find_notches() compare
// every column false both ways, so it stood on one column forever. Door limits are validated now:
// each is finite and not negative, the shadow share at most 1.
TEST(RobustCore, BadDoorLimitsAreAnInvalidArgument) {
  std::vector<float> xyz;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) {
      xyz.insert(xyz.end(), {3.0f, 0.05f * static_cast<float>(i) - 0.75f, 0.05f * static_cast<float>(j) - 0.5f});
    }
  }
  const CloudView cloud = CloudView::interleaved(xyz.data(), xyz.size() / 3);
  ForwardView view(small_caps());
  ForwardResult out;
  ForwardParams ok;
  ok.auto_tune = false;
  ok.self_align = false;
  ASSERT_EQ(view.analyse(cloud, ok, out), Status::kOk);
  EXPECT_TRUE(out.wall.found);
  float DoorLimits::*const fields[] = {&DoorLimits::min_width_m, &DoorLimits::max_width_m,
                                       &DoorLimits::min_height_m, &DoorLimits::max_height_m,
                                       &DoorLimits::max_recess_m, &DoorLimits::floor_tolerance_m,
                                       &DoorLimits::margin_m, &DoorLimits::max_shadowed};
  for (float DoorLimits::*const f : fields) {
    for (const float bad : {std::nanf(""), -1.0f, INFINITY}) {
      ForwardParams p = ok;
      p.door.*f = bad;
      EXPECT_EQ(view.analyse(cloud, p, out), Status::kInvalidArgument) << bad;
      EXPECT_FALSE(out.wall.found);
    }
  }
  ForwardParams p = ok;
  p.door.max_shadowed = 1.5f;
  EXPECT_EQ(view.analyse(cloud, p, out), Status::kInvalidArgument);
}

// Found by core_decompose: a level ~2e10 m out with qD = 2 cm lies 1e12 grid cells from the
// origin, inside the old 2^40-cell bound. There a float holds coordinates only to 2048 m, so the
// image origin was up to 1024 m (3.4e9 sub-pixel ticks) from its points, and accumulate()'s
// int64 square of that overflowed (UB, core/src/level/stats.cpp "su * su"). A level beyond 2^31 cells,
// where a float cannot tell pixels apart anyway, is not imaged now: counted as unscanned.
TEST(RobustCore, LevelWhereFloatsCannotTellPixelsApartIsUnscanned) {
  std::vector<float> far;
  for (int i = 0; i < 64; ++i) far.push_back(1.0e10f + 1.7e8f * static_cast<float>(i));
  far.insert(far.end(), {1.0e9f, 1.0e8f, 1.0e7f});
  for (const float far_m : far) {
    std::vector<float> xyz;
    for (int j = 0; j < 100; ++j) xyz.insert(xyz.end(), {1.0f, far_m, 0.005f * static_cast<float>(j)});
    LevelScanner scanner(small_caps());
    ScanParams p;
    p.min_points = 1;
    p.min_area_m2 = 0;
    p.close_px = 0;
    p.open_px = 0;
    const Status s = scanner.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p);
    SCOPED_TRACE(far_m);
    if (far_m < 1.0e8f) {  // 5e8 cells: still imaged (a float resolves 1 m there, 50 pixels)
      EXPECT_EQ(s, Status::kOk);
      EXPECT_EQ(scanner.planes().size(), 1u);
      continue;
    }
    EXPECT_EQ(s, Status::kResourceExhausted);
    EXPECT_EQ(scanner.summary().points_unscanned, 100u);
    EXPECT_EQ(scanner.planes().size(), 0u);
  }
}

TEST(RobustCore, FarLevelDoesNotSpoilTheNearOne) {
  std::vector<float> xyz;
  for (int i = 0; i < 20; ++i) {
    for (int j = 0; j < 20; ++j) {
      xyz.insert(xyz.end(), {1.0f, 0.02f * static_cast<float>(i), 0.02f * static_cast<float>(j)});
    }
  }
  for (int i = 0; i < 30; ++i) {
    xyz.insert(xyz.end(), {3.0f, 1.0e30f, 0.01f * static_cast<float>(i)});
  }
  LevelScanner scanner(small_caps());
  const Status s = scanner.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), ScanParams{});
  EXPECT_EQ(s, Status::kResourceExhausted);
  EXPECT_EQ(scanner.summary().points_unscanned, 30u);
  ASSERT_EQ(scanner.planes().size(), 1u);
  EXPECT_EQ(scanner.planes()[0].points, 400u);
}

TEST(RobustCore, ForwardViewWithAFarLevel) {
  std::vector<float> xyz;
  for (int i = 0; i < 30; ++i) xyz.insert(xyz.end(), {2.0f, 3.0e29f, 0.01f * static_cast<float>(i)});
  ForwardView view(small_caps());
  ForwardResult out;
  const Status s = view.analyse(CloudView::interleaved(xyz.data(), 30), ForwardParams{}, out);
  EXPECT_TRUE(s == Status::kOk || s == Status::kResourceExhausted) << to_string(s);
  EXPECT_FALSE(out.wall.found);
}

// Found by core_forward: one point, a 0.2 rad footprint and 3-pixel kernels make a wall one sample
// wide; find_corners() accepted a side of zero length with no points on it (0 >= 0.2 * 0 / s) and
// set its corner line to 0 / 0, which clip_to_corners() cast to int64 (UB, NaN to long).
TEST(RobustCore, OneSampleWallHasNoNanCornerLines) {
  const float xyz[3] = {4.295f, 6.35f, 6.35f};
  ForwardParams p;
  p.auto_tune = false;
  p.scan.lvlS_m = 0.2f;
  p.scan.lvlRS = 2.0f;
  p.scan.qD_m = 0.1f;
  p.scan.close_px = 3;
  p.scan.open_px = 3;
  p.scan.min_points = 0;
  p.scan.has_range = true;
  p.scan.range_lo_m = 0.0f;
  p.scan.range_hi_m = 5.0f;
  p.scan.project_from_origin = true;
  p.scan.footprint_rad = 0.2f;
  ForwardView view(small_caps());
  ForwardResult out;
  const Status s = view.analyse(CloudView::interleaved(xyz, 1), p, out);
  ASSERT_EQ(s, Status::kOk);
  for (float line : out.corner_line_m) EXPECT_TRUE(std::isfinite(line));
  EXPECT_TRUE(std::isfinite(out.wall.area_m2));
  EXPECT_TRUE(std::isfinite(out.wall.width_m) && std::isfinite(out.wall.height_m));
}

// Found by core_scan: qD = 6e31 m passed validate(), and one pixel's area qD^2 overflowed float:
// a plane of area inf from finite input. Lengths beyond any scene are invalid parameters.
TEST(RobustCore, AbsurdPixelSizeIsAnInvalidParameter) {
  const float xyz[12] = {0, 0, 0, 0, 0, 1e-5f, 0, 0, 2e-5f, 0, 0, 3e-5f};
  ScanParams p;
  p.axis = Axis::kZ;
  p.lvlS_m = 0.05f;
  p.lvlRS = 1.0f;
  p.qD_m = 6.1481054e31f;
  p.close_px = 0;
  p.open_px = 0;
  p.min_points = 0;
  LevelScanner scanner(small_caps());
  EXPECT_EQ(validate(p), Status::kInvalidArgument);
  EXPECT_EQ(scanner.scan(CloudView::interleaved(xyz, 4), p), Status::kInvalidArgument);
  EXPECT_EQ(scanner.planes().size(), 0u);
  p.qD_m = 1.0e4f;  // still far beyond any scene
  EXPECT_EQ(validate(p), Status::kInvalidArgument);
  p.qD_m = 0.02f;
  p.lvlS_m = 1.0e30f;
  EXPECT_EQ(validate(p), Status::kInvalidArgument);
}

// Found by core_scan on the empty input: CloudView::interleaved(nullptr, 0) -- an empty
// std::vector's data() -- computed nullptr + 1 and nullptr + 2 (UB, pointer-overflow; only the
// sanitizer build sees it, the channel check below sees it everywhere).
TEST(RobustCore, EmptyVectorDataMakesAnEmptyView) {
  const std::vector<float> none;
  const CloudView v = CloudView::interleaved(none.data(), 0);
  EXPECT_TRUE(v.empty());
  EXPECT_EQ(v.channel(Axis::kY), nullptr);
  EXPECT_EQ(v.channel(Axis::kZ), nullptr);
  LevelScanner scanner(small_caps());
  EXPECT_EQ(scanner.scan(v, ScanParams{}), Status::kOk);
  EXPECT_EQ(scanner.summary().points_in, 0u);
  EXPECT_EQ(scanner.planes().size(), 0u);
}

// Found by a sweep of small random clouds under odd parameters (session 14; CI's core_forward
// fuzzing reported a negative wall area the same session, from an input not kept). The wall's
// mask ended as a 4 x 1 pixel strip at qD 0.1 m: its boundary correction, (qD - s)/2 along 10
// pixel edges, was more than its 4 pixels (-2.9e-7 m^2). The plane table clamps that at zero; the
// forward view's wall now does too.
TEST(RobustCore, FewPixelWallHasNoNegativeArea) {
  std::ifstream in(std::string(LEVELSCAN_ROBUST_DATA) + "/four-pixel-wall.xyz");
  ASSERT_TRUE(in.good());
  std::string comment;
  std::getline(in, comment);
  std::vector<float> xyz;
  for (float v = 0; in >> v;) xyz.push_back(v);
  ASSERT_EQ(xyz.size(), 3u * 271u);
  ForwardView fv(Capacities{4096, 1u << 16, 512, 16, 64, 64});
  ForwardParams p;
  p.scan.qD_m = 0.1f;
  p.scan.lvlS_m = 0.2f;
  p.scan.lvlRS = 1;
  p.scan.min_area_m2 = 0.1f;
  p.scan.min_points = 2;
  p.scan.fill_holes_max_m2 = 0;
  p.scan.footprint_tilt_rad = 0.003f;
  p.door.min_width_m = 0.3f;
  p.door.max_width_m = 1;
  p.door.min_height_m = 1.6f;
  p.door.max_height_m = 1;
  p.door.max_recess_m = 0;
  ForwardResult r;
  ASSERT_EQ(fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), p, r), Status::kOk);
  ASSERT_TRUE(r.wall.found);
  EXPECT_GE(r.wall.area_m2, 0.0f);
  EXPECT_LT(r.wall.area_m2, 0.05f);  // at most its four 10 cm pixels
  EXPECT_NEAR(r.wall.width_m, 0.4f, 1e-5f);
  EXPECT_NEAR(r.wall.height_m, 0.1f, 1e-5f);
}

}  // namespace
}  // namespace levelscan
