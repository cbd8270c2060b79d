#pragma once
/// What a level scan produces: per-plane statistics, a scan summary, and the forward view's wall
/// and door. Plain value types: drivers encode them onto the bus, sim prints them.
#include <cstdint>

#include <Eigen/Core>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// One accepted plane (a connected component of one level image), paper Table 1.
/// Vectors are (x, y, z) in the frame of the scanned cloud; (u, v) are the image axes, i.e. the two
/// axes other than the scan axis in order (X scan: u = Y, v = Z; Y scan: X, Z; Z scan: X, Y).
struct PlaneStats {
  std::uint16_t id = 0;           ///< index in the scan's plane table
  std::uint32_t level_index = 0;  ///< which level of the sweep (0 = nearest PCrngL)
  Axis axis = Axis::kX;
  float level_m = 0;              ///< dL (Eq. 7)
  float area_m2 = 0;              ///< boundary-corrected area (see DESIGN.md, "area")
  float raster_area_m2 = 0;       ///< pixels * qD^2, the paper's area
  float perimeter_m = 0;          ///< outer plus hole boundary length of the pixel region
  float spacing_m = 0;            ///< sample spacing used for the boundary correction
  Eigen::Vector3f mean_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f var_m2 = Eigen::Vector3f::Zero();
  Eigen::Vector3f std_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f mode_m = Eigen::Vector3f::Zero();  ///< centre of the most populated bin
  Eigen::Vector3f bbox_min_m = Eigen::Vector3f::Zero();
  Eigen::Vector3f bbox_max_m = Eigen::Vector3f::Zero();
  Eigen::Vector2f origin_m = Eigen::Vector2f::Zero();  ///< Iphys (u, v) of the level image (Eq. 9)
  std::uint32_t points = 0;
  std::uint32_t pixels = 0;
  /// The component's pixel box inside its level image, and that image's size.
  std::uint16_t px_min_u = 0, px_min_v = 0, px_max_u = 0, px_max_v = 0;
  std::uint16_t image_width = 0, image_height = 0;
};

/// Counters and status of one scan. Nothing is dropped without being counted here.
struct ScanSummary {
  Status status = Status::kOk;
  std::uint32_t points_in = 0;             ///< points offered by the caller
  std::uint32_t points_rejected = 0;       ///< NaN or Inf coordinates
  std::uint32_t points_over_capacity = 0;  ///< beyond the workspace's point capacity
  std::uint32_t points_outside_range = 0;  ///< outside a caller-given scan range
  std::uint32_t points_unscanned = 0;      ///< not reached because a capacity ran out
  std::uint32_t points_scanned = 0;
  std::uint32_t points_in_planes = 0;      ///< points carrying a plane label after the scan
  std::uint32_t levels = 0;
  std::uint32_t components = 0;            ///< connected components seen, accepted or not
  std::uint32_t planes = 0;                ///< accepted planes in the table
  std::uint32_t planes_dropped = 0;        ///< accepted but beyond the plane capacity
  float range_lo_m = 0, range_hi_m = 0;    ///< PCrngL, PCrngH actually used
};

enum class DoorKind : std::uint8_t { kNone = 0, kLeaf = 1, kOpening = 2 };

constexpr const char* to_string(DoorKind k) {
  return k == DoorKind::kLeaf ? "leaf" : k == DoorKind::kOpening ? "opening" : "none";
}

inline constexpr std::uint16_t kNoPlane = 0xFFFF;

/// The wall in front of the scanner: the largest accepted plane of the forward scan.
/// level_m is the plane's mean distance along X (its dL is in the plane table).
struct WallReport {
  bool found = false;
  std::uint16_t plane = kNoPlane;
  float area_m2 = 0, level_m = 0, width_m = 0, height_m = 0;
};

/// A door in that wall. For kOpening the plane is kNoPlane and the area is the opening's.
struct DoorReport {
  DoorKind kind = DoorKind::kNone;
  std::uint16_t plane = kNoPlane;
  float area_m2 = 0, width_m = 0, height_m = 0, level_m = 0;
  /// What closer objects (a box) hide of the door: area_m2 is what the scan sees, this the rest
  /// of an opening, or of the box of a leaf whose foot they hide (height_m reaches the floor).
  /// Of an opening a box hides at its side, what they hide of the notch it shows in (the
  /// doorway's extent behind the box is not known).
  float hidden_m2 = 0;
  Eigen::Vector2f center_m = Eigen::Vector2f::Zero();  ///< (u, v) of its box centre
};

}  // namespace levelscan
