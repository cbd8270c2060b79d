#pragma once
/// JSON of the core's result types, as `levelscan scan --json` (and `decompose`) print them.
/// Lengths in metres, areas in m^2; vectors are [x, y, z], image-axis pairs [u, v].
#include <nlohmann/json.hpp>

#include "cloud_input.hpp"
#include "levelscan/core/config.hpp"
#include "levelscan/core/results.hpp"
#include "levelscan/core/scan_params.hpp"
#include "plane_rotation.hpp"

namespace levelscan::tools {

/// A float as a JSON number with 7 significant digits (what a float holds), null if not finite.
nlohmann::json json_number(float v);
/// [x, y, z] of json_number.
nlohmann::json json_vec3(const Eigen::Vector3f& v);

/// The "input" object of a command's JSON: path, units, points, rejected (the reader's NaN/Inf
/// records plus `core_rejected`, what the engine refused), records_read, nan_skipped.
nlohmann::json input_json(const LoadedCloud& in, std::uint64_t core_rejected);

/// One plane-table row: id, level_m, area_m2, origin_m, mean/var/std/mode, points, pixels, bbox,
/// rotation_deg {h, v}, and the raster area, perimeter, spacing and pixel box behind the area.
nlohmann::json plane_json(const PlaneStats& p, RotationDeg rotation = {});
/// The scan's counters (points in, rejected, scanned, in planes; levels, components, planes).
nlohmann::json summary_json(const ScanSummary& s);
/// Every ScanParams field, named like the command's options.
nlohmann::json scan_params_json(const ScanParams& p);
/// {plane, area_m2, level_m, width_m, height_m}, or null when no wall was found.
nlohmann::json wall_json(const WallReport& w);
/// {kind, plane, area_m2, width_m, height_m, level_m, center_m [u, v]}, or null for no door.
nlohmann::json door_json(const DoorReport& d);
/// The workspace's capacities.
nlohmann::json capacities_json(const Capacities& c);

}  // namespace levelscan::tools
