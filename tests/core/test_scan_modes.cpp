// The level scanner's two internal paths: tick mode (in-plane coordinates as integer sub-pixel
// ticks, the default for plain scans) and float mode (coordinates as given: projection,
// footprints, or clouds 2^15 pixels or more from 0). Both must match the slow reference.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "cloud_builders.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "reference_scan.hpp"

namespace levelscan {
namespace {

ScanParams random_params(std::uint32_t seed, std::mt19937& prm) {
  ScanParams p;
  p.axis = static_cast<Axis>(seed % 3);
  p.lvlS_m = std::uniform_real_distribution<float>(0.01f, 0.05f)(prm);
  p.qD_m = std::uniform_real_distribution<float>(0.01f, 0.03f)(prm);
  p.close_px = static_cast<int>(seed % 3);
  p.open_px = static_cast<int>((seed / 3) % 2);
  p.min_area_m2 = 0.01f;
  p.min_points = 5;
  return p;
}

/// Compares a scan with the reference; mean_tol_m covers the float rounding of the output at the
/// cloud's distance from 0.
std::size_t expect_matches_reference(const std::vector<float>& xyz, const ScanParams& p,
                                     double mean_tol_m, std::uint32_t seed) {
  LevelScanner s;
  EXPECT_EQ(s.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p), Status::kOk);
  const auto ref = testing::reference_scan(xyz, p);
  EXPECT_EQ(s.planes().size(), ref.size()) << "seed " << seed;
  if (s.planes().size() != ref.size()) return 0;
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const PlaneStats& a = s.planes()[i];
    const testing::RefPlane& r = ref[i];
    EXPECT_EQ(a.points, r.points) << "seed " << seed << " plane " << i;
    EXPECT_EQ(a.pixels, r.pixels) << "seed " << seed << " plane " << i;
    EXPECT_NEAR(a.raster_area_m2, r.raster_area_m2, 1e-6);
    for (int d = 0; d < 3; ++d) {
      EXPECT_NEAR(a.mean_m[d], r.mean[d], mean_tol_m) << "seed " << seed << " axis " << d;
      EXPECT_NEAR(a.std_m[d], r.std[d], 2e-5) << "seed " << seed << " axis " << d;
    }
  }
  return ref.size();
}

TEST(ScanModes, CloudsFarFromTheOriginTakeTheFloatPathAndMatchTheReference) {
  // 1 km out along both image axes: |c / qD| > 2^15 pixels for every qD drawn (<= 3 cm), so the
  // scanner must fall back to float mode. Float output at 1 km has an ulp of 6e-5 m.
  std::mt19937 prm(5);
  std::size_t compared = 0;
  for (std::uint32_t seed = 1; seed <= 20; ++seed) {
    std::vector<float> xyz = testing::random_cloud(seed, 200);
    const ScanParams p = random_params(seed, prm);
    const int k = static_cast<int>(p.axis);
    for (std::size_t i = 0; i < xyz.size(); i += 3) {
      for (int d = 0; d < 3; ++d) {
        if (d != k) xyz[i + static_cast<std::size_t>(d)] += 1000.0f;
      }
    }
    compared += expect_matches_reference(xyz, p, 1e-4, seed);
  }
  EXPECT_GT(compared, 20u);
}

TEST(ScanModes, FloatModeStripesAcrossImageWordsMatchTheReference) {
  // Float mode (1 km out) over a dense level of vertical stripes 1 to 130 pixels wide, one empty
  // column apart: several runs share an image word, others span two or three, and each row holds
  // all of them. The accumulation finds each point's run through a per-word index of the runs,
  // and a window this dense is plotted a byte a pixel; both must give the reference's planes.
  const std::uint32_t widths[] = {1, 2, 3, 1, 63, 64, 65, 2, 130, 1, 5, 7, 1, 1};
  constexpr double kQd = 0.01;
  constexpr std::uint32_t kRows = 24;
  std::vector<float> xyz;
  std::uint32_t x0 = 3;
  for (const std::uint32_t w : widths) {
    for (std::uint32_t x = x0; x < x0 + w; ++x) {
      for (std::uint32_t y = 0; y < kRows; ++y) {
        for (const double d : {0.3, 0.7}) {  // two points a pixel, well inside it
          xyz.push_back(static_cast<float>(1000.0 + (x + d) * kQd));
          xyz.push_back(static_cast<float>(1000.0 + (y + 1.0 - d) * kQd));
          xyz.push_back(0.5f + 0.001f * static_cast<float>(y % 3));
        }
      }
    }
    x0 += w + 1;
  }
  ScanParams p;
  p.axis = Axis::kZ;
  p.qD_m = static_cast<float>(kQd);
  p.close_px = 0;
  p.open_px = 0;
  p.min_area_m2 = 0.001f;
  p.min_points = 5;
  EXPECT_EQ(expect_matches_reference(xyz, p, 1e-4, 0), std::size(widths));
}

TEST(ScanModes, BoxesHoldThePointsToWithinATick) {
  // Tick mode reports the in-plane box in sub-pixel ticks of qD / 2^16: it may stick out of the
  // points' own box by at most a tick (plus the float rounding of the result), never less.
  std::vector<float> xyz;
  testing::add_wall_x(xyz, 2.0f, -0.731f, 0.113f, 1.2f, 0.9f, 0.01f, 0.003f);
  ScanParams p;
  p.qD_m = 0.02f;
  LevelScanner s;
  ASSERT_EQ(s.scan(CloudView::interleaved(xyz.data(), xyz.size() / 3), p), Status::kOk);
  ASSERT_EQ(s.planes().size(), 1u);
  const PlaneStats& pl = s.planes()[0];
  float ymin = 1e9f, ymax = -1e9f, zmin = 1e9f, zmax = -1e9f;
  for (std::size_t i = 0; i < xyz.size(); i += 3) {
    ymin = std::min(ymin, xyz[i + 1]);
    ymax = std::max(ymax, xyz[i + 1]);
    zmin = std::min(zmin, xyz[i + 2]);
    zmax = std::max(zmax, xyz[i + 2]);
  }
  const double tick = 0.02 / 65536 + 2e-7, ulp = 2e-7;
  auto d = [](float f) { return static_cast<double>(f); };
  EXPECT_LE(d(pl.bbox_min_m.y()), d(ymin) + ulp);
  EXPECT_GE(d(pl.bbox_min_m.y()), d(ymin) - tick);
  EXPECT_GE(d(pl.bbox_max_m.y()), d(ymax) - ulp);
  EXPECT_LE(d(pl.bbox_max_m.y()), d(ymax) + tick);
  EXPECT_LE(d(pl.bbox_min_m.z()), d(zmin) + ulp);
  EXPECT_GE(d(pl.bbox_min_m.z()), d(zmin) - tick);
  EXPECT_GE(d(pl.bbox_max_m.z()), d(zmax) - ulp);
  EXPECT_LE(d(pl.bbox_max_m.z()), d(zmax) + tick);
}

TEST(ScanModes, FramesTooWideForFloatOrderedExtremesGiveTheSameStatistics) {
  // Tick mode's accumulation takes the per-component minima and maxima of its frame-relative
  // sub-pixel ticks as float bits while max(width, height) <= 32512 pixels, and as integers in a
  // wider frame. A point 16.3 m to the left of a strip of wall at y = 16 m (qD 1 mm) widens its
  // level's frame to ~32,700 pixels when it lies in the wall's level (a), not when it lies in
  // another (b); the wall's far end is then beyond pixel 32512 of the frame, where float bits
  // would no longer order. The wall's statistics must be the same (the box and variance are exact
  // integer results on the absolute grid; the mean is rounded after a frame-relative sum).
  auto cloud = [](float outlier_x) {
    std::vector<float> xyz;
    testing::add_wall_x(xyz, 2.0f, 15.9869f, 0.0007f, 0.4f, 0.0045f, 0.0009f, 0.002f);
    xyz.insert(xyz.end(), {outlier_x, -16.3f, 0.002f});
    return xyz;
  };
  ScanParams p;
  p.qD_m = 0.001f;
  p.close_px = 0;
  p.open_px = 0;
  p.min_area_m2 = 0.0005f;
  Capacities c;
  c.max_image_side = kMaxImageSideLimit;
  c.max_image_pixels = 1u << 20;
  c.max_points = 1u << 17;  // a label image of the wide frame fits the scratch words
  const std::vector<float> wide = cloud(2.0f), narrow = cloud(2.5f);
  LevelScanner a(c), b(c);
  ASSERT_EQ(a.scan(CloudView::interleaved(wide.data(), wide.size() / 3), p), Status::kOk);
  ASSERT_EQ(b.scan(CloudView::interleaved(narrow.data(), narrow.size() / 3), p), Status::kOk);
  ASSERT_EQ(a.planes().size(), 1u);
  ASSERT_EQ(b.planes().size(), 1u);
  const PlaneStats& pa = a.planes()[0];
  const PlaneStats& pb = b.planes()[0];
  ASSERT_GT(pa.image_width, 32600u);  // the integer path, the wall's end beyond pixel 32512
  ASSERT_LT(pb.image_width, 1000u);   // the float-ordered path
  EXPECT_EQ(pa.points, pb.points);
  EXPECT_GT(pa.points, 1000u);
  EXPECT_EQ(pa.pixels, pb.pixels);
  EXPECT_EQ(pa.area_m2, pb.area_m2);
  for (int d = 0; d < 3; ++d) {
    EXPECT_EQ(pa.bbox_min_m[d], pb.bbox_min_m[d]) << d;
    EXPECT_EQ(pa.bbox_max_m[d], pb.bbox_max_m[d]) << d;
    EXPECT_EQ(pa.var_m2[d], pb.var_m2[d]) << d;
    EXPECT_NEAR(pa.mean_m[d], pb.mean_m[d], 1e-6) << d;
  }
  EXPECT_EQ(a.labels()[0], 0);
  EXPECT_EQ(b.labels()[0], 0);
}

}  // namespace
}  // namespace levelscan
