#pragma once
/// Parameters of one level scan (paper 2.1-2.3). Lengths in metres.
#include <cstdint>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/core/status.hpp"

namespace levelscan {

/// Largest lvlS, qD and spacing accepted (metres): beyond it pixel areas and level windows stop
/// being meaningful (qD^2 overflows float long before FLT_MAX, and a spacing of 1e38 m made the
/// boundary correction of an area infinite).
inline constexpr float kMaxLengthParam_m = 1000.0f;

/// How a rangefinder's rays are spaced, which sets the shape of a sample's cell on a plane.
enum class CellModel : std::uint8_t {
  /// Even steps of pan and tilt angle (a scanning rangefinder, a lidar's rings): a cell widens off
  /// axis as the rays spread over the plane.
  kPanTilt,
  /// Even steps of y/x and z/x, a pinhole's image grid (a depth camera): a cell is the same size
  /// all over a plane that faces the camera.
  kPinhole,
};

struct ScanParams {
  Axis axis = Axis::kX;
  float lvlS_m = 0.03f;   ///< level step: half-width of a level, the accepted std along the axis
  float lvlRS = 3.0f;     ///< level range step: the level-estimation window is lvlS * lvlRS (>= 1)
  float qD_m = 0.02f;     ///< pixel size of the level images
  int close_px = 1;       ///< close radius in pixels (kernel 2r+1); fills sampling holes
  int open_px = 1;        ///< open radius in pixels (kernel 2r+1); removes stray points
  /// After close and open, enclosed holes up to this area are filled (sampling dropouts); 0 = off.
  /// Holes touching the image border, and larger ones (shadows, openings), stay.
  float fill_holes_max_m2 = 0;
  float min_area_m2 = 0.02f;
  std::uint32_t min_points = 20;
  /// Scan range [lo, hi] along the axis (Eq. 5); when not given, the cloud's own range.
  bool has_range = false;
  float range_lo_m = 0, range_hi_m = 0;
  /// Sample spacing for the boundary correction of areas; 0 = estimate per plane from density.
  float spacing_m = 0;
  /// For a rangefinder at the origin: place each point in the level image where its ray meets the
  /// level's plane (u, v scaled by dL / c_k), so range noise, which moves a point along its ray,
  /// does not scatter the image. Statistics still use the points as measured.
  bool project_from_origin = false;
  /// For a pan/tilt rangefinder at the origin with this angular step (radians): each point sets
  /// the pixels of its sample cell on the level's plane instead of one pixel, so the image is the
  /// union of the cells the scan covers, and the area needs no boundary correction. 0 = off.
  float footprint_rad = 0;
  /// The grid's tilt (row) step when its rows are spaced unlike its columns (radians), with
  /// footprint_rad then the pan (column) step; 0 = the same as footprint_rad.
  float footprint_tilt_rad = 0;
  /// The grid that footprint_rad and footprint_tilt_rad step; for kPinhole they are steps of the
  /// tangents y/x and z/x (radians at the image's centre).
  CellModel cells = CellModel::kPanTilt;
  /// The grid's roll on the level planes: its rows and columns, and so its cells, turned by this
  /// angle from the u and v axes (a scanner rolled about its forward axis whose cloud was then
  /// levelled). Within +-kMaxCellRoll_rad: beyond, a grid's rows and columns swap roles.
  float cell_roll_rad = 0;
  /// Keep a per-point plane label (Eq. 10).
  bool label_points = true;
};

/// The largest sample cell either way (radians, about 11.5 deg): beyond it no scan is valid.
inline constexpr float kMaxFootprint_rad = 0.2f;

/// The largest cell roll accepted, pi / 4 (radians).
inline constexpr float kMaxCellRoll_rad = 0.7853982f;

/// The sample cell's tilt step: footprint_tilt_rad, or footprint_rad when that is 0.
inline float footprint_tilt_step(const ScanParams& p) {
  return p.footprint_tilt_rad > 0 ? p.footprint_tilt_rad : p.footprint_rad;
}

/// kInvalidArgument for parameters outside their domain (lvlS or qD <= 0 or > kMaxLengthParam_m,
/// a spacing above kMaxLengthParam_m,
/// lvlRS < 1, NaN,
/// negative radii or minimums, an empty or inverted range).
Status validate(const ScanParams& p);

}  // namespace levelscan
