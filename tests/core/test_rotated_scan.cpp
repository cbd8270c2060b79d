// LevelScanner::scan(cloud, params, R) against scanning an explicitly rotated copy, rescan()
// against a fresh scan, and the labelling scratch a LevelScanner lends its owner.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "cloud_builders.hpp"
#include "levelscan/core/level_scanner.hpp"

namespace levelscan {
namespace {

/// R p with the documented float expression of every rotated coordinate.
std::vector<float> rotated_copy(const std::vector<float>& xyz, const Eigen::Matrix3f& r) {
  std::vector<float> out(xyz.size());
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const float x = xyz[i], y = xyz[i + 1], z = xyz[i + 2];
    for (Eigen::Index row = 0; row < 3; ++row) {
      out[i + static_cast<std::size_t>(row)] = r(row, 0) * x + r(row, 1) * y + r(row, 2) * z;
    }
  }
  return out;
}

Eigen::Matrix3f rotation(float yaw_rad, float pitch_rad, float roll_rad) {
  return (Eigen::AngleAxisf(yaw_rad, Eigen::Vector3f::UnitZ()) *
          Eigen::AngleAxisf(pitch_rad, Eigen::Vector3f::UnitY()) *
          Eigen::AngleAxisf(roll_rad, Eigen::Vector3f::UnitX()))
      .toRotationMatrix();
}

void expect_same_plane(const PlaneStats& a, const PlaneStats& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.level_index, b.level_index);
  EXPECT_EQ(a.level_m, b.level_m);
  EXPECT_EQ(a.area_m2, b.area_m2);
  EXPECT_EQ(a.raster_area_m2, b.raster_area_m2);
  EXPECT_EQ(a.perimeter_m, b.perimeter_m);
  EXPECT_EQ(a.spacing_m, b.spacing_m);
  EXPECT_EQ(a.mean_m, b.mean_m);
  EXPECT_EQ(a.var_m2, b.var_m2);
  EXPECT_EQ(a.mode_m, b.mode_m);
  EXPECT_EQ(a.bbox_min_m, b.bbox_min_m);
  EXPECT_EQ(a.bbox_max_m, b.bbox_max_m);
  EXPECT_EQ(a.origin_m, b.origin_m);
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.pixels, b.pixels);
  EXPECT_EQ(a.px_min_u, b.px_min_u);
  EXPECT_EQ(a.px_max_v, b.px_max_v);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
}

void expect_same_scan(const LevelScanner& a, const LevelScanner& b) {
  const ScanSummary &sa = a.summary(), &sb = b.summary();
  EXPECT_EQ(sa.status, sb.status);
  EXPECT_EQ(sa.points_in, sb.points_in);
  EXPECT_EQ(sa.points_rejected, sb.points_rejected);
  EXPECT_EQ(sa.points_over_capacity, sb.points_over_capacity);
  EXPECT_EQ(sa.points_outside_range, sb.points_outside_range);
  EXPECT_EQ(sa.points_unscanned, sb.points_unscanned);
  EXPECT_EQ(sa.points_scanned, sb.points_scanned);
  EXPECT_EQ(sa.points_in_planes, sb.points_in_planes);
  EXPECT_EQ(sa.levels, sb.levels);
  EXPECT_EQ(sa.components, sb.components);
  EXPECT_EQ(sa.range_lo_m, sb.range_lo_m);
  EXPECT_EQ(sa.range_hi_m, sb.range_hi_m);
  ASSERT_EQ(a.planes().size(), b.planes().size());
  for (std::size_t i = 0; i < a.planes().size(); ++i) expect_same_plane(a.planes()[i], b.planes()[i]);
  ASSERT_EQ(a.labels().size(), b.labels().size());
  for (std::size_t i = 0; i < a.labels().size(); ++i) ASSERT_EQ(a.labels()[i], b.labels()[i]) << i;
}

ScanParams params_for(std::uint32_t seed) {
  ScanParams p;
  p.axis = static_cast<Axis>(seed % 3);
  p.lvlS_m = 0.02f;
  p.qD_m = 0.01f + 0.005f * static_cast<float>(seed % 4);
  p.min_area_m2 = 0.01f;
  p.min_points = 10;
  p.fill_holes_max_m2 = seed % 2 == 0 ? 0.002f : 0.0f;
  return p;
}

TEST(RotatedScan, EqualsScanningAnExplicitlyRotatedCopy) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> angle(-3.1f, 3.1f);
  std::size_t planes = 0;
  for (std::uint32_t seed = 1; seed <= 24; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed, 300);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    xyz.insert(xyz.begin() + 30, {nan, 1.0f, 1.0f, 0.0f, inf, 0.0f, 0.0f, 0.0f, -inf});
    const Eigen::Matrix3f r = rotation(angle(rng), angle(rng), angle(rng));
    const std::vector<float> copy = rotated_copy(xyz, r);
    ScanParams p = params_for(seed);
    if (seed % 5 == 0) {  // a given range: points outside it are counted the same way
      p.has_range = true;
      p.range_lo_m = -1.0f;
      p.range_hi_m = 1.5f;
    }
    LevelScanner direct, rotated;
    const Status sd = direct.scan(CloudView::interleaved(copy.data(), copy.size() / 3), p);
    const Status sr = rotated.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p, r);
    ASSERT_EQ(sd, Status::kOk) << "seed " << seed;
    ASSERT_EQ(sr, sd) << "seed " << seed;
    EXPECT_EQ(rotated.summary().points_rejected, 3u) << "seed " << seed;
    expect_same_scan(direct, rotated);
    planes += direct.planes().size();
  }
  EXPECT_GT(planes, 24u);  // the clouds do contain planes
}

TEST(RotatedScan, PointsBeyondCapacityAreCountedAsWithACopy) {
  Capacities c;
  c.max_points = 1500;
  std::vector<float> xyz;
  testing::add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);  // 2500 points
  const Eigen::Matrix3f r = rotation(0.4f, -0.2f, 0.1f);
  const std::vector<float> copy = rotated_copy(xyz, r);
  LevelScanner direct(c), rotated(c);
  ScanParams p = params_for(3);
  p.axis = Axis::kX;
  EXPECT_EQ(direct.scan(CloudView::interleaved(copy.data(), copy.size() / 3), p),
            Status::kResourceExhausted);
  EXPECT_EQ(rotated.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p, r),
            Status::kResourceExhausted);
  EXPECT_EQ(rotated.summary().points_over_capacity, 1000u);
  expect_same_scan(direct, rotated);
}

TEST(RotatedScan, WorksOnStridedAndPlanarViews) {
  // Eigen N x 3 (planar channels, stride 1) with a quarter turn about Z: X becomes Y.
  std::vector<float> xyz;
  testing::add_wall_x(xyz, 2.0f, -0.5f, 0.0f, 1.0f, 0.8f, 0.01f, 0.002f);
  const std::size_t n = xyz.size() / 3;
  Eigen::MatrixX3f mx(static_cast<Eigen::Index>(n), 3);
  for (std::size_t i = 0; i < n; ++i) {
    mx.row(static_cast<Eigen::Index>(i)) << xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2];
  }
  const Eigen::Matrix3f r = rotation(0.3f, 0.0f, 0.0f);
  const std::vector<float> copy = rotated_copy(xyz, r);
  ScanParams p = params_for(1);
  p.axis = Axis::kX;
  LevelScanner direct, rotated;
  ASSERT_EQ(direct.scan(CloudView::interleaved(copy.data(), n), p), Status::kOk);
  ASSERT_EQ(rotated.scan(CloudView::from_matrix(mx), p, r), Status::kOk);
  ASSERT_FALSE(direct.planes().empty());
  expect_same_scan(direct, rotated);
}

TEST(RotatedScan, IdentityEqualsThePlainScan) {
  const std::vector<float> xyz = testing::random_cloud(11, 300);
  const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
  LevelScanner plain, turned;
  ASSERT_EQ(plain.scan(view, params_for(2)), Status::kOk);
  ASSERT_EQ(turned.scan(view, params_for(2), Eigen::Matrix3f::Identity()), Status::kOk);
  expect_same_scan(plain, turned);
}

// rescan() sweeps the last scan's sorted points with new image parameters: it must give exactly
// what a fresh scan of the same points with them gives, plain or rotated, with non-finite points,
// a given range and points beyond capacity counted as the first scan counted them.
TEST(Rescan, EqualsAFreshScanOfTheSamePoints) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> angle(-0.5f, 0.5f);
  Capacities c;
  c.max_points = 1200;
  std::size_t planes = 0;
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed, 300);
    const float nan = std::numeric_limits<float>::quiet_NaN();
    xyz.insert(xyz.begin() + 12, {nan, 1.0f, 1.0f, 0.0f, std::numeric_limits<float>::infinity(), 0.0f});
    const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
    const Eigen::Matrix3f r = rotation(angle(rng), angle(rng), angle(rng));
    const bool turned = seed % 2 == 0;
    ScanParams first = params_for(seed);
    first.project_from_origin = seed % 3 != 0;  // float mode: projected, or footprints
    first.footprint_rad = first.project_from_origin ? 0.0f : 0.003f;
    first.qD_m = 0.04f;
    if (seed % 4 == 1) {
      first.has_range = true;
      first.range_lo_m = -1.0f;
      first.range_hi_m = 1.5f;
    }
    LevelScanner again(c);
    auto scan = [&](LevelScanner& s, const ScanParams& p) { return turned ? s.scan(view, p, r) : s.scan(view, p); };
    ASSERT_NE(scan(again, first), Status::kInvalidArgument) << "seed " << seed;
    for (int k = 0; k < 4; ++k) {  // several rescans of the one sort
      ScanParams p = first;
      p.qD_m = 0.006f + 0.004f * static_cast<float>(k);
      p.close_px = k % 3;
      p.open_px = (k + 1) % 2;
      p.footprint_rad = k % 2 == 0 ? 0.004f : first.footprint_rad;
      p.label_points = k != 1;
      p.fill_holes_max_m2 = k == 2 ? 0.003f : 0.0f;
      LevelScanner fresh(c);
      const Status sf = scan(fresh, p);
      ASSERT_EQ(again.rescan(p), sf) << "seed " << seed << " k " << k;
      expect_same_scan(fresh, again);
      EXPECT_EQ(again.summary().points_rejected, 2u);
      planes += fresh.planes().size();
    }
  }
  // The clouds do contain planes: 67 over the rescans with gcc, 39 with clang (random_cloud's
  // draws are arguments of one call, whose order the compilers choose differently).
  EXPECT_GT(planes, 24u);
}

TEST(Rescan, RefusesWhatWouldSortThePointsOtherwiseAndKeepsTheLastScan) {
  std::vector<float> xyz;
  testing::add_wall_x(xyz, 1.0f, 0.0f, 0.0f, 0.5f, 0.5f, 0.01f);
  const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
  ScanParams p = params_for(1);
  p.axis = Axis::kX;
  p.project_from_origin = true;
  LevelScanner s;
  EXPECT_EQ(s.rescan(p), Status::kInvalidArgument);  // nothing scanned yet
  ScanParams tick = p;
  tick.project_from_origin = false;
  ASSERT_EQ(s.scan(view, tick), Status::kOk);
  EXPECT_EQ(s.rescan(p), Status::kInvalidArgument);  // tick mode: sorted for one qD
  ASSERT_EQ(s.scan(view, p), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  const float area = s.planes()[0].area_m2;
  ScanParams other = p;
  other.lvlS_m = 0.03f;  // other levels
  EXPECT_EQ(s.rescan(other), Status::kInvalidArgument);
  other = p;
  other.axis = Axis::kY;
  EXPECT_EQ(s.rescan(other), Status::kInvalidArgument);
  other = p;
  other.has_range = true;
  other.range_lo_m = 0.5f;
  other.range_hi_m = 2.0f;
  EXPECT_EQ(s.rescan(other), Status::kInvalidArgument);
  EXPECT_EQ(s.rescan(tick), Status::kInvalidArgument);  // would be tick mode from scratch
  other = p;
  other.qD_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(s.rescan(other), Status::kInvalidArgument);
  ASSERT_EQ(s.planes().size(), 1u);  // the last scan's results stay
  EXPECT_EQ(s.planes()[0].area_m2, area);
  EXPECT_EQ(s.params().qD_m, p.qD_m);
  // A scan that fails to sort (its range too long for the levels) leaves nothing to rescan.
  std::vector<float> far = xyz;
  far.insert(far.end(), {1.0e9f, 0.0f, 0.0f});
  ASSERT_EQ(s.scan(CloudView::interleaved(far.data(), far.size() / 3), p), Status::kOutOfRange);
  EXPECT_EQ(s.rescan(p), Status::kInvalidArgument);
}

TEST(LabelScratch, IsSizedForTheCapacitiesAndDoesNotLeakIntoScans) {
  Capacities c;
  c.max_image_pixels = 1u << 19;
  c.max_image_side = 1024;
  c.max_components_per_level = 300;
  LevelScanner s(c);
  const LevelScanner::LabelScratch scratch = s.label_scratch();
  EXPECT_GE(scratch.runs.size(), c.max_image_pixels / 8u);
  EXPECT_EQ(scratch.parent.size(), scratch.runs.size());
  EXPECT_GE(scratch.row_first_run.size(), c.max_image_side + 1u);
  EXPECT_EQ(scratch.shapes.size(), c.max_components_per_level);
  EXPECT_GE(scratch.image_words.size(), BitImage::words_for(256, 256));

  // The owner labels an image of its own with it, then scans: the scan does not depend on what
  // the owner left there.
  const std::vector<float> xyz = testing::random_cloud(5, 300);
  const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
  LevelScanner reference(c);
  ASSERT_EQ(reference.scan(view, params_for(5)), Status::kOk);
  ASSERT_EQ(s.scan(view, params_for(5)), Status::kOk);
  BitImage img(scratch.image_words.data(), 256, 256);
  img.clear();
  for (std::uint32_t y = 0; y < 256; y += 16) {
    for (std::uint32_t x = 0; x < 256; x += 16) img.set(x, y);
  }
  Labelling out;
  ASSERT_EQ(label_components(img, scratch.runs, scratch.parent, scratch.row_first_run,
                             scratch.shapes, out),
            Status::kOk);
  EXPECT_EQ(out.components, 256u);
  std::memset(scratch.parent.data(), 0xA5, scratch.parent.size() * sizeof(std::uint32_t));
  ASSERT_EQ(s.scan(view, params_for(5)), Status::kOk);
  expect_same_scan(reference, s);
}

/// The same points as three separate channels (stride 1): the scanner's generic passes, where an
/// interleaved x y z array takes its vector passes.
struct Channels {
  std::vector<float> x, y, z;
  explicit Channels(const std::vector<float>& xyz) {
    for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
      x.push_back(xyz[i]);
      y.push_back(xyz[i + 1]);
      z.push_back(xyz[i + 2]);
    }
  }
  CloudView view() const { return CloudView(x.data(), y.data(), z.data(), x.size(), 1); }
};

TEST(ScanPaths, InterleavedAndChannelViewsGiveIdenticalScans) {
  for (std::uint32_t seed = 1; seed <= 24; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed, 300 + seed);  // every n mod 4
    if (seed % 3 == 1) {  // non-finite points: the vector pass hands over to the exact one
      const float nan = std::numeric_limits<float>::quiet_NaN();
      xyz.insert(xyz.begin() + 42, {0.5f, nan, 0.5f, std::numeric_limits<float>::infinity(), 0.0f, 0.0f});
    }
    const Channels channels(xyz);
    const ScanParams p = params_for(seed);
    LevelScanner interleaved, separate;
    const Status si = interleaved.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p);
    ASSERT_EQ(si, Status::kOk) << "seed " << seed;
    ASSERT_EQ(separate.scan(channels.view(), p), si) << "seed " << seed;
    EXPECT_EQ(interleaved.summary().points_rejected, seed % 3 == 1 ? 2u : 0u) << "seed " << seed;
    expect_same_scan(interleaved, separate);
  }
}

// scan(cloud, params, R) of an interleaved array computes (k, u, v) a point a vector in pass 1 and
// in the scatter; channel views take the scalar passes. Both must give the same bits: with
// non-finite points, every n mod 4, float mode (projection: pass 1 without the reach), and +0 and
// -0 both the least k (the first one seen must win, as in the scalar pass).
TEST(RotatedScan, InterleavedAndChannelViewsGiveIdenticalScans) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> angle(-3.1f, 3.1f);
  for (std::uint32_t seed = 1; seed <= 16; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed, 300 + seed);
    if (seed % 3 == 1) {
      const float nan = std::numeric_limits<float>::quiet_NaN();
      xyz.insert(xyz.begin() + 42, {0.5f, nan, 0.5f, std::numeric_limits<float>::infinity(), 0.0f, 0.0f});
    }
    const Eigen::Matrix3f r = rotation(angle(rng), angle(rng), angle(rng));
    const Channels channels(xyz);
    ScanParams p = params_for(seed);
    p.project_from_origin = seed % 4 == 3;
    LevelScanner interleaved, separate;
    const Status si = interleaved.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p, r);
    ASSERT_EQ(separate.scan(channels.view(), p, r), si) << "seed " << seed;
    EXPECT_EQ(interleaved.summary().points_rejected, seed % 3 == 1 ? 2u : 0u) << "seed " << seed;
    expect_same_scan(interleaved, separate);
  }
  for (const bool negative_first : {true, false}) {
    std::vector<float> xyz;
    testing::add_wall_x(xyz, 0.01f, 0.0f, 0.0f, 0.3f, 0.2f, 0.02f, 0.002f);
    for (const std::size_t i : {std::size_t{1}, std::size_t{4}}) {  // k = x + (-0) + (-0) = x
      xyz[3 * i] = (i == 1) == negative_first ? -0.0f : 0.0f;
      xyz[3 * i + 1] = xyz[3 * i + 2] = -0.0f;
    }
    const Channels channels(xyz);
    const Eigen::Matrix3f r = Eigen::Matrix3f::Identity();
    LevelScanner interleaved, separate;
    ASSERT_EQ(interleaved.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), ScanParams{}, r), Status::kOk);
    ASSERT_EQ(separate.scan(channels.view(), ScanParams{}, r), Status::kOk);
    EXPECT_EQ(std::signbit(interleaved.summary().range_lo_m), negative_first);
    EXPECT_EQ(std::signbit(separate.summary().range_lo_m), negative_first);
    expect_same_scan(interleaved, separate);
  }
}

// Tick-mode levels look components up in a byte label image kept in the per-point scratch words
// when it fits there (a pixel a byte); with room for just the points it often does not, and the
// run lookups take over: the results must not change.
TEST(ScanPaths, LevelsTooLargeForTheLabelImageGiveTheSameScan) {
  Capacities roomy;
  roomy.max_points = 1u << 19;  // 2 MB of scratch words: every label image fits
  roomy.max_image_pixels = 1u << 22;
  roomy.max_image_side = 2048;
  LevelScanner large(roomy);
  std::size_t fallback_planes = 0;
  for (std::uint32_t seed = 1; seed <= 12; ++seed) {
    const std::vector<float> xyz = testing::random_cloud(seed, 300);
    const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
    const ScanParams p = params_for(seed);  // the clutter spreads levels over metres of pixels
    Capacities tight = roomy;
    tight.max_points = static_cast<std::uint32_t>(view.size());
    LevelScanner small(tight);
    ASSERT_EQ(small.scan(view, p), large.scan(view, p)) << "seed " << seed;
    expect_same_scan(small, large);
    for (const PlaneStats& ps : small.planes()) {
      if (std::size_t{ps.image_width} * ps.image_height > 4 * view.size()) ++fallback_planes;
    }
  }
  EXPECT_GT(fallback_planes, 0u);  // some planes did come from levels without a label image
}

// Of +0 and -0 as the least k, the range keeps the first point's, as one sequential pass does;
// the vector pass 1 sees them in lanes (point 1 in lane 3, point 4 in lane 0), not in order.
TEST(ScanPaths, AZeroRangeEndKeepsTheSignOfTheFirstZero) {
  for (const bool negative_first : {true, false}) {
    std::vector<float> xyz;
    testing::add_wall_x(xyz, 0.01f, 0.0f, 0.0f, 0.3f, 0.2f, 0.02f, 0.002f);
    xyz[3 * 1] = negative_first ? -0.0f : 0.0f;
    xyz[3 * 4] = negative_first ? 0.0f : -0.0f;
    const Channels channels(xyz);
    ScanParams p;
    LevelScanner interleaved, separate;
    ASSERT_EQ(interleaved.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p), Status::kOk);
    ASSERT_EQ(separate.scan(channels.view(), p), Status::kOk);
    EXPECT_EQ(interleaved.summary().range_lo_m, 0.0f);
    EXPECT_EQ(std::signbit(interleaved.summary().range_lo_m), negative_first);
    EXPECT_EQ(std::signbit(separate.summary().range_lo_m), negative_first);
    expect_same_scan(interleaved, separate);
  }
}

}  // namespace
}  // namespace levelscan
