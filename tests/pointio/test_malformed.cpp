// Malformed, truncated and lying files: each must give a clear one-line error naming the file and
// a non-OK status, never a crash and never fewer points than the file claims.
#include <random>
#include <string>
#include <vector>

#include "levelscan/sim/lzf.hpp"
#include "levelscan/sim/point_io.hpp"
#include "pointio_test_files.hpp"

namespace levelscan::sim {
namespace {

using testing::is_clean_error;
using testing::parse;
using testing::put;

ReadResult named(const std::string& bytes, const char* name = "bad.pcd",
                 PointFormat f = PointFormat::kAuto) {
  return parse(bytes, f, Units::kMetres, name);
}

std::string xyz_header(std::uint64_t points, const char* data, const char* fields = "x y z",
                       const char* size = "4 4 4", const char* type = "F F F",
                       const char* count = "1 1 1") {
  return std::string("VERSION 0.7\nFIELDS ") + fields + "\nSIZE " + size + "\nTYPE " + type +
         "\nCOUNT " + count + "\nWIDTH " + std::to_string(points) +
         "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(points) + "\nDATA " +
         data + "\n";
}

std::string small_binary_pcd() {
  std::string f = xyz_header(4, "binary", "x y z rgb", "4 4 4 4", "F F F U", "1 1 1 1");
  for (int i = 0; i < 4; ++i) {
    const auto fi = static_cast<float>(i);
    put(&f, 1.0f * fi);
    put(&f, 2.0f * fi);
    put(&f, 3.0f * fi);
    put(&f, static_cast<std::uint32_t>(0xffffffu));
  }
  return f;
}

std::string compressed_pcd(const std::string& stream, std::uint32_t unpacked, std::uint64_t n) {
  std::string f = xyz_header(n, "binary_compressed");
  put(&f, static_cast<std::uint32_t>(stream.size()));
  put(&f, unpacked);
  return f + stream;
}

std::string small_compressed_pcd() {
  std::string soa;
  for (int i = 0; i < 12; ++i) put(&soa, 0.5f * static_cast<float>(i % 5));
  const auto packed = lzf::compress(reinterpret_cast<const std::uint8_t*>(soa.data()), soa.size());
  return compressed_pcd(std::string(packed.begin(), packed.end()), 48, 4);
}

std::string small_binary_ply(bool big) {
  std::string f = std::string("ply\nformat ") +
                  (big ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                  "property uchar q\nelement face 1\nproperty list uchar int vertex_indices\n"
                  "end_header\n";
  for (int i = 0; i < 3; ++i) {
    put(&f, 1.0f + static_cast<float>(i), big);
    put(&f, 2.0f, big);
    put(&f, 3.0f, big);
    put(&f, static_cast<std::uint8_t>(9), big);
  }
  put(&f, static_cast<std::uint8_t>(3), big);
  for (int k = 0; k < 3; ++k) put(&f, static_cast<std::int32_t>(k), big);
  return f;
}

const char* kAsciiPcd =
    "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 3\nHEIGHT 1\n"
    "POINTS 3\nDATA ascii\n1.25 2.5 -3.75\n4.125 5.5 6.25\n7.5 8.25 9.125\n";
const char* kAsciiPly =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "1.25 2.5 -3.75\n4.125 5.5 6.25\n7.5 8.25 9.125\n3 0 1 2\n";

TEST(PointIoTruncation, BinaryFilesFailAtEveryCut) {
  const struct {
    const char* name;
    PointFormat format;
    std::string bytes;
  } files[] = {{"t.pcd", PointFormat::kPcd, small_binary_pcd()},
               {"t.pcd", PointFormat::kPcd, small_compressed_pcd()},
               {"t.ply", PointFormat::kPly, small_binary_ply(false)},
               {"t.ply", PointFormat::kPly, small_binary_ply(true)}};
  for (const auto& f : files) {
    const ReadResult whole = named(f.bytes, f.name);
    ASSERT_TRUE(whole.ok()) << whole.error;
    ASSERT_GT(whole.cloud.size(), 2u);
    for (std::size_t cut = 0; cut < f.bytes.size(); ++cut) {
      SCOPED_TRACE(std::string(f.name) + " cut at " + std::to_string(cut));
      for (PointFormat fmt : {PointFormat::kAuto, f.format}) {
        const ReadResult r = named(f.bytes.substr(0, cut), f.name, fmt);
        EXPECT_TRUE(is_clean_error(r, f.name));
      }
    }
  }
}

TEST(PointIoTruncation, AsciiFilesNeverYieldFewerPoints) {
  // A cut inside the last number can leave a valid shorter number; a cut anywhere else must fail.
  for (const char* text : {kAsciiPcd, kAsciiPly}) {
    const std::string bytes = text;
    const char* name = bytes[0] == 'p' ? "t.ply" : "t.pcd";
    const ReadResult whole = named(bytes, name);
    ASSERT_TRUE(whole.ok()) << whole.error;
    std::size_t ok_cuts = 0;
    for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
      SCOPED_TRACE(cut);
      const ReadResult r = named(bytes.substr(0, cut), name);
      if (r.ok()) {
        ++ok_cuts;
        EXPECT_EQ(r.cloud.size(), whole.cloud.size());
      } else {
        EXPECT_TRUE(is_clean_error(r, name));
      }
    }
    EXPECT_LE(ok_cuts, 6u);  // "9.125\n" cut to "9.125", "9.12", "9.1", "9." fails, "9" ...
  }
}

TEST(PointIoLyingHeaders, PcdBinary) {
  std::string five = xyz_header(10, "binary");
  for (int i = 0; i < 15; ++i) put(&five, 1.0f);
  const ReadResult more = named(five);
  EXPECT_EQ(more.status, Status::kDataLoss);
  EXPECT_TRUE(is_clean_error(more, "bad.pcd"));
  EXPECT_NE(more.error.find("header promises 10 points"), std::string::npos) << more.error;

  std::string ten = xyz_header(5, "binary");
  for (int i = 0; i < 30; ++i) put(&ten, 1.0f);
  const ReadResult fewer = named(ten);
  EXPECT_EQ(fewer.status, Status::kDataLoss);
  EXPECT_NE(fewer.error.find("60 bytes of data after the 5 points"), std::string::npos)
      << fewer.error;

  std::string wh = "VERSION 0.7\nFIELDS x y z\nWIDTH 4\nHEIGHT 2\nPOINTS 9\nDATA binary\n";
  const ReadResult mismatch = named(wh);
  EXPECT_EQ(mismatch.status, Status::kInvalidArgument);
  EXPECT_EQ(mismatch.error, "bad.pcd: line 5: POINTS 9 is not WIDTH * HEIGHT = 8");
}

TEST(PointIoLyingHeaders, PcdAscii) {
  const std::string head = "VERSION 0.7\nFIELDS x y z\nWIDTH 3\nPOINTS 3\nDATA ascii\n";
  const ReadResult short_by_one = named(head + "1 2 3\n4 5 6\n");
  EXPECT_EQ(short_by_one.status, Status::kDataLoss);
  EXPECT_EQ(short_by_one.error, "bad.pcd: line 8: header promises 3 points, the data ends after 2");
  const ReadResult one_more = named(head + "1 2 3\n4 5 6\n7 8 9\n1 1 1\n");
  EXPECT_EQ(one_more.status, Status::kDataLoss);
  EXPECT_EQ(one_more.error, "bad.pcd: line 9: more point lines than the header's 3 points");
  const ReadResult short_line = named(head + "1 2 3\n4 5\n7 8 9\n");
  EXPECT_EQ(short_line.error, "bad.pcd: line 7: 2 values, the fields need 3");
}

TEST(PointIoLyingHeaders, PcdCompressed) {
  std::string soa(48, '\0');
  std::string literal;
  literal.push_back(31);
  literal += soa.substr(0, 32);
  literal.push_back(15);
  literal += soa.substr(32);
  ASSERT_TRUE(named(compressed_pcd(literal, 48, 4)).ok());
  // Uncompressed size disagrees with POINTS.
  const ReadResult sizes = named(compressed_pcd(literal, 36, 4));
  EXPECT_EQ(sizes.status, Status::kDataLoss);
  EXPECT_TRUE(is_clean_error(sizes, "bad.pcd"));
  // Compressed size beyond the end of the file.
  std::string longer = compressed_pcd(literal, 48, 4);
  longer[longer.size() - literal.size() - 8] = static_cast<char>(0x7f);
  EXPECT_EQ(named(longer).status, Status::kDataLoss);
  // Garbage after the block is not padding.
  EXPECT_EQ(named(compressed_pcd(literal, 48, 4) + "junk").status, Status::kDataLoss);
}

TEST(PointIoLyingHeaders, PlyCounts) {
  std::string ply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  std::string three = ply;
  for (int i = 0; i < 9; ++i) put(&three, 1.0f);
  const ReadResult r = named(three, "bad.ply");
  EXPECT_EQ(r.status, Status::kDataLoss);
  EXPECT_NE(r.error.find("file ends inside element vertex 3 of 4"), std::string::npos) << r.error;
  std::string five = three;
  for (int i = 0; i < 6; ++i) put(&five, 1.0f);
  const ReadResult extra = named(five, "bad.ply");
  EXPECT_EQ(extra.status, Status::kDataLoss);
  EXPECT_NE(extra.error.find("12 bytes after the last element"), std::string::npos) << extra.error;
  const std::string asc =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nend_header\n";
  EXPECT_EQ(named(asc + "1 2 3\n", "bad.ply").error,
            "bad.ply: line 9: file ends after 1 of 2 vertex elements");
  EXPECT_EQ(named(asc + "1 2 3\n4 5 6\n7 8 9\n", "bad.ply").error,
            "bad.ply: line 10: data after the last element the header declares");
  EXPECT_EQ(named(asc + "1 2 3 4\n4 5 6\n", "bad.ply").error,
            "bad.ply: line 8: 1 values more than element vertex has");
}

TEST(PointIoAbsurdSizes, NoHugeAllocationsNoOverflow) {
  const std::string pcds[] = {
      xyz_header(18446744073709551615ull, "binary"),
      xyz_header(18446744073709551615ull, "ascii") + "1 2 3\n",
      "VERSION 0.7\nFIELDS x y z\nWIDTH 4294967296\nHEIGHT 4294967296\nDATA binary\n",
      "VERSION 0.7\nFIELDS x y z\nWIDTH 99999999999999999999999\nDATA binary\n",
      xyz_header(1000, "binary", "x y z d", "4 4 4 8", "F F F F", "1 1 1 1048576"),
      xyz_header(1000, "binary", "x y z d", "4 4 4 8", "F F F F", "1 1 1 1048577"),
      // 357913941 points * 12 bytes fit uint32 but not a 9-byte LZF block.
      compressed_pcd(std::string("\x00\x00", 2), 4294967292u, 357913941u),
  };
  for (const std::string& f : pcds) {
    SCOPED_TRACE(f.substr(0, 120));
    EXPECT_TRUE(is_clean_error(named(f), "bad.pcd"));
  }
  const std::string ply_head = "ply\nformat binary_little_endian 1.0\n";
  const std::string xyz_props = "property float x\nproperty float y\nproperty float z\n";
  const std::string plys[] = {
      ply_head + "element vertex 4611686018427387904\n" + xyz_props + "end_header\n1234",
      ply_head + "element vertex 99999999999999999999\n" + xyz_props + "end_header\n",
      ply_head + "element vertex 1\n" + xyz_props +
          "element face 18446744073709551615\nproperty list uchar int v\nend_header\n"
          "123456789012\x03",
      ply_head + "element vertex 1\n" + xyz_props +
          "element face 1\nproperty list uint int v\nend_header\n123456789012\xff\xff\xff\x7f",
      "ply\nformat ascii 1.0\nelement vertex 18446744073709551615\n" + xyz_props +
          "end_header\n1 2 3\n",
  };
  for (const std::string& f : plys) {
    SCOPED_TRACE(f.substr(0, 200));
    EXPECT_TRUE(is_clean_error(named(f, "bad.ply"), "bad.ply"));
  }
  // An element without properties takes no bytes, however many there are: valid, and instant.
  const ReadResult hollow =
      named(ply_head + "element vertex 1\n" + xyz_props +
                "element nothing 18446744073709551615\nend_header\n" + std::string(12, '\0'),
            "bad.ply");
  ASSERT_TRUE(hollow.ok()) << hollow.error;
  EXPECT_EQ(hollow.cloud.size(), 1u);
}

TEST(PointIoLzf, BadStreamsInsidePcd) {
  const struct {
    std::string stream;
    const char* message;
  } bad[] = {
      {std::string("\x20\x00", 2), "back reference before the start of the output"},
      {std::string("\x05"
                   "abc",
                   4),
       "run needs more input than the stream has"},
      {std::string("\x00"
                   "a"
                   "\xe0",
                   3),
       "run needs more input than the stream has"},
      {std::string("\x00"
                   "a"
                   "\xe0\xff",
                   4),
       "run needs more input than the stream has"},
      {std::string("\x00"
                   "a"
                   "\xe0\xff\x00",
                   5),
       "run writes past the declared uncompressed size"},
      {std::string("\x0b"
                   "abcdefghijkl",
                   13),
       "stream ends before the declared uncompressed size"},
      {std::string("\x00"
                   "a"
                   "\x20\x01",
                   4),
       "back reference before the start of the output"},
  };
  for (const auto& b : bad) {
    SCOPED_TRACE(b.message);
    const ReadResult r = named(compressed_pcd(b.stream, 12 * 2, 2));
    EXPECT_EQ(r.status, Status::kDataLoss);
    EXPECT_TRUE(is_clean_error(r, "bad.pcd"));
    EXPECT_NE(r.error.find(std::string("bad LZF stream: ") + b.message), std::string::npos)
        << r.error;
  }
}

TEST(PointIoBadInput, WrongTypesAndMissingFields) {
  const struct {
    std::string file;
    const char* name;
    const char* error;
  } cases[] = {
      {"VERSION 0.7\nFIELDS x y z\nVIEWPOINT 0 0 0 1 0 0\nPOINTS 0\nDATA ascii\n", "vp.pcd",
       "vp.pcd: line 3: VIEWPOINT needs 7 finite numbers, tx ty tz qw qx qy qz, with a nonzero quaternion"},
      {"VERSION 0.7\nFIELDS x y z\nVIEWPOINT 0 0 0 0 0 0 0\nPOINTS 0\nDATA ascii\n", "vp.pcd",
       "vp.pcd: line 3: VIEWPOINT needs 7 finite numbers, tx ty tz qw qx qy qz, with a nonzero quaternion"},
      {"VERSION 0.7\nFIELDS x y z\nVIEWPOINT 0 nan 0 1 0 0 0\nPOINTS 0\nDATA ascii\n", "vp.pcd",
       "vp.pcd: line 3: VIEWPOINT needs 7 finite numbers, tx ty tz qw qx qy qz, with a nonzero quaternion"},
      {"VERSION 0.7\nFIELDS x y z\nVIEWPOINT 0 0 0 1 0 0 x\nPOINTS 0\nDATA ascii\n", "vp.pcd",
       "vp.pcd: line 3: VIEWPOINT needs 7 finite numbers, tx ty tz qw qx qy qz, with a nonzero quaternion"},
      {xyz_header(1, "ascii", "x y z", "4 4 4", "I F F"), "bad.pcd",
       "bad.pcd: line 2: field 'x' is I4 COUNT 1; x, y, z must be F4 or F8, COUNT 1"},
      {xyz_header(1, "ascii", "x y z", "2 4 4"), "bad.pcd",
       "bad.pcd: line 2: field 'x' is F2; floats are F4 or F8"},
      {xyz_header(1, "ascii", "x y z", "4 4 4", "F F F", "1 2 1"), "bad.pcd",
       "bad.pcd: line 2: field 'y' is F4 COUNT 2; x, y, z must be F4 or F8, COUNT 1"},
      {xyz_header(1, "ascii", "x y w"), "bad.pcd",
       "bad.pcd: line 2: PCD FIELDS lack one of x, y, z"},
      {xyz_header(1, "ascii", "x y z x", "4 4 4 4", "F F F F", "1 1 1 1"), "bad.pcd",
       "bad.pcd: line 2: field 'x' given twice"},
      {xyz_header(1, "ascii", "x y z", "4 4 3"), "bad.pcd",
       "bad.pcd: line 3: SIZE '3' is not 1, 2, 4 or 8"},
      {xyz_header(1, "ascii", "x y z", "4 4"), "bad.pcd",
       "bad.pcd: line 3: SIZE has 2 values for 3 fields"},
      {xyz_header(1, "ascii", "x y z", "4 4 4", "F F D"), "bad.pcd",
       "bad.pcd: line 4: TYPE 'D' is not F, I or U"},
      {xyz_header(1, "lzma"), "bad.pcd",
       "bad.pcd: line 10: DATA 'lzma' is not ascii, binary or binary_compressed"},
      {"VERSION 0.9\n", "bad.pcd",
       "bad.pcd: line 1: unsupported PCD VERSION '0.9' (0.5, 0.6, 0.7)"},
      {"VERSION 0.7\nFIELDS x y z\nCOLOR red\n", "bad.pcd",
       "bad.pcd: line 3: unknown PCD header keyword 'COLOR'"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH 3\n", "bad.pcd",
       "bad.pcd: line 4: PCD header ends without a DATA line"},
      {"VERSION 0.7\nFIELDS x y z\nWIDTH -3\n", "bad.pcd",
       "bad.pcd: line 3: WIDTH needs one non-negative integer"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty int x\nproperty float y\n"
       "property float z\nend_header\n1 2 3\n",
       "bad.ply", "bad.ply: line 3: vertex property x must be float or double"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\n"
       "property float z\nend_header\n1 2 3\n",
       "bad.ply", "bad.ply: line 3: vertex property x must be float or double"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
       "end_header\n1 2\n",
       "bad.ply", "bad.ply: line 3: element vertex has no property z"},
      {"ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n3 1 2 3\n",
       "bad.ply", "bad.ply: line 5: PLY file has no element vertex"},
      {"ply\nformat ascii 2.0\n", "bad.ply",
       "bad.ply: line 2: format line is not '<encoding> 1.0'"},
      {"ply\nformat binary_middle_endian 1.0\n", "bad.ply",
       "bad.ply: line 2: unknown PLY format 'binary_middle_endian'"},
      {"ply\nformat ascii 1.0\nproperty float x\n", "bad.ply",
       "bad.ply: line 3: property before any element"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty int128 x\n", "bad.ply",
       "bad.ply: line 4: property line is not 'property <type> <name>' or "
       "'property list <integer type> <type> <name>'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty list float int x\n", "bad.ply",
       "bad.ply: line 4: property line is not 'property <type> <name>' or "
       "'property list <integer type> <type> <name>'"},
      {"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "bad.ply",
       "bad.ply: line 5: PLY header ends without end_header"},
      {"ply\nelement vertex 1\nend_header\n", "bad.ply",
       "bad.ply: line 3: PLY header has no format line"},
      {"plyx\n", "bad.ply", "bad.ply: line 1: not a PLY file (no 'ply' first line)"},
      {"x y\n1 2\n", "bad.xyz", "bad.xyz: line 1: header names some but not all of x, y, z"},
      {"# only a comment\n", "bad.xyz", "bad.xyz: line 1: no point lines in the file"},
      {"x y z\n", "bad.xyz", "bad.xyz: line 1: no point lines in the file"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const ReadResult r = named(c.file, c.name);
    EXPECT_TRUE(is_clean_error(r, c.name));
    EXPECT_EQ(r.error, c.error);
    EXPECT_NE(r.status, Status::kOk);
  }
}

TEST(PointIoBadInput, BadNumbersNameLineAndToken) {
  const std::string pcd =
      "VERSION 0.7\nFIELDS x y z i\nSIZE 4 4 4 4\nTYPE F F F U\n"
      "COUNT 1 1 1 1\nWIDTH 2\nPOINTS 2\nDATA ascii\n1 2 3 4\n";
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n"
      "property float y\nproperty float z\nproperty uchar q\n"
      "element face 1\nproperty list uchar int v\nend_header\n1 2 3 4\n";
  const struct {
    std::string file;
    const char* name;
    const char* error;
  } cases[] = {
      {pcd + "1 abc 3 4\n", "n.pcd", "n.pcd: line 10: bad number 'abc'"},
      {pcd + "1 2.0.0 3 4\n", "n.pcd", "n.pcd: line 10: bad number '2.0.0'"},
      {pcd + "1 2 3 four\n", "n.pcd", "n.pcd: line 10: bad number 'four'"},
      {pcd + "1e39 2 3 4\n", "n.pcd", "n.pcd: line 10: number out of range '1e39'"},
      {pcd + "0x10 2 3 4\n", "n.pcd", "n.pcd: line 10: bad number '0x10'"},
      {ply + "1 2 x 4\n3 0 1 2\n", "n.ply", "n.ply: line 12: bad number 'x'"},
      {ply + "1 2 3 4.5\n3 0 1 2\n", "n.ply", "n.ply: line 12: bad number '4.5'"},
      {ply + "1 2 3 4\n-1 0 1\n", "n.ply", "n.ply: line 13: bad list count '-1'"},
      {"1 2 3\n4 5 6x\n", "n.xyz", "n.xyz: line 2: bad number '6x'"},
      {"1 2 3\nx y z\n", "n.xyz", "n.xyz: line 2: bad number 'x'"},
      {"1,2,,4\n", "n.csv", "n.csv: line 1: bad number ''"},
      {"1 2 3\n1 2 1e400\n", "n.xyz", "n.xyz: line 2: number out of range '1e400'"},
      {"hello world\n", "n.xyz", "n.xyz: line 1: bad number 'hello'"},
      {"a 2 3\n4 5 6\n", "n.xyz", "n.xyz: line 1: bad number 'a'"},  // not a header
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const ReadResult r = named(c.file, c.name);
    EXPECT_EQ(r.status, Status::kInvalidArgument);
    EXPECT_EQ(r.error, c.error);
  }
  const ReadResult few = named(ply + "1 2 3 4\n3 0 1\n", "n.ply");
  EXPECT_EQ(few.status, Status::kDataLoss);  // a short line reads as a cut one
  EXPECT_EQ(few.error, "n.ply: line 13: too few values for element face");
  // Out of float range only once scaled: F8 1e300 in metres.
  std::string f8 = xyz_header(1, "binary", "x y z", "8 8 8");
  put(&f8, 1e300);
  put(&f8, 0.0);
  put(&f8, 0.0);
  const ReadResult big = named(f8);
  EXPECT_EQ(big.status, Status::kInvalidArgument);
  EXPECT_NE(big.error.find("out of float range"), std::string::npos) << big.error;
}

TEST(PointIoBadInput, EmptyMissingDirectoryAndBinaryText) {
  for (PointFormat f : {PointFormat::kAuto, PointFormat::kPcd, PointFormat::kPly, PointFormat::kXyz,
                        PointFormat::kCsv}) {
    const ReadResult r = parse("", f, Units::kMetres, "empty.pcd");
    EXPECT_EQ(r.status, Status::kInvalidArgument);
    EXPECT_EQ(r.error, "empty.pcd: empty file");
  }
  const ReadResult missing = read_points("/nonexistent/dir/scan.pcd");
  EXPECT_EQ(missing.status, Status::kNotFound);
  EXPECT_EQ(missing.error, "/nonexistent/dir/scan.pcd: cannot open: No such file or directory");
  testing::ScratchDir dir;
  const ReadResult is_dir = read_points(dir.path());
  EXPECT_EQ(is_dir.status, Status::kInvalidArgument);
  EXPECT_EQ(is_dir.error, dir.path() + ": is a directory");
  const std::string empty = dir.file("empty.ply");
  ASSERT_TRUE(testing::write_bytes(empty, ""));
  EXPECT_EQ(read_points(empty).error, empty + ": empty file");
  EXPECT_EQ(named(std::string("1 2 3\n4 5\x01 6\n", 13), "b.xyz").error,
            "b.xyz: byte 9: binary byte in a text point file");
  EXPECT_EQ(named(std::string("VERSION 0.7\nFIE\0LDS x\n", 22), "b.pcd").error,
            "b.pcd: byte 15: binary byte in the PCD header");
}

// Random corruption of valid files: whatever happens, the result is consistent and clean.
TEST(PointIoFuzz, MutatedFilesNeverBreakTheContract) {
  const std::string seeds[] = {small_binary_pcd(),
                               small_compressed_pcd(),
                               small_binary_ply(false),
                               small_binary_ply(true),
                               kAsciiPcd,
                               kAsciiPly,
                               "x,y,z,i\n1,2,3,4\n5,6,7,8\n"};
  std::mt19937 rng(1234);
  int failures = 0;
  for (int iter = 0; iter < 20000; ++iter) {
    std::string f = seeds[static_cast<std::size_t>(iter) % (sizeof seeds / sizeof seeds[0])];
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits && !f.empty(); ++e) {
      const std::size_t at = rng() % f.size();
      switch (rng() % 4) {
        case 0:
          f[at] = static_cast<char>(rng());
          break;
        case 1:
          f.erase(at, 1 + rng() % 8);
          break;
        case 2:
          f.insert(at, 1, static_cast<char>(rng()));
          break;
        default:
          f[at] = "0123456789 \n-.e"[rng() % 16];
          break;
      }
    }
    const ReadResult r = named(f, "fuzz");
    if (r.ok()) {
      EXPECT_TRUE(r.error.empty());
      EXPECT_EQ(r.cloud.size(), r.stats.points_read - r.stats.nan_skipped);
    } else {
      ++failures;
      ASSERT_TRUE(is_clean_error(r, "fuzz")) << iter;
    }
  }
  EXPECT_GT(failures, 5000);
}

}  // namespace
}  // namespace levelscan::sim
