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

}  // namespace
}  // namespace levelscan
