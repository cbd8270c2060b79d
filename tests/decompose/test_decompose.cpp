// The decomposition's API: rotation convention, orientation grid, parameter checks, call order,
// bad input, and results that do not depend on how the orientations are split over workspaces
// or threads.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "decompose_fixtures.hpp"
#include "levelscan/core/decompose.hpp"
#include "levelscan/sim/parallel_decomposer.hpp"
#include "paper_cloud.hpp"

namespace levelscan {
namespace {

using testing::caps_for;
using testing::expect_identical;
using testing::paper_params;

const std::vector<float>& paper_metres() {
  static const std::vector<float> m = testing::to_metres(testing::make_paper_cloud().xyz_cm);
  return m;
}
CloudView paper_view() { return CloudView::interleaved(paper_metres().data(), paper_metres().size() / 3); }

TEST(DecomposeRotation, ScanDirectionIsRTimesEz) {
  for (float h : {0.0f, 30.0f, 90.0f, 180.0f, 275.0f}) {
    for (float v : {0.0f, 5.0f, 73.0f, 90.0f, 135.0f}) {
      const Eigen::Matrix3f r = decompose_rotation(h, v);
      const double hr = static_cast<double>(h) * M_PI / 180.0, vr = static_cast<double>(v) * M_PI / 180.0;
      const Eigen::Vector3f d(static_cast<float>(std::sin(vr) * std::cos(hr)),
                              static_cast<float>(std::sin(vr) * std::sin(hr)),
                              static_cast<float>(std::cos(vr)));
      EXPECT_LT((r.col(2) - d).norm(), 1e-6f) << h << ";" << v;
      EXPECT_LT((r.transpose() * r - Eigen::Matrix3f::Identity()).norm(), 1e-6f);
      EXPECT_NEAR(r.determinant(), 1.0f, 1e-6f);
    }
  }
  // R = Rz(h) * Ry(v): at v = 0, h turns the image axes about z.
  const Eigen::Matrix3f r = decompose_rotation(90.0f, 0.0f);
  EXPECT_LT((r.col(0) - Eigen::Vector3f(0, 1, 0)).norm(), 1e-6f);
  EXPECT_LT((r.col(1) - Eigen::Vector3f(-1, 0, 0)).norm(), 1e-6f);
}

TEST(DecomposeGrid, CountsCoverHalfOpenRanges) {
  Result<OrientationGrid> g = make_orientation_grid(5.0f, 5.0f);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->nh, 72u);
  EXPECT_EQ(g->nv, 36u);
  EXPECT_EQ(g->count(), 2592u);
  EXPECT_EQ(g->at(0).h_deg, 0.0f);
  EXPECT_EQ(g->at(73).h_deg, 5.0f);
  EXPECT_EQ(g->at(73).v_deg, 5.0f);
  EXPECT_EQ(g->at(2591).h_deg, 355.0f);
  EXPECT_EQ(g->at(2591).v_deg, 175.0f);
  g = make_orientation_grid(7.0f, 7.0f);  // 0..357 and 0..175
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->nh, 52u);
  EXPECT_EQ(g->nv, 26u);
  g = make_orientation_grid(360.0f, 180.0f);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->count(), 1u);
  g = make_orientation_grid(0.1f, 0.1f);
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(g->nh, 3600u);
  EXPECT_EQ(g->nv, 1800u);
}

TEST(DecomposeParamsCheck, BadStepsAreInvalidArguments) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (float bad : {0.0f, -5.0f, -0.0f, nan, inf, -inf, 361.0f, 1e-6f}) {
    DecomposeParams p = paper_params();
    p.step_h_deg = bad;
    EXPECT_EQ(validate(p), Status::kInvalidArgument) << "step_h " << bad;
    p = paper_params();
    p.step_v_deg = bad;
    EXPECT_EQ(validate(p), Status::kInvalidArgument) << "step_v " << bad;
    EXPECT_FALSE(make_orientation_grid(bad, 5.0f).ok());
    EXPECT_FALSE(make_orientation_grid(5.0f, bad).ok());
  }
  DecomposeParams p = paper_params();
  p.step_v_deg = 181.0f;
  EXPECT_EQ(validate(p), Status::kInvalidArgument);
  EXPECT_EQ(validate(paper_params()), Status::kOk);
}

TEST(DecomposeParamsCheck, BadMergeAndScanParametersAreInvalidArguments) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto expect_bad = [](DecomposeParams p, const char* what) {
    EXPECT_EQ(validate(p), Status::kInvalidArgument) << what;
    Decomposer d(caps_for(paper_metres().size() / 3));
    EXPECT_EQ(d.begin(paper_view(), p), Status::kInvalidArgument) << what;
    EXPECT_EQ(d.summary().status, Status::kInvalidArgument) << what;
    EXPECT_EQ(d.scan_orientations(0, 1), Status::kInvalidArgument) << what;
    EXPECT_EQ(d.finish(), Status::kInvalidArgument) << what;
    EXPECT_TRUE(d.planes().empty());
  };
  DecomposeParams p = paper_params();
  p.merge_angle_deg = -1;
  expect_bad(p, "merge angle < 0");
  p = paper_params();
  p.merge_angle_deg = 91;
  expect_bad(p, "merge angle > 90");
  p = paper_params();
  p.merge_overlap = 0;
  expect_bad(p, "overlap 0");
  p = paper_params();
  p.merge_overlap = nan;
  expect_bad(p, "overlap NaN");
  p = paper_params();
  p.merge_slab_m = -0.01f;
  expect_bad(p, "slab < 0");
  p = paper_params();
  p.scan.lvlS_m = 0;
  expect_bad(p, "lvlS 0");
  p = paper_params();
  p.scan.qD_m = nan;
  expect_bad(p, "qD NaN");
  p = paper_params();
  p.scan.lvlRS = 0.5f;
  expect_bad(p, "lvlRS < 1");
  p = paper_params();
  p.step_h_deg = 0;
  expect_bad(p, "step 0");
}

TEST(DecomposeApi, InvalidCapacitiesRefuseEverything) {
  DecomposeCapacities c = caps_for(100);
  c.max_candidates = 0;
  Decomposer d(c);
  EXPECT_FALSE(d.ok());
  EXPECT_EQ(d.begin(paper_view(), paper_params()), Status::kInvalidArgument);
  c = caps_for(100);
  c.scan.max_points = 0;
  Decomposer e(c);
  EXPECT_FALSE(e.ok());
  EXPECT_EQ(e.run(paper_view(), paper_params()), Status::kInvalidArgument);
}

TEST(DecomposeApi, CallOrderAndRangesAreChecked) {
  Decomposer d(caps_for(paper_metres().size() / 3));
  EXPECT_EQ(d.scan_orientations(0, 1), Status::kInvalidArgument);  // before begin
  EXPECT_EQ(d.finish(), Status::kInvalidArgument);
  ASSERT_EQ(d.begin(paper_view(), paper_params(60.0f)), Status::kOk);
  EXPECT_EQ(d.orientation_count(), 18u);
  EXPECT_EQ(d.scan_orientations(18, 1), Status::kOutOfRange);
  EXPECT_EQ(d.scan_orientations(10, 9), Status::kOutOfRange);
  EXPECT_EQ(d.scan_orientations(19, 0), Status::kOutOfRange);
  EXPECT_EQ(d.scan_orientations(18, 0), Status::kOk);
  EXPECT_EQ(d.absorb(d), Status::kInvalidArgument);
  ASSERT_EQ(d.scan_orientations(0, 18), Status::kOk);
  ASSERT_EQ(d.finish(), Status::kOk);
  EXPECT_EQ(d.finish(), Status::kInvalidArgument);
  EXPECT_EQ(d.scan_orientations(0, 1), Status::kInvalidArgument);  // after finish
  EXPECT_GT(d.planes().size(), 0u);
  BitImage img;
  std::vector<std::uint64_t> small(1);
  EXPECT_EQ(d.render_plane(0, Span<std::uint64_t>(small), img), Status::kResourceExhausted);
  EXPECT_EQ(d.render_plane(999, Span<std::uint64_t>(small), img), Status::kNotFound);
  EXPECT_EQ(d.plane_points(999, Span<std::uint32_t>()), 0u);
}

TEST(DecomposeApi, AbsorbRefusesADifferentCloudOrGrid) {
  const auto n = paper_metres().size() / 3;
  Decomposer a(caps_for(n)), b(caps_for(n)), c(caps_for(n));
  ASSERT_EQ(a.begin(paper_view(), paper_params(30.0f)), Status::kOk);
  ASSERT_EQ(b.begin(paper_view().slice(0, n - 1), paper_params(30.0f)), Status::kOk);
  EXPECT_EQ(a.absorb(b), Status::kInvalidArgument);
  ASSERT_EQ(c.begin(paper_view(), paper_params(45.0f)), Status::kOk);
  EXPECT_EQ(a.absorb(c), Status::kInvalidArgument);
  Decomposer fresh(caps_for(n));
  EXPECT_EQ(a.absorb(fresh), Status::kInvalidArgument);  // never begun
}

TEST(DecomposeInput, EmptyAndSinglePointClouds) {
  Decomposer d(caps_for(16));
  EXPECT_EQ(d.run(CloudView(), paper_params(30.0f)), Status::kOk);
  EXPECT_TRUE(d.planes().empty());
  EXPECT_EQ(d.summary().orientations_scanned, d.orientation_count());
  const float one[3] = {1.0f, 2.0f, 3.0f};
  EXPECT_EQ(d.run(CloudView::interleaved(one, 1), paper_params(30.0f)), Status::kOk);
  EXPECT_TRUE(d.planes().empty());
  ASSERT_EQ(d.labels().size(), 1u);
  EXPECT_EQ(d.labels()[0], kNoLabel);
}

TEST(DecomposeInput, NanPointsAreCountedAndUnlabelled) {
  std::vector<float> m = paper_metres();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (std::size_t i = 0; i < m.size() / 3; i += 97) m[3 * i + (i % 3)] = nan;
  const std::size_t n = m.size() / 3;
  Decomposer d(caps_for(n));
  ASSERT_EQ(d.run(CloudView::interleaved(m.data(), n), paper_params(30.0f)), Status::kOk);
  std::uint32_t nans = 0;
  for (std::size_t i = 0; i < n; i += 97) {
    ++nans;
    EXPECT_EQ(d.labels()[i], kNoLabel) << i;
  }
  EXPECT_EQ(d.summary().points_rejected, nans);
  EXPECT_GT(d.planes().size(), 0u);
  for (const DecomposedPlane& p : d.planes()) EXPECT_TRUE(p.normal.allFinite() && p.centroid_m.allFinite());
}

TEST(DecomposeInput, PointsBeyondCapacityAreCounted) {
  const std::size_t n = paper_metres().size() / 3;
  Decomposer d(caps_for(n - 100));
  EXPECT_EQ(d.run(paper_view(), paper_params(30.0f)), Status::kResourceExhausted);
  EXPECT_EQ(d.summary().points_over_capacity, 100u);
  EXPECT_EQ(d.summary().points_in, static_cast<std::uint32_t>(n));
  EXPECT_EQ(d.labels().size(), n - 100);
  EXPECT_GT(d.planes().size(), 0u);  // the rest is decomposed
}

TEST(DecomposeInput, TinyCandidatePoolIsCountedNotFatal) {
  const std::size_t n = paper_metres().size() / 3;
  DecomposeCapacities c = caps_for(n);
  c.max_candidates = 4;
  Decomposer d(c);
  EXPECT_EQ(d.run(paper_view(), paper_params(30.0f)), Status::kResourceExhausted);
  EXPECT_GT(d.summary().candidates_dropped, 0u);
  EXPECT_LE(d.summary().candidates_kept, 4u);
}

// Splitting the orientations over workspaces in any way gives the same result as one.
TEST(DecomposeSplit, AnySplitAndAbsorbOrderGivesTheSameResult) {
  const std::size_t n = paper_metres().size() / 3;
  const DecomposeParams p = paper_params(15.0f);
  Decomposer whole(caps_for(n));
  ASSERT_EQ(whole.run(paper_view(), p), Status::kOk);
  ASSERT_GT(whole.planes().size(), 0u);
  const std::uint32_t total = whole.orientation_count();
  for (std::uint32_t cut : {1u, total / 3, total / 2, total - 1}) {
    Decomposer a(caps_for(n)), b(caps_for(n));
    ASSERT_EQ(a.begin(paper_view(), p), Status::kOk);
    ASSERT_EQ(b.begin(paper_view(), p), Status::kOk);
    ASSERT_EQ(b.scan_orientations(cut, total - cut), Status::kOk);  // later half first
    ASSERT_EQ(a.scan_orientations(0, cut), Status::kOk);
    if (cut % 2 == 0) {
      ASSERT_EQ(a.absorb(b), Status::kOk);
      ASSERT_EQ(a.finish(), Status::kOk);
      expect_identical(whole, a);
    } else {
      ASSERT_EQ(b.absorb(a), Status::kOk);
      ASSERT_EQ(b.finish(), Status::kOk);
      expect_identical(whole, b);
    }
  }
}

TEST(DecomposeThreads, OneTwoAndThreeThreadsAgreeBitForBit) {
  const std::size_t n = paper_metres().size() / 3;
  const DecomposeParams p = paper_params(10.0f);
  sim::ParallelDecomposer one(caps_for(n), 1), two(caps_for(n), 2), three(caps_for(n), 3);
  ASSERT_EQ(one.run(paper_view(), p), Status::kOk);
  ASSERT_EQ(two.run(paper_view(), p), Status::kOk);
  ASSERT_EQ(three.run(paper_view(), p), Status::kOk);
  EXPECT_EQ(two.threads(), 2u);
  EXPECT_EQ(two.result().summary().orientations_scanned, two.result().orientation_count());
  EXPECT_EQ(one.result().summary().planes, 9u);
  expect_identical(one.result(), two.result());
  expect_identical(one.result(), three.result());
  // And a second run on the same workspaces repeats itself.
  ASSERT_EQ(two.run(paper_view(), p), Status::kOk);
  expect_identical(one.result(), two.result());
}

TEST(DecomposeThreads, ErrorsComeBackFromTheThreads) {
  sim::ParallelDecomposer pd(caps_for(100), 2);
  DecomposeParams p = paper_params();
  p.step_v_deg = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(pd.run(paper_view(), p), Status::kInvalidArgument);
  DecomposeCapacities bad = caps_for(100);
  bad.max_planes = 0;
  sim::ParallelDecomposer none(bad, 2);
  EXPECT_FALSE(none.ok());
  EXPECT_EQ(none.run(paper_view(), paper_params()), Status::kInvalidArgument);
}

}  // namespace
}  // namespace levelscan
