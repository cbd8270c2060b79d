// Proves that scans allocate nothing once the workspace exists: every allocation function of
// this binary is replaced by a counting one (tests/support/alloc_counter), and scans of several
// clouds must count zero.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"
#include "cloud_builders.hpp"
#include "levelscan/core/level_scanner.hpp"

namespace levelscan {
namespace {

TEST(NoAllocation, WholeScansOfSeveralCloudsAllocateNothing) {
  std::vector<std::vector<float>> clouds;
  for (std::uint32_t seed = 1; seed <= 8; ++seed) clouds.push_back(testing::random_cloud(seed, 500));
  std::vector<float> wall;
  testing::add_wall_x(wall, 3.0f, -2.0f, -1.0f, 4.0f, 2.5f, 0.01f, 0.005f);
  clouds.push_back(wall);
  clouds.push_back({});
  clouds.push_back({1.0f, 2.0f, 3.0f});
  LevelScanner scanner;  // all allocation happens here
  ScanParams p;
  p.lvlS_m = 0.02f;
  p.qD_m = 0.01f;
  std::vector<std::uint64_t> words(1 << 16);
  std::vector<std::uint32_t> idx(1 << 16);
  Eigen::Matrix3f turn;  // 30 degrees about Z
  turn << 0.8660254f, -0.5f, 0.0f, 0.5f, 0.8660254f, 0.0f, 0.0f, 0.0f, 1.0f;
  const std::size_t before = test::allocation_count();
  for (int round = 0; round < 2; ++round) {
    for (const auto& c : clouds) {
      for (Axis a : {Axis::kX, Axis::kY, Axis::kZ}) {
        p.axis = a;
        const Status s = scanner.scan(CloudView::interleaved(c.data(), c.size() / 3), p);
        if (s != Status::kOk) std::abort();
        const Status sr = scanner.scan(CloudView::interleaved(c.data(), c.size() / 3), p, turn);
        if (sr != Status::kOk) std::abort();
        if (!scanner.planes().empty()) {
          BitImage img;
          (void)scanner.render_plane(0, Span<std::uint64_t>(words), img);
          (void)scanner.plane_points(0, Span<std::uint32_t>(idx));
        }
      }
    }
  }
  const std::size_t allocations = test::allocation_count() - before;
  EXPECT_EQ(allocations, 0u);
}

}  // namespace
}  // namespace levelscan

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
