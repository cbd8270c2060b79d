// The decomposition on whole scenes: the paper-like cloud (nine planes, ~12,500 points, cm)
// at 5 degree steps, and the real room scan (room_scan1, thinned).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "decompose_fixtures.hpp"
#include "levelscan/core/decompose.hpp"
#include "levelscan/sim/parallel_decomposer.hpp"
#include "paper_cloud.hpp"
#ifdef LEVELSCAN_HAVE_POINTIO
#include "levelscan/sim/point_io.hpp"
#endif

namespace levelscan {
namespace {

using testing::caps_for;
using testing::paper_params;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::min(1.0, std::fabs(a.normalized().dot(b.normalized())))) * 180.0 / M_PI;
}

void print_table(const Decomposer& d) {
  std::printf("  #   area m2   R(h;v)      dL m   normal                 centroid m             pts  cand\n");
  for (const DecomposedPlane& p : d.planes()) {
    std::printf("  %-2u %8.4f  (%5.1f;%5.1f) %7.3f  (%6.3f %6.3f %6.3f)  (%6.3f %6.3f %6.3f) %5u %4u\n",
                p.number, static_cast<double>(p.stats.area_m2), static_cast<double>(p.h_deg),
                static_cast<double>(p.v_deg), static_cast<double>(p.stats.level_m),
                static_cast<double>(p.normal.x()), static_cast<double>(p.normal.y()),
                static_cast<double>(p.normal.z()), static_cast<double>(p.centroid_m.x()),
                static_cast<double>(p.centroid_m.y()), static_cast<double>(p.centroid_m.z()),
                p.stats.points, p.candidates);
  }
}

class PaperCloud : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    cloud_ = new testing::PaperCloud(testing::make_paper_cloud());
    metres_ = new std::vector<float>(testing::to_metres(cloud_->xyz_cm));
    pd_ = new sim::ParallelDecomposer(caps_for(cloud_->size()), 2);
    const auto t0 = std::chrono::steady_clock::now();
    status_ = pd_->run(CloudView::interleaved(metres_->data(), cloud_->size()), paper_params(5.0f));
    ms_ = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    std::printf("  paper cloud: %zu points, %u orientations at 5 deg, 2 threads: %.1f ms\n",
                cloud_->size(), pd_->result().orientation_count(), ms_);
    print_table(pd_->result());
  }
  static void TearDownTestSuite() {
    delete pd_;
    delete metres_;
    delete cloud_;
  }
  const Decomposer& result() const { return pd_->result(); }
  /// The final plane matching truth plane k: normal within 2 degrees and centroid on it.
  int match(std::size_t k) const {
    const testing::TruthPlane& t = cloud_->planes[k];
    const Eigen::Vector3d c = t.centre_cm() * 0.01;
    for (const DecomposedPlane& p : result().planes()) {
      if (angle_deg(p.normal.cast<double>(), t.normal()) > 2.0) continue;
      if ((p.centroid_m.cast<double>() - c).norm() > 0.05) continue;
      return p.number - 1;
    }
    return -1;
  }

  static testing::PaperCloud* cloud_;
  static std::vector<float>* metres_;
  static sim::ParallelDecomposer* pd_;
  static Status status_;
  static double ms_;
};
testing::PaperCloud* PaperCloud::cloud_ = nullptr;
std::vector<float>* PaperCloud::metres_ = nullptr;
sim::ParallelDecomposer* PaperCloud::pd_ = nullptr;
Status PaperCloud::status_ = Status::kOk;
double PaperCloud::ms_ = 0;

TEST_F(PaperCloud, GeneratorLooksLikeThePapersExample) {
  EXPECT_EQ(cloud_->planes.size(), 9u);
  EXPECT_NEAR(static_cast<double>(cloud_->size()), 12500.0, 500.0);
  for (const testing::TruthPlane& t : cloud_->planes) {
    const double tilt = std::acos(std::fabs(t.normal().z())) * 180.0 / M_PI;
    EXPECT_TRUE(tilt < 1e-9 || (tilt >= 73.0 - 1e-9 && tilt <= 79.0 + 1e-9)) << t.name;
  }
}

TEST_F(PaperCloud, EveryPlaneIsFoundOnceWithItsAreaAndNormal) {
  ASSERT_EQ(status_, Status::kOk);
  EXPECT_EQ(result().summary().orientations_scanned, 2592u);
  EXPECT_EQ(result().planes().size(), 9u);  // no duplicates from neighbouring orientations
  std::vector<int> seen(result().planes().size(), 0);
  for (std::size_t k = 0; k < cloud_->planes.size(); ++k) {
    const testing::TruthPlane& t = cloud_->planes[k];
    const int i = match(k);
    ASSERT_GE(i, 0) << t.name << " not found";
    ++seen[static_cast<std::size_t>(i)];
    const DecomposedPlane& p = result().planes()[static_cast<std::size_t>(i)];
    EXPECT_NEAR(p.stats.area_m2, t.area_m2(), 0.05 * t.area_m2()) << t.name;
    EXPECT_LE(angle_deg(p.normal.cast<double>(), t.normal()), 2.0) << t.name;
    // The normal faces the origin of the input frame.
    EXPECT_LT(p.normal.dot(p.centroid_m), 0.0f) << t.name;
    // Its orientation is a grid point within a step of its normal.
    EXPECT_LE(angle_deg(p.rotation.col(2).cast<double>(), t.normal()), 5.0) << t.name;
  }
  for (int s : seen) EXPECT_EQ(s, 1);
}

TEST_F(PaperCloud, PointsCarryTheirPlanesLabel) {
  std::vector<int> plane_of(cloud_->planes.size());
  for (std::size_t k = 0; k < cloud_->planes.size(); ++k) plane_of[k] = match(k);
  std::vector<std::size_t> total(cloud_->planes.size()), right(cloud_->planes.size());
  const Span<const std::int16_t> labels = result().labels();
  ASSERT_EQ(labels.size(), cloud_->size());
  for (std::size_t i = 0; i < cloud_->size(); ++i) {
    const auto k = static_cast<std::size_t>(cloud_->truth_index[i]);
    ++total[k];
    right[k] += labels[i] == plane_of[k] ? 1u : 0u;
  }
  for (std::size_t k = 0; k < cloud_->planes.size(); ++k) {
    EXPECT_GE(static_cast<double>(right[k]), 0.98 * static_cast<double>(total[k])) << cloud_->planes[k].name;
  }
  // plane_points() lists exactly the labelled points.
  std::vector<std::uint32_t> idx(cloud_->size());
  for (const DecomposedPlane& p : result().planes()) {
    const std::uint32_t n = result().plane_points(static_cast<std::uint16_t>(p.number - 1),
                                                  Span<std::uint32_t>(idx));
    EXPECT_EQ(n, p.stats.points);
    for (std::uint32_t j = 0; j < n; ++j) EXPECT_EQ(labels[idx[j]], p.number - 1);
  }
}

TEST_F(PaperCloud, TableRowsAreConsistent) {
  float prev = 1e30f;
  for (const DecomposedPlane& p : result().planes()) {
    EXPECT_LE(p.stats.area_m2, prev);  // numbered by decreasing area
    prev = p.stats.area_m2;
    EXPECT_NEAR(p.normal.norm(), 1.0f, 1e-5f);
    // Table 1's proof of concept: the std along the scan axis stays within lvlS.
    EXPECT_LE(p.stats.std_m.z(), 0.03f) << p.number;
    // The rotated-frame mean maps back onto the input-frame centroid.
    EXPECT_LT((p.rotation * p.stats.mean_m - p.centroid_m).norm(), 1e-4f) << p.number;
    EXPECT_NEAR(p.stats.raster_area_m2, static_cast<float>(p.stats.pixels) * 0.04f * 0.04f, 1e-4f);
    EXPECT_GE(p.stats.raster_area_m2, p.stats.area_m2 * 0.9f);
    // Outline: a convex polygon on the plane, around its points.
    ASSERT_GE(p.outline_count, 4u) << p.number;
    Eigen::Vector3f lo = p.outline_m[0], hi = p.outline_m[0];
    for (std::uint16_t k = 0; k < p.outline_count; ++k) {
      const Eigen::Vector3f& a = p.outline_m[k];
      EXPECT_LT(std::fabs(p.normal.dot(a - p.centroid_m)), 0.005f) << p.number;
      lo = lo.cwiseMin(a);
      hi = hi.cwiseMax(a);
      const Eigen::Vector3f& b = p.outline_m[(k + 1) % p.outline_count];
      const Eigen::Vector3f& c = p.outline_m[(k + 2) % p.outline_count];
      EXPECT_GE((b - a).cross(c - b).dot(p.normal), -1e-6f) << "not convex CCW, plane " << p.number;
    }
    const Eigen::Vector3f box = (p.rotation * (p.stats.bbox_max_m - p.stats.bbox_min_m)).cwiseAbs();
    EXPECT_GE((hi - lo).maxCoeff(), 0.9f * box.maxCoeff()) << p.number;
    // Its image renders with the reported pixel count.
    std::vector<std::uint64_t> words(BitImage::words_for(p.stats.image_width, p.stats.image_height));
    BitImage img;
    ASSERT_EQ(pd_->result().render_plane(static_cast<std::uint16_t>(p.number - 1),
                                         Span<std::uint64_t>(words), img),
              Status::kOk);
    EXPECT_EQ(img.count(), p.stats.pixels);
  }
}

TEST_F(PaperCloud, OutlineOfTheFloorIsItsRectangle) {
  const int i = match(0);
  ASSERT_GE(i, 0);
  const DecomposedPlane& p = result().planes()[static_cast<std::size_t>(i)];
  Eigen::Vector3f lo = p.outline_m[0], hi = p.outline_m[0];
  for (std::uint16_t k = 0; k < p.outline_count; ++k) {
    lo = lo.cwiseMin(p.outline_m[k]);
    hi = hi.cwiseMax(p.outline_m[k]);
  }
  // 0.10..2.70 x 0.19..2.15 at z = 0.20, to within a pixel (4 cm).
  EXPECT_NEAR(lo.x(), 0.10f, 0.045f);
  EXPECT_NEAR(hi.x(), 2.70f, 0.045f);
  EXPECT_NEAR(lo.y(), 0.19f, 0.045f);
  EXPECT_NEAR(hi.y(), 2.15f, 0.045f);
  EXPECT_NEAR(lo.z(), 0.20f, 0.01f);
  EXPECT_NEAR(hi.z(), 0.20f, 0.01f);
}

#ifdef LEVELSCAN_HAVE_POINTIO
TEST(RoomScan, FloorCeilingAndMainWallsComeOutWithSensibleNormals) {
  const std::string path = std::string(LEVELSCAN_DECOMPOSE_DATA_DIR) + "/room_scan1_vox12cm.pcd";
  const sim::ReadResult rr = sim::read_points(path);
  ASSERT_TRUE(rr.ok()) << rr.error;
  ASSERT_EQ(rr.cloud.size(), 10634u);
  DecomposeParams p;
  p.step_h_deg = 10.0f;
  p.step_v_deg = 10.0f;
  p.scan.lvlS_m = 0.06f;
  p.scan.qD_m = 0.15f;
  p.scan.close_px = 1;
  p.scan.open_px = 0;
  p.scan.min_area_m2 = 0.5f;
  p.scan.min_points = 30;
  sim::ParallelDecomposer pd(caps_for(rr.cloud.size()), 2);
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(pd.run(rr.cloud.view(), p), Status::kOk);
  std::printf("  room_scan1 (12 cm voxels): %zu points, %u orientations, 2 threads: %.1f ms\n",
              rr.cloud.size(), pd.result().orientation_count(),
              std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  print_table(pd.result());
  // The largest plane facing up, down, and each way across (within 8 degrees: the scan is thinned
  // to 12 cm voxels and the walls carry furniture): where the room's surfaces are.
  auto largest = [&](const Eigen::Vector3f& dir) -> const DecomposedPlane* {
    const DecomposedPlane* best = nullptr;
    for (const DecomposedPlane& q : pd.result().planes()) {
      if (q.normal.dot(dir) < std::cos(8.0f * static_cast<float>(M_PI) / 180.0f)) continue;
      if (!best || q.stats.area_m2 > best->stats.area_m2) best = &q;
    }
    return best;
  };
  const DecomposedPlane* floor = largest({0, 0, 1});  // normals face the scanner at the origin
  const DecomposedPlane* ceiling = largest({0, 0, -1});
  const DecomposedPlane* wall_mx = largest({1, 0, 0});   // the wall at x ~ -2.7
  const DecomposedPlane* wall_py = largest({0, -1, 0});  // the wall at y ~ +3.1
  const DecomposedPlane* wall_my = largest({0, 1, 0});   // the wall at y ~ -1.5
  ASSERT_NE(floor, nullptr);
  ASSERT_NE(ceiling, nullptr);
  ASSERT_NE(wall_mx, nullptr);
  ASSERT_NE(wall_py, nullptr);
  ASSERT_NE(wall_my, nullptr);
  EXPECT_NEAR(floor->centroid_m.z(), -1.30f, 0.10f);
  EXPECT_NEAR(ceiling->centroid_m.z(), 1.65f, 0.15f);
  EXPECT_NEAR(wall_mx->centroid_m.x(), -2.7f, 0.2f);
  EXPECT_NEAR(wall_py->centroid_m.y(), 3.1f, 0.2f);
  EXPECT_NEAR(wall_my->centroid_m.y(), -1.5f, 0.2f);
  EXPECT_GT(floor->stats.area_m2, 15.0f);
  EXPECT_GT(ceiling->stats.area_m2, 15.0f);
  for (const DecomposedPlane* w : {floor, ceiling, wall_mx, wall_py, wall_my}) {
    EXPECT_LT(w->rms_m, p.scan.lvlS_m) << w->number;
  }
}
#endif

}  // namespace
}  // namespace levelscan
