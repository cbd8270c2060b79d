#pragma once
/// Loading a point file for a subcommand, and sizing the core's workspace from what was loaded.
#include <cstdint>
#include <string>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/scan_params.hpp"
#include "levelscan/sim/point_io.hpp"
#include "progress.hpp"

namespace levelscan::tools {

/// A loaded cloud with what the reader saw and how long it took.
struct LoadedCloud {
  std::string path;
  sim::Units units = sim::Units::kMetres;
  sim::PointCloud cloud;
  sim::ReadStats stats;
  sim::Viewpoint viewpoint;      ///< the file's sensor pose (PCD VIEWPOINT), identity otherwise
  bool in_sensor_frame = false;  ///< the points were moved by it (move_to_sensor_frame)
  double load_ms = 0;
  std::uint32_t decimate = 1;      ///< every decimate-th point of the file kept (--decimate)
  std::uint64_t decimated_out = 0; ///< points that left out
};

/// The --units option's text as a unit; false with "--units must be m, cm or mm (got TEXT)" in
/// `error` for any other.
bool parse_units_option(const std::string& text, sim::Units& out, std::string& error);

/// Reads `path` (any format pointio knows) in `units`. False with pointio's one-line message
/// ("FILE: line N: ..." / "FILE: byte N: ...") in `error`; also false for a file with no points.
bool load_cloud(const std::string& path, sim::Units units, const Progress& progress,
                LoadedCloud& out, std::string& error);

/// The forward view and a rangefinder's stream take the points in the scanner's frame (at the
/// origin, looking along +X): a file that gives the sensor's pose elsewhere has them moved into
/// it. Nothing to do (true) for a file without one; false with "FILE: ..." in `error` when a moved
/// point would not fit a float.
bool move_to_sensor_frame(LoadedCloud& in, const Progress& progress, std::string& error);

/// Bounding box of a cloud (all points finite).
struct CloudBox {
  Eigen::Vector3f min_m = Eigen::Vector3f::Zero(), max_m = Eigen::Vector3f::Zero();
};
CloudBox bounding_box(const CloudView& cloud);

/// A cloud read in metres that spans more than any rangefinder sees (kUnitHintSpan_m) was most
/// likely written in mm or cm: "FILE: the cloud spans N m; if its unit is mm or cm, give --units"
/// for a warning; empty otherwise.
inline constexpr float kUnitHintSpan_m = 1000.0f;
std::string unit_hint(const LoadedCloud& in);

/// False with "FILE: N points exceed the core's limit of M (keep every k-th point: --decimate k)"
/// in `error` when the cloud has more points than any workspace can hold (config.hpp:
/// kMaxPointsLimit); k is the least that fits.
bool within_point_limit(const LoadedCloud& in, std::string& error);

/// Keeps every `every`-th point of the cloud in file order (1: all of them), counting the others
/// in decimated_out. A scan's rows stay rows: its grid gets a coarser step along them.
void decimate_cloud(LoadedCloud& in, std::uint32_t every);

/// Capacities for scanning `cloud` with `params`: points = the cloud's size, levels enough for
/// its extent at lvlS, level images large enough for its extent at qD, or, with `auto_qd` (the
/// forward view chooses qD and fits it to the image capacity), the default image capacity. False
/// with a message naming the file or the parameter when the core's limits (config.hpp) are
/// exceeded.
bool capacities_for(const LoadedCloud& in, const ScanParams& params, bool auto_qd,
                    Capacities& out, std::string& error);

}  // namespace levelscan::tools
