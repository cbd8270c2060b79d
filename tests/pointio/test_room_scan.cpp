// A real binary_compressed PCD (PCL's room_scan1, BSD data) against its text export.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "levelscan/sim/point_io.hpp"
#include "pointio_test_files.hpp"

namespace levelscan::sim {
namespace {

const std::string kDir = LEVELSCAN_POINTIO_DATA_DIR;

TEST(RoomScan, MatchesItsTextExport) {
  const ReadResult r = read_points(kDir + "/room_scan1.pcd");
  ASSERT_TRUE(r.ok()) << r.error;
  const std::string check = testing::read_bytes(kDir + "/room_scan1_check.txt");
  ASSERT_FALSE(check.empty());

  std::size_t count = 0;
  long long sum[3] = {0, 0, 0};
  std::size_t samples = 0;
  std::size_t pos = 0;
  while (pos < check.size()) {
    const std::size_t end = check.find('\n', pos);
    const std::string line = check.substr(pos, end - pos);
    pos = end == std::string::npos ? check.size() : end + 1;
    if (line.empty() || line[0] == '#') continue;
    if (std::sscanf(line.c_str(), "count %zu", &count) == 1) continue;
    if (std::sscanf(line.c_str(), "sum_1e-4 %lld %lld %lld", &sum[0], &sum[1], &sum[2]) == 3) {
      continue;
    }
    std::size_t i = 0;
    double x = 0, y = 0, z = 0;
    ASSERT_EQ(std::sscanf(line.c_str(), "%zu %lf %lf %lf", &i, &x, &y, &z), 4) << line;
    ASSERT_LT(i, r.cloud.size());
    const double want[3] = {x, y, z};
    for (std::size_t a = 0; a < 3; ++a) {
      // 4 decimals: within half a unit of 1e-4, plus float and parse slack.
      EXPECT_NEAR(static_cast<double>(r.cloud.xyz[3 * i + a]), want[a], 0.5e-4 + 1e-6)
          << "point " << i << " axis " << a;
    }
    ++samples;
  }
  EXPECT_EQ(samples, 2150u);  // 1000 + every 97th of the rest
  ASSERT_EQ(count, 112586u);
  EXPECT_EQ(r.cloud.size(), count);
  EXPECT_EQ(r.stats.points_read, count);
  EXPECT_EQ(r.stats.nan_skipped, 0u);
  // Every point, through the sums: each rounded coordinate matches the export's except, at
  // most, a few that sit within float error of a rounding tie (one unit each).
  for (std::size_t a = 0; a < 3; ++a) {
    long long s = 0;
    for (std::size_t i = 0; i < r.cloud.size(); ++i) {
      s += std::llround(static_cast<double>(r.cloud.xyz[3 * i + a]) * 1e4);
    }
    EXPECT_LE(std::llabs(s - sum[a]), 10) << "axis " << a;
  }
}

TEST(RoomScan, BoundingBoxAsDocumented) {
  const ReadResult r = read_points(kDir + "/room_scan1.pcd");
  ASSERT_TRUE(r.ok()) << r.error;
  float lo[3] = {1e9f, 1e9f, 1e9f};
  float hi[3] = {-1e9f, -1e9f, -1e9f};
  for (std::size_t i = 0; i < r.cloud.size(); ++i) {
    for (std::size_t a = 0; a < 3; ++a) {
      lo[a] = std::min(lo[a], r.cloud.xyz[3 * i + a]);
      hi[a] = std::max(hi[a], r.cloud.xyz[3 * i + a]);
    }
  }
  EXPECT_NEAR(lo[0], -13.800, 1e-3);
  EXPECT_NEAR(hi[0], 15.447, 1e-3);
  EXPECT_NEAR(lo[1], -6.493, 1e-3);
  EXPECT_NEAR(hi[1], 7.980, 1e-3);
  EXPECT_NEAR(lo[2], -1.352, 1e-3);
  EXPECT_NEAR(hi[2], 1.709, 1e-3);
}

TEST(RoomScan, RewrittenInEveryEncodingReadsBackIdentically) {
  const ReadResult r = read_points(kDir + "/room_scan1.pcd");
  ASSERT_TRUE(r.ok()) << r.error;
  testing::ScratchDir dir;
  const CloudView view = r.cloud.view();
  const std::string c = dir.file("c.pcd");
  const std::string p = dir.file("p.ply");
  ASSERT_TRUE(write_pcd(c, view, PcdEncoding::kBinaryCompressed).ok());
  ASSERT_TRUE(write_ply(p, view, PlyEncoding::kBinaryBigEndian).ok());
  EXPECT_TRUE(testing::same_bits(read_points(c).cloud.xyz, r.cloud.xyz));
  EXPECT_TRUE(testing::same_bits(read_points(p).cloud.xyz, r.cloud.xyz));
}

}  // namespace
}  // namespace levelscan::sim
