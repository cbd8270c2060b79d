// Write then read every format and encoding; the writers use the shortest exact float text, so
// even the ascii encodings must come back bit for bit.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "levelscan/sim/point_io.hpp"
#include "pointio_test_files.hpp"

namespace levelscan::sim {
namespace {

using testing::random_cloud;
using testing::same_bits;
using testing::ScratchDir;

struct Case {
  const char* name;
  std::string file;
  WriteResult (*write)(const std::string&, const CloudView&);
  PointFormat format;
};

WriteResult pcd_ascii(const std::string& p, const CloudView& v) {
  return write_pcd(p, v, PcdEncoding::kAscii);
}
WriteResult pcd_binary(const std::string& p, const CloudView& v) {
  return write_pcd(p, v, PcdEncoding::kBinary);
}
WriteResult pcd_lzf(const std::string& p, const CloudView& v) {
  return write_pcd(p, v, PcdEncoding::kBinaryCompressed);
}
WriteResult ply_ascii(const std::string& p, const CloudView& v) {
  return write_ply(p, v, PlyEncoding::kAscii);
}
WriteResult ply_le(const std::string& p, const CloudView& v) {
  return write_ply(p, v, PlyEncoding::kBinaryLittleEndian);
}
WriteResult ply_be(const std::string& p, const CloudView& v) {
  return write_ply(p, v, PlyEncoding::kBinaryBigEndian);
}
WriteResult by_ext(const std::string& p, const CloudView& v) { return write_points(p, v); }

std::vector<Case> all_cases() {
  return {
      {"pcd_ascii", "a.pcd", pcd_ascii, PointFormat::kPcd},
      {"pcd_binary", "b.pcd", pcd_binary, PointFormat::kPcd},
      {"pcd_binary_compressed", "c.pcd", pcd_lzf, PointFormat::kPcd},
      {"ply_ascii", "a.ply", ply_ascii, PointFormat::kPly},
      {"ply_little", "l.ply", ply_le, PointFormat::kPly},
      {"ply_big", "b.ply", ply_be, PointFormat::kPly},
      {"xyz", "p.xyz", write_xyz, PointFormat::kXyz},
      {"ext_pcd", "e.pcd", by_ext, PointFormat::kPcd},
      {"ext_ply", "e.PLY", by_ext, PointFormat::kPly},
      {"ext_xyz", "e.xyz", by_ext, PointFormat::kXyz},
      {"ext_txt", "e.txt", by_ext, PointFormat::kXyz},
      {"ext_csv", "e.csv", by_ext, PointFormat::kCsv},
  };
}

TEST(PointIoRoundTrip, EveryFormatIsBitExact) {
  const std::vector<float> xyz = random_cloud(2000, 7);
  const CloudView view = CloudView::interleaved(xyz.data(), xyz.size() / 3);
  for (const Case& c : all_cases()) {
    SCOPED_TRACE(c.name);
    ScratchDir dir;
    const std::string path = dir.file(c.file);
    const WriteResult w = c.write(path, view);
    ASSERT_TRUE(w.ok()) << w.error;
    for (PointFormat f : {PointFormat::kAuto, c.format}) {
      const ReadResult r = read_points(path, Units::kMetres, f);
      ASSERT_TRUE(r.ok()) << r.error;
      EXPECT_TRUE(r.error.empty());
      EXPECT_EQ(r.stats.points_read, 2000u);
      EXPECT_EQ(r.stats.nan_skipped, 0u);
      EXPECT_TRUE(same_bits(r.cloud.xyz, xyz));
    }
  }
}

TEST(PointIoRoundTrip, EmptyCloudInHeaderFormats) {
  const CloudView empty;
  for (const Case& c : all_cases()) {
    if (c.format == PointFormat::kXyz || c.format == PointFormat::kCsv) continue;
    SCOPED_TRACE(c.name);
    ScratchDir dir;
    const std::string path = dir.file(c.file);
    ASSERT_TRUE(c.write(path, empty).ok());
    const ReadResult r = read_points(path);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.cloud.size(), 0u);
    EXPECT_EQ(r.stats.points_read, 0u);
  }
}

TEST(PointIoRoundTrip, StridedAndMatrixViews) {
  // x y z w records (stride 4) and an N x 3 column-major matrix (stride 1, channel-major).
  std::vector<float> xyzw = {1, 2, 3, 99, 4, 5, 6, 99, 7, 8, 9, 99};
  const CloudView strided(xyzw.data(), xyzw.data() + 1, xyzw.data() + 2, 3, 4);
  Eigen::MatrixX3f m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  ScratchDir dir;
  const std::string a = dir.file("s.ply");
  const std::string b = dir.file("m.pcd");
  ASSERT_TRUE(write_points(a, strided).ok());
  ASSERT_TRUE(write_points(b, CloudView::from_matrix(m)).ok());
  EXPECT_EQ(read_points(a).cloud.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(read_points(b).cloud.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6}));
}

TEST(PointIoRoundTrip, NonFinitePointsAreSkippedAndCounted) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<float> xyz = {1, 2, 3, nan, 0, 0, 4, 5, 6, 0, -inf, 0, 0, 0, inf, 7, 8, 9};
  const CloudView view = CloudView::interleaved(xyz.data(), 6);
  for (const Case& c : all_cases()) {
    SCOPED_TRACE(c.name);
    ScratchDir dir;
    const std::string path = dir.file(c.file);
    ASSERT_TRUE(c.write(path, view).ok());
    const ReadResult r = read_points(path);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.stats.points_read, 6u);
    EXPECT_EQ(r.stats.nan_skipped, 3u);
    EXPECT_EQ(r.cloud.xyz, (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9}));
  }
}

TEST(PointIoRoundTrip, CompressedPcdIsSmallerForRegularClouds) {
  std::vector<float> xyz;
  for (int i = 0; i < 10000; ++i) {  // a flat grid: z constant, x and y repeat often
    xyz.push_back(static_cast<float>(i % 100) * 0.01f);
    xyz.push_back(static_cast<float>(i / 100) * 0.01f);
    xyz.push_back(2.5f);
  }
  const CloudView view = CloudView::interleaved(xyz.data(), 10000);
  ScratchDir dir;
  const std::string plain = dir.file("p.pcd");
  const std::string packed = dir.file("c.pcd");
  ASSERT_TRUE(write_pcd(plain, view, PcdEncoding::kBinary).ok());
  ASSERT_TRUE(write_pcd(packed, view, PcdEncoding::kBinaryCompressed).ok());
  EXPECT_LT(testing::read_bytes(packed).size(), testing::read_bytes(plain).size() / 2);
  EXPECT_TRUE(same_bits(read_points(packed).cloud.xyz, xyz));
}

TEST(PointIoUnits, ParseUnits) {
  Units u = Units::kMetres;
  EXPECT_TRUE(parse_units("cm", &u));
  EXPECT_EQ(u, Units::kCentimetres);
  EXPECT_TRUE(parse_units("mm", &u));
  EXPECT_EQ(u, Units::kMillimetres);
  EXPECT_TRUE(parse_units("m", &u));
  EXPECT_EQ(u, Units::kMetres);
  for (const char* bad : {"", "M", "km", "mm ", " m", "metres", "CM"}) {
    u = Units::kCentimetres;
    EXPECT_FALSE(parse_units(bad, &u)) << bad;
    EXPECT_EQ(u, Units::kCentimetres) << bad;
  }
  EXPECT_STREQ(to_string(Units::kMillimetres), "mm");
  EXPECT_DOUBLE_EQ(metres_per_unit(Units::kCentimetres), 0.01);
}

TEST(PointIoUnits, EveryFormatScalesToMetres) {
  const std::vector<float> file_units = {1000.0f, -250.0f, 12.5f, 3.0f, 0.0f, -7.25f};
  const CloudView view = CloudView::interleaved(file_units.data(), 2);
  for (const Case& c : all_cases()) {
    SCOPED_TRACE(c.name);
    ScratchDir dir;
    const std::string path = dir.file(c.file);
    ASSERT_TRUE(c.write(path, view).ok());
    for (Units u : {Units::kCentimetres, Units::kMillimetres}) {
      const ReadResult r = read_points(path, u);
      ASSERT_TRUE(r.ok()) << r.error;
      ASSERT_EQ(r.cloud.xyz.size(), 6u);
      for (std::size_t i = 0; i < 6; ++i) {
        const double want = static_cast<double>(file_units[i]) * metres_per_unit(u);
        EXPECT_EQ(r.cloud.xyz[i], static_cast<float>(want)) << i;
      }
    }
  }
}

TEST(PointIoWrite, Errors) {
  const std::vector<float> xyz = {1, 2, 3};
  const CloudView view = CloudView::interleaved(xyz.data(), 1);
  ScratchDir dir;
  const WriteResult ext = write_points(dir.file("cloud.las"), view);
  EXPECT_EQ(ext.status, Status::kInvalidArgument);
  EXPECT_NE(ext.error.find("cloud.las"), std::string::npos);
  const WriteResult none = write_points(dir.path() + "/noext", view);
  EXPECT_EQ(none.status, Status::kInvalidArgument);
  const std::string missing = dir.path() + "/no/such/dir/a.pcd";
  const WriteResult dirless = write_pcd(missing, view);
  EXPECT_EQ(dirless.status, Status::kNotFound);
  EXPECT_EQ(dirless.error.rfind(missing + ": ", 0), 0u) << dirless.error;
  EXPECT_EQ(write_ply(dir.path(), view).status, Status::kUnavailable);  // a directory
}

}  // namespace
}  // namespace levelscan::sim
