#pragma once
/// Point-cloud files for the host side: readers for PCD, PLY and XYZ/CSV text, writers for PCD,
/// PLY and XYZ. Errors are values; nothing here throws, and bad input never yields a partial cloud.
///
/// | input                                   | result                                            |
/// |-----------------------------------------|---------------------------------------------------|
/// | PCD 0.5-0.7 ascii/binary/binary_compr.  | x y z as F4 or F8, other fields ignored           |
/// | PLY ascii / binary little / big endian  | vertex x y z float/double, other props/elements   |
/// |                                         | (faces with lists) skipped                        |
/// | text: "1 2 3", "1,2,3", "1;2;3"         | three columns, extra columns ignored, '#' comment |
/// | text header "x,y,z,intensity"           | columns picked by name (x, y, z; "//X" also)      |
/// | NaN or Inf in any coordinate            | point skipped, counted in ReadStats::nan_skipped  |
/// | PCD VIEWPOINT tx ty tz qw qx qy qz      | ReadResult::viewpoint (points left as stored)     |
/// | cannot open                             | kNotFound                                         |
/// | truncated, header promises more/fewer   | kDataLoss, "<file>: byte N: ..." / "line N: ..."  |
/// | garbage, bad number, wrong type         | kInvalidArgument, "<file>: line N: ..."           |
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan::sim {

/// Length unit of the coordinates stored in a file; readers scale them to metres.
enum class Units : std::uint8_t { kMetres, kCentimetres, kMillimetres };

/// Parses "m", "cm" or "mm" (the `--units` option); false and *out untouched for anything else.
bool parse_units(std::string_view text, Units* out);
/// "m", "cm" or "mm".
const char* to_string(Units units);
/// Metres per unit: 1, 0.01 or 0.001.
double metres_per_unit(Units units);

/// File format; kAuto sniffs the content (and falls back to the file extension).
enum class PointFormat : std::uint8_t { kAuto, kPcd, kPly, kXyz, kCsv };

/// "auto", "pcd", "ply", "xyz" or "csv".
const char* to_string(PointFormat format);

/// A loaded cloud: finite points only, always in metres.
struct PointCloud {
  std::vector<float> xyz;  ///< interleaved x y z, metres

  /// Number of points (xyz.size() / 3).
  std::size_t size() const { return xyz.size() / 3; }
  /// A zero-copy view for the engine; valid while xyz is neither resized nor destroyed.
  levelscan::CloudView view() const {
    return levelscan::CloudView::interleaved(xyz.data(), size());
  }
};

/// What a reader saw. cloud.size() == points_read - nan_skipped.
struct ReadStats {
  std::uint64_t points_read = 0;  ///< point records in the file, including skipped ones
  std::uint64_t nan_skipped = 0;  ///< records with a NaN or Inf coordinate, not in the cloud
};

/// The sensor's pose in the file's frame (PCD's VIEWPOINT): where it stood and how it was turned.
/// Readers leave the points in the file's frame, as PCL does; to_sensor_frame moves them.
struct Viewpoint {
  double origin_m[3] = {0.0, 0.0, 0.0};
  double q_wxyz[4] = {1.0, 0.0, 0.0, 0.0};  ///< unit quaternion, w first

  /// True unless the pose is exactly the identity (every file format but PCD, and most PCDs).
  bool given() const {
    return origin_m[0] != 0.0 || origin_m[1] != 0.0 || origin_m[2] != 0.0 || q_wxyz[0] != 1.0 ||
           q_wxyz[1] != 0.0 || q_wxyz[2] != 0.0 || q_wxyz[3] != 0.0;
  }
};

/// Moves the points from the file's frame into the sensor's: p_sensor = R(q)^T (p - origin).
/// False (points untouched) when a moved coordinate would not fit a float.
bool to_sensor_frame(const Viewpoint& viewpoint, PointCloud& cloud);

/// Outcome of a read. On error the cloud is empty: there are no partial results.
struct ReadResult {
  /// kOk; kNotFound (cannot open); kDataLoss (truncated, or the header promises more or fewer
  /// points than there are); kInvalidArgument (garbage, bad number, unsupported type or layout);
  /// kResourceExhausted (out of memory).
  levelscan::Status status = levelscan::Status::kOk;
  /// One line, "<file>: line 12: ..." or "<file>: byte 4711: ..."; empty when ok.
  std::string error;
  PointCloud cloud;
  ReadStats stats;
  Viewpoint viewpoint;  ///< origin in metres; the identity unless a PCD's VIEWPOINT says otherwise

  bool ok() const { return status == levelscan::Status::kOk; }
};

/// Reads a point file whole, in the given units (scaled to metres), in the given or sniffed format.
ReadResult read_points(const std::string& path, Units units = Units::kMetres,
                       PointFormat format = PointFormat::kAuto);

/// Same, from bytes in memory; `name` stands for the file name in error messages. For tests and
/// fuzzing. kAuto sniffs the content (and then the extension of `name`).
ReadResult read_points_from_memory(const std::uint8_t* data, std::size_t size, PointFormat format,
                                   Units units, const std::string& name);

enum class PcdEncoding : std::uint8_t { kAscii, kBinary, kBinaryCompressed };
enum class PlyEncoding : std::uint8_t { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

/// Outcome of a write: kOk; kNotFound (directory missing); kUnavailable (cannot create or write);
/// kInvalidArgument (unknown extension); kOutOfRange (too many points for the format).
struct WriteResult {
  levelscan::Status status = levelscan::Status::kOk;
  std::string error;  ///< one line naming the file; empty when ok

  bool ok() const { return status == levelscan::Status::kOk; }
};

/// Writes PCD v0.7, fields x y z as F4, unorganized. ASCII uses the shortest exact float text,
/// so every encoding reads back bit for bit.
WriteResult write_pcd(const std::string& path, const levelscan::CloudView& points,
                      PcdEncoding enc = PcdEncoding::kBinary);
/// Writes PLY 1.0 with one element vertex of float x y z.
WriteResult write_ply(const std::string& path, const levelscan::CloudView& points,
                      PlyEncoding enc = PlyEncoding::kBinaryLittleEndian);
/// Writes "x y z" per line, shortest exact float text, no header. Text carries no point count, so
/// an empty cloud makes an empty file, which the reader rejects ("empty file").
WriteResult write_xyz(const std::string& path, const levelscan::CloudView& points);
/// Picks the writer by extension (case-insensitive): .pcd (binary), .ply (binary little endian),
/// .xyz and .txt ("x y z"), .csv ("x,y,z" header line, then comma-separated values).
WriteResult write_points(const std::string& path, const levelscan::CloudView& points);

}  // namespace levelscan::sim
