// Hand-written files of each format: extra fields and properties, other elements, old PCD
// versions, organized clouds with NaNs, and the text dialects people produce.
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "levelscan/sim/lzf.hpp"
#include "levelscan/sim/point_io.hpp"
#include "pointio_test_files.hpp"

namespace levelscan::sim {
namespace {

using testing::parse;
using testing::put;
using V = std::vector<float>;

// ---------------------------------------------------------------- PCD

TEST(PcdReader, AsciiWithExtraFields) {
  const std::string f =
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS intensity x normal y rgb z\n"
      "SIZE 4 4 4 8 4 4\n"
      "TYPE U F F F F F\n"
      "COUNT 1 1 3 1 1 1\n"
      "WIDTH 2\n"
      "HEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 2\n"
      "DATA ascii\n"
      "7 1.5 0 0 1 -2.25 4.2108e+06 3\n"
      "\n"
      "8 +4 0.1 0.2 0.3 5e-1 0 -6\n";
  const ReadResult r = parse(f);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1.5f, -2.25f, 3.0f, 4.0f, 0.5f, -6.0f}));
}

TEST(PcdReader, Version5WithoutWidthOrTypes) {
  const ReadResult r =
      parse("VERSION .5\nFIELDS x y z\nSIZE 4 4 4\nPOINTS 2\nDATA ascii\n1 2 3\n4 5 6\n",
            PointFormat::kPcd);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1, 2, 3, 4, 5, 6}));
  const ReadResult cols = parse("VERSION .6\nCOLUMNS x y z\nWIDTH 1\nDATA ascii\n1 2 3\n");
  ASSERT_TRUE(cols.ok()) << cols.error;
  EXPECT_EQ(cols.cloud.xyz, (V{1, 2, 3}));
}

std::string binary_header(const std::string& fields, const std::string& size,
                          const std::string& type, const std::string& count, int w, int h,
                          const char* data) {
  return "VERSION 0.7\nFIELDS " + fields + "\nSIZE " + size + "\nTYPE " + type + "\nCOUNT " +
         count + "\nWIDTH " + std::to_string(w) + "\nHEIGHT " + std::to_string(h) +
         "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(w * h) + "\nDATA " + data + "\n";
}

TEST(PcdReader, BinaryMixedTypesAndCounts) {
  // x F8, rgba U1 x4, y F4, label I2, z F8.
  std::string f =
      binary_header("x rgba y label z", "8 1 4 2 8", "F U F I F", "1 4 1 1 1", 3, 1, "binary");
  for (int i = 0; i < 3; ++i) {
    put(&f, 0.1 * i + 1.0);
    f += "\x01\x02\x03\x04";
    put(&f, static_cast<float>(-i));
    put(&f, static_cast<std::int16_t>(i));
    put(&f, 1e3 * i);
  }
  const ReadResult r = parse(f, PointFormat::kAuto, Units::kMetres, "mixed.pcd");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1.0f, 0.0f, 0.0f, 1.1f, -1.0f, 1000.0f, 1.2f, -2.0f, 2000.0f}));
}

TEST(PcdReader, BinaryCompressedFieldsOneAfterAnother) {
  // Fields x F4, i U2 x2, y F8, z F4, laid out field after field as PCL does.
  const std::size_t n = 5;
  std::string soa;
  for (std::size_t i = 0; i < n; ++i) put(&soa, static_cast<float>(i));
  for (std::size_t i = 0; i < 2 * n; ++i) put(&soa, static_cast<std::uint16_t>(0xBEEF));
  for (std::size_t i = 0; i < n; ++i) put(&soa, 10.0 + static_cast<double>(i));
  for (std::size_t i = 0; i < n; ++i) put(&soa, -static_cast<float>(i));
  // A hand-made stream of literal runs only (at most 32 bytes each), independent of the encoder.
  std::string stream;
  for (std::size_t at = 0; at < soa.size(); at += 32) {
    const std::size_t len = std::min<std::size_t>(32, soa.size() - at);
    stream.push_back(static_cast<char>(len - 1));
    stream += soa.substr(at, len);
  }
  std::string f =
      binary_header("x i y z", "4 2 8 4", "F U F F", "1 2 1 1", 5, 1, "binary_compressed");
  put(&f, static_cast<std::uint32_t>(stream.size()));
  put(&f, static_cast<std::uint32_t>(soa.size()));
  const ReadResult r = parse(f + stream);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{0, 10, 0, 1, 11, -1, 2, 12, -2, 3, 13, -3, 4, 14, -4}));
  // The same with the library's encoder, and zero padding after the block (old PCL pads).
  const std::vector<std::uint8_t> packed =
      lzf::compress(reinterpret_cast<const std::uint8_t*>(soa.data()), soa.size());
  std::string g =
      binary_header("x i y z", "4 2 8 4", "F U F F", "1 2 1 1", 5, 1, "binary_compressed");
  put(&g, static_cast<std::uint32_t>(packed.size()));
  put(&g, static_cast<std::uint32_t>(soa.size()));
  g.append(reinterpret_cast<const char*>(packed.data()), packed.size());
  g.append(100, '\0');
  const ReadResult r2 = parse(g);
  ASSERT_TRUE(r2.ok()) << r2.error;
  EXPECT_EQ(r2.cloud.xyz, r.cloud.xyz);
}

TEST(PcdReader, OrganizedCloudSkipsAndCountsNaN) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  // 4 x 3 organized cloud, 5 NaN points (PCL marks invalid pixels with NaN xyz).
  std::vector<float> pts;
  std::vector<float> want;
  for (int i = 0; i < 12; ++i) {
    const bool invalid = i % 3 == 1 || i == 11;
    const float x = invalid ? nan : static_cast<float>(i);
    pts.insert(pts.end(), {x, invalid ? nan : 1.0f, invalid ? nan : 2.0f});
    if (!invalid) want.insert(want.end(), {x, 1.0f, 2.0f});
  }
  std::string bin = binary_header("x y z", "4 4 4", "F F F", "1 1 1", 4, 3, "binary");
  for (float v : pts) put(&bin, v);
  std::string asc = binary_header("x y z", "4 4 4", "F F F", "1 1 1", 4, 3, "ascii");
  for (std::size_t i = 0; i < 12; ++i) {
    asc += std::isnan(pts[3 * i]) ? "nan nan nan\n" : std::to_string(pts[3 * i]) + " 1 2\n";
  }
  for (const std::string& f : {bin, asc}) {
    const ReadResult r = parse(f);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.stats.points_read, 12u);
    EXPECT_EQ(r.stats.nan_skipped, 5u);
    EXPECT_EQ(r.cloud.size(), 7u);
    EXPECT_EQ(r.cloud.xyz, want);
  }
}

TEST(PcdReader, CrlfHeaderAndUnits) {
  const ReadResult r = parse(
      "VERSION 0.7\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nCOUNT 1 1 1\r\nWIDTH 1\r\n"
      "HEIGHT 1\r\nPOINTS 1\r\nDATA ascii\r\n1000 -20 3\r\n",
      PointFormat::kAuto, Units::kMillimetres);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1.0f, -0.02f, 0.003f}));
}

TEST(PcdReader, ViewpointIsReadInTheFileUnitsAndMovesPointsIntoTheSensorFrame) {
  // The sensor at (1, 2, 3) m, turned 90 degrees about Z (its +X along the file's +Y; the
  // quaternion written unnormalised): a point 2 m ahead and 0.5 m above it.
  const ReadResult r = parse(
      "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 1\nHEIGHT 1\n"
      "VIEWPOINT 100 200 300 2 0 0 2\nPOINTS 1\nDATA ascii\n100 400 350\n",
      PointFormat::kAuto, Units::kCentimetres);
  ASSERT_TRUE(r.ok()) << r.error;
  ASSERT_TRUE(r.viewpoint.given());
  EXPECT_EQ(r.cloud.xyz, (V{1.0f, 4.0f, 3.5f}));  // readers leave the file's frame, as PCL
  EXPECT_DOUBLE_EQ(r.viewpoint.origin_m[1], 2.0);
  EXPECT_NEAR(r.viewpoint.q_wxyz[0], std::sqrt(0.5), 1e-15);
  EXPECT_NEAR(r.viewpoint.q_wxyz[3], std::sqrt(0.5), 1e-15);
  PointCloud c = r.cloud;
  ASSERT_TRUE(to_sensor_frame(r.viewpoint, c));
  EXPECT_NEAR(c.xyz[0], 2.0f, 1e-6f);
  EXPECT_NEAR(c.xyz[1], 0.0f, 1e-6f);
  EXPECT_NEAR(c.xyz[2], 0.5f, 1e-6f);
  // The identity is no pose; a pose that would send a point beyond float range moves nothing.
  EXPECT_FALSE(parse("VERSION 0.7\nFIELDS x y z\nWIDTH 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 1\n"
                     "DATA ascii\n1 2 3\n")
                   .viewpoint.given());
  Viewpoint far;
  far.origin_m[0] = -3.0e38;
  PointCloud huge;
  huge.xyz = {3.0e38f, 0.0f, 0.0f};
  EXPECT_FALSE(to_sensor_frame(far, huge));
  EXPECT_EQ(huge.xyz, (V{3.0e38f, 0.0f, 0.0f}));
}

// ---------------------------------------------------------------- PLY

TEST(PlyReader, AsciiWithExtraPropertiesAndFacesBeforeAndAfter) {
  const std::string f =
      "ply\n"
      "format ascii 1.0\n"
      "comment made by hand\n"
      "obj_info scanner 1\n"
      "element camera 1\n"
      "property float fov\n"
      "property list uchar int ids\n"
      "element vertex 3\n"
      "property float32 nx\n"
      "property double x\n"
      "property float y\n"
      "property uchar red\n"
      "property float64 z\n"
      "element face 2\n"
      "property list uchar int vertex_indices\n"
      "property uchar flags\n"
      "end_header\n"
      "60.5 3 1 2 3\n"
      "0 1 2 255 3\n"
      "0.5 -1e-3 +2 0 4\n"
      "1 7 8 9 9\n"
      "3 0 1 2 1\n"
      "4 0 1 2 0 0\n";
  const ReadResult r = parse(f);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1, 2, 3, -1e-3f, 2, 4, 7, 8, 9}));
}

std::string binary_ply(bool big) {
  std::string f = std::string("ply\nformat ") +
                  (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\n"
                  "element meta 2\nproperty short a\nproperty uint b\n"
                  "element vertex 3\n"
                  "property double x\nproperty uint8 intensity\nproperty double y\n"
                  "property list ushort float extra\nproperty double z\n"
                  "element face 2\nproperty list uchar uint vertex_indices\n"
                  "end_header\n";
  for (int i = 0; i < 2; ++i) {
    put(&f, static_cast<std::int16_t>(-i), big);
    put(&f, static_cast<std::uint32_t>(i), big);
  }
  for (int i = 0; i < 3; ++i) {
    put(&f, 1.0 + i, big);
    put(&f, static_cast<std::uint8_t>(200), big);
    put(&f, -2.0 * i, big);
    put(&f, static_cast<std::uint16_t>(i), big);  // i extra floats
    for (int k = 0; k < i; ++k) put(&f, 0.5f, big);
    put(&f, 0.25 * i, big);
  }
  for (int i = 0; i < 2; ++i) {
    put(&f, static_cast<std::uint8_t>(3), big);
    for (std::uint32_t k = 0; k < 3; ++k) put(&f, k, big);
  }
  return f;
}

TEST(PlyReader, BinaryBothByteOrdersWithListsInVertexAndFaces) {
  for (bool big : {false, true}) {
    const ReadResult r = parse(binary_ply(big), PointFormat::kPly);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.cloud.xyz, (V{1, 0, 0, 2, -2, 0.25f, 3, -4, 0.5f}));
  }
}

TEST(PlyReader, CrlfHeaderAndCentimetres) {
  const ReadResult r = parse(
      "ply\r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\n"
      "property float y\r\nproperty float z\r\nend_header\r\n100 250 -5\r\n",
      PointFormat::kAuto, Units::kCentimetres);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{1.0f, 2.5f, -0.05f}));
}

// ---------------------------------------------------------------- text

TEST(TextReader, Dialects) {
  struct Dialect {
    const char* text;
    V want;
  };
  const Dialect cases[] = {
      {"1 2 3\n4 5 6\n", {1, 2, 3, 4, 5, 6}},
      {"1\t2\t3\r\n  4   5 6  \r\n", {1, 2, 3, 4, 5, 6}},
      {"1,2,3\n4 , 5 , 6\n", {1, 2, 3, 4, 5, 6}},
      {"1;2;3\n4;5;6\n", {1, 2, 3, 4, 5, 6}},
      {"1,5;2;-3,25\n", {1.5f, 2, -3.25f}},  // ';' separated, decimal comma
      {"x y z\n1 2 3\n", {1, 2, 3}},
      {"//X,Y,Z,R,G,B\n1,2,3,255,0,0\n", {1, 2, 3}},
      {"intensity,z,y,x\n9,3,2,1\n", {1, 2, 3}},
      {"\"X\";\"Y [m]\";\"Z (m)\"\n1;2;3\n", {1, 2, 3}},
      {"# scan 4\n\n# more\n1 2 3 # trailing\n4 5 6 0.7 label\n", {1, 2, 3, 4, 5, 6}},
      {"+1e2 -2.5E-1 .5\n", {100, -0.25f, 0.5f}},
      {"1 2 3", {1, 2, 3}},                       // no final newline
      {"east north up\n1 2 3\n", {1, 2, 3}},      // names without x y z: first three columns
      {"\xEF\xBB\xBFx,y,z\n1,2,3\n", {1, 2, 3}},  // UTF-8 byte order mark
      {"\xEF\xBB\xBF"
       "1 2 3\n",
       {1, 2, 3}},
  };
  for (const Dialect& d : cases) {
    SCOPED_TRACE(d.text);
    const ReadResult r = parse(d.text, PointFormat::kXyz);
    ASSERT_TRUE(r.ok()) << r.error;
    EXPECT_EQ(r.cloud.xyz, d.want);
    const ReadResult a = parse(d.text, PointFormat::kAuto, Units::kMetres, "cloud.csv");
    ASSERT_TRUE(a.ok()) << a.error;
    EXPECT_EQ(a.cloud.xyz, d.want);
  }
}

TEST(TextReader, NonFiniteRowsAreCounted) {
  const ReadResult r = parse("1 2 3\nnan 0 0\n0 inf 0\n0 0 -inf\n4 5 6\n");
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.stats.points_read, 5u);
  EXPECT_EQ(r.stats.nan_skipped, 3u);
  EXPECT_EQ(r.cloud.xyz, (V{1, 2, 3, 4, 5, 6}));
}

TEST(TextReader, MillimetresGoThroughDouble) {
  const ReadResult r = parse("1234.5 -0.1 1e6\n", PointFormat::kXyz, Units::kMillimetres);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.cloud.xyz, (V{static_cast<float>(1234.5 * 0.001), static_cast<float>(-0.1 * 0.001),
                            static_cast<float>(1e6 * 0.001)}));
}

// ---------------------------------------------------------------- sniffing and files

TEST(PointIoSniff, ContentBeatsExtension) {
  const std::string pcd = "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z\nWIDTH 1\nDATA ascii\n1 2 3\n";
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n1 2 3\n";
  for (const char* name : {"noext", "wrong.xyz", "wrong.ply", "wrong.pcd"}) {
    SCOPED_TRACE(name);
    EXPECT_EQ(parse(pcd, PointFormat::kAuto, Units::kMetres, name).cloud.xyz, (V{1, 2, 3}));
    EXPECT_EQ(parse(ply, PointFormat::kAuto, Units::kMetres, name).cloud.xyz, (V{1, 2, 3}));
  }
  // Without a recognisable header the extension decides: a broken .pcd gets the PCD reader.
  const ReadResult r = parse("1 2 3\n", PointFormat::kAuto, Units::kMetres, "x.pcd");
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.error.find("not a PCD header"), std::string::npos) << r.error;
  EXPECT_TRUE(parse("1 2 3\n", PointFormat::kAuto, Units::kMetres, "x.dat").ok());
}

TEST(PointIoFiles, ReadsFromDiskAndNamesTheFile) {
  testing::ScratchDir dir;
  const std::string path = dir.file("hand.xyz");
  ASSERT_TRUE(testing::write_bytes(path, "1 2 3\n4 5\n"));
  const ReadResult r = read_points(path);
  EXPECT_EQ(r.status, Status::kInvalidArgument);
  EXPECT_EQ(r.error, path + ": line 2: 2 columns, need 3");
  const std::string good = dir.file("good.txt");
  ASSERT_TRUE(testing::write_bytes(good, "1 2 3\n"));
  EXPECT_EQ(read_points(good).cloud.xyz, (V{1, 2, 3}));
}

}  // namespace
}  // namespace levelscan::sim
