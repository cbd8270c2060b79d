// Proves that a whole decomposition allocates nothing once the workspace exists: every
// allocation function of this binary is replaced by a counting one (tests/support/alloc_counter),
// and begin, the sweep over every orientation, absorb, finish, render_plane and plane_points must
// count zero.
#include <gtest/gtest.h>

#include <cstdlib>
#include <vector>

#include "alloc_counter.hpp"
#include "decompose_fixtures.hpp"
#include "levelscan/core/decompose.hpp"
#include "paper_cloud.hpp"

namespace levelscan {
namespace {

TEST(DecomposeNoAllocation, WholeDecompositionsAllocateNothing) {
  const std::vector<float> paper = testing::to_metres(testing::make_paper_cloud().xyz_cm);
  std::vector<float> noisy = paper;
  for (std::size_t i = 0; i < noisy.size(); i += 7) noisy[i] += 0.01f * static_cast<float>(i % 5);
  const std::size_t n = paper.size() / 3;
  Decomposer a(testing::caps_for(n)), b(testing::caps_for(n));  // all allocation happens here
  std::vector<std::uint64_t> words(1 << 16);
  std::vector<std::uint32_t> idx(n);
  long planes = 0;
  const std::size_t before = test::allocation_count();
  const std::vector<float>* clouds[] = {&paper, &noisy};
  for (const std::vector<float>* c : clouds) {
    for (float step : {20.0f, 45.0f}) {
      const CloudView view = CloudView::interleaved(c->data(), n);
      const DecomposeParams p = testing::paper_params(step);
      if (a.begin(view, p) != Status::kOk || b.begin(view, p) != Status::kOk) std::abort();
      const std::uint32_t half = a.orientation_count() / 2;
      if (a.scan_orientations(0, half) != Status::kOk) std::abort();
      if (b.scan_orientations(half, a.orientation_count() - half) != Status::kOk) std::abort();
      if (a.absorb(b) != Status::kOk || a.finish() != Status::kOk) std::abort();
      for (const DecomposedPlane& pl : a.planes()) {
        BitImage img;
        if (a.render_plane(static_cast<std::uint16_t>(pl.number - 1), Span<std::uint64_t>(words), img) !=
            Status::kOk) {
          std::abort();
        }
        (void)a.plane_points(static_cast<std::uint16_t>(pl.number - 1), Span<std::uint32_t>(idx));
      }
      planes += static_cast<long>(a.planes().size());
    }
  }
  // Bad input on the same workspace allocates nothing either.
  DecomposeParams bad = testing::paper_params();
  bad.step_h_deg = 0;
  if (a.begin(CloudView::interleaved(paper.data(), n), bad) != Status::kInvalidArgument) std::abort();
  const std::size_t allocations = test::allocation_count() - before;
  EXPECT_EQ(allocations, 0u);
  EXPECT_GT(planes, 8);  // the decompositions found planes
}

}  // namespace
}  // namespace levelscan

int main(int argc, char** argv) {
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
