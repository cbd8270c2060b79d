#pragma once
/// Synthetic forward-view scenes with ground truth: a pan/tilt rangefinder or a depth camera
/// ray-cast into a room of axis-aligned rectangles and boxes (front wall with a door, floor,
/// ceiling, side walls, furniture).
///
/// Frames. The room frame has X towards the front wall, Y left, Z up, metres, the floor at z = 0 and
/// the front wall in the plane x = SceneSpec::wall_x_m. The sensor sits at ScannerSpec::position_m;
/// its platform is misaligned by yaw (about +Z, positive turns left), pitch (positive looks up) and
/// roll (about +X): R_room_from_sensor = Rz(yaw) * Ry(-pitch) * Rx(roll). Points are reported in the
/// sensor frame (what the rangefinder reports): p_sensor = R^T (p_room - position).
///
/// Rays (Projection::kPanTilt). Pan is the azimuth atan2(y, x) and tilt the elevation
/// atan2(z, hypot(x, y)) of the ray in the sensor frame. The grid spans [pan_min, pan_max] x
/// [tilt_min, tilt_max] exactly: its step is the requested one shrunk so a whole number of steps
/// fits, and the outermost rays lie on the limits.
///
/// Rays (Projection::kPinhole, a depth camera: ToF, structured light, stereo). The rays go through
/// an image grid uniform in u = y/x (columns) and v = z/x (rows) in the sensor frame, so the
/// angular step shrinks by cos^2 towards the image's edges. The image is the rectangle
/// tan(pan_min) <= u <= tan(pan_max), tan(tilt_min) <= v <= tan(tilt_max): the same four limits are
/// the angles of the image's edges along its centre row and column. It is spanned exactly as
/// above, in u and v.
///
/// Determinism. Every random draw comes from a counter-based splitmix64 stream keyed by the seed and
/// the ray index, and Gaussian noise from Box-Muller on it, so a seed gives the same cloud on every
/// platform (up to the last bit of the C library's log/cos/sin, which the float output hides).
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "levelscan/core/status.hpp"

namespace levelscan::sim {

/// What is in the wall where the door is.
enum class DoorKind : std::uint8_t {
  kNone = 0,      ///< a blank wall
  kLeafRecessed,  ///< a door leaf some centimetres behind the wall plane, in a reveal
  kLeafFlush,     ///< a leaf (almost) in the wall plane, ringed left/right/top by a frame gap
  kOpening,       ///< an open doorway: a hole down to the floor, rays reach the room behind
};

/// "none", "leaf_recessed", "leaf_flush", "opening".
const char* to_string(DoorKind kind);
/// Parses the names to_string() gives; kInvalidArgument for anything else.
Result<DoorKind> parse_door_kind(std::string_view name);

/// An axis-aligned box standing in the room (furniture); it shadows what lies behind it.
struct Box {
  Eigen::Vector3d min_m{1.5, -0.4, 0.0};
  Eigen::Vector3d max_m{2.0, 0.4, 1.0};
};

/// The door in the front wall. Its bottom is on the floor; width/height are the leaf's (or the
/// opening's). The wall's hole is the leaf, grown by frame_gap_m left, right and top for kLeafFlush.
/// The wall itself is infinitely thin: an opening and a flush leaf's gap have no jambs (rays pass
/// straight to the back room); only a recessed leaf has a reveal, whose depth is leaf_offset_m.
struct DoorSpec {
  DoorKind kind = DoorKind::kLeafFlush;
  double width_m = 0.9;
  double height_m = 2.05;
  /// Y of the door's centre line, room frame.
  double center_y_m = 0.6;
  /// How far the leaf plane lies behind the wall plane (flush: 0-0.02 m, recessed: 0.05-0.25 m).
  double leaf_offset_m = 0.01;
  /// kLeafFlush: width of the gap between the wall and the leaf on the left, right and top.
  double frame_gap_m = 0.03;
  /// kLeafRecessed: model the reveal's side jambs and lintel as planes perpendicular to the wall
  /// (the recess floor is always modelled, as floor). Jambs are never in the wall or door truth.
  bool reveal_surfaces = true;
};

/// A window in the front wall: a rectangular hole that does not reach the floor (its sill is
/// above it) nor the ceiling. Rays through it meet the surface behind the windows
/// (SceneSpec::window_back_depth_m) or nothing. Like the door's hole, it is not wall.
struct WindowSpec {
  /// Y of the window's centre line, room frame.
  double center_y_m = -1.0;
  double width_m = 1.0;
  /// Height of its lower edge above the floor.
  double sill_m = 0.9;
  double height_m = 1.2;
};

/// A room seen from inside: the front wall at x = wall_x_m spanning y in [-wall_width_m/2,
/// wall_width_m/2] and z in [0, room_height_m]; floor, ceiling and side walls from x = back_x_m to
/// the wall; behind the wall, a back room reached through the door's hole.
struct SceneSpec {
  double wall_x_m = 3.0;
  double wall_width_m = 4.0;
  double room_height_m = 2.7;
  /// Where floor, ceiling and side walls begin (behind the sensor).
  double back_x_m = -1.0;
  bool floor = true;
  bool ceiling = true;
  bool side_walls = true;
  DoorSpec door;
  /// Depth of the room behind the wall seen through the hole (gap or doorway); 0: nothing there,
  /// rays through the hole return no point.
  double back_room_depth_m = 1.0;
  /// Width of that room, centred on the door and clipped to the wall's width.
  double back_room_width_m = 3.0;
  std::vector<Box> occluders;
  /// Windows in the front wall (none by default); each keeps clear of the door's hole and of the
  /// others.
  std::vector<WindowSpec> windows;
  /// How far behind the wall the surface seen through the windows lies: a plane parallel to the
  /// wall (kBackRoom), wide enough for every ray through them; 0: nothing there (outdoors), rays
  /// through a window return no point. It stands behind the door's hole too (rays through it
  /// meet whichever of it and the door's back room is nearer); none without windows.
  double window_back_depth_m = 0.0;
};

/// How the rays are laid out (see the file comment): a pan/tilt head or a pinhole camera.
enum class Projection : std::uint8_t {
  kPanTilt = 0,  ///< rows and columns uniform in tilt and pan angle
  kPinhole,      ///< rows and columns uniform in z/x and y/x (an image grid)
};
/// "pan-tilt", "pinhole".
const char* to_string(Projection projection);
/// Parses the names to_string() gives; kInvalidArgument for anything else.
Result<Projection> parse_projection(std::string_view name);

/// The rangefinder: pose, angular grid and error model.
struct ScannerSpec {
  Eigen::Vector3d position_m{0.0, 0.0, 1.2};
  double yaw_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
  Projection projection = Projection::kPanTilt;
  /// Field of view. kPanTilt: angle limits; kPinhole: the image's edges (each within +-85 deg).
  double pan_min_deg = -45.0;
  double pan_max_deg = 45.0;
  double tilt_min_deg = -35.0;
  double tilt_max_deg = 35.0;
  /// Angular step of the pan axis (columns); when 0 it is derived from spacing_m at the wall's
  /// distance. kPinhole: the step at the image's centre (columns tan(step) apart in y/x).
  double step_deg = 0.0;
  /// Target point spacing across the wall straight ahead (used when step_deg is 0); for a pinhole
  /// the spacing at the image centre, which on a wall square to the camera holds everywhere.
  double spacing_m = 0.01;
  /// The tilt axis's step (rows) over the pan axis's: scanners whose rows lie further apart (or
  /// closer) than their columns. 1 = a square grid.
  double tilt_per_pan_step = 1.0;
  /// Gaussian range noise, sigma along the ray.
  double range_noise_m = 0.0;
  /// Probability that a ray returns nothing.
  double dropout_probability = 0.0;
  /// Encoder jitter: each ray's pan and tilt move by a uniform draw within +-this share of their
  /// steps (0 = an exact grid; 0.5 = each ray anywhere in its cell). kPinhole: u and v move by
  /// that share of the pixel's steps.
  double angle_jitter = 0.0;
  /// Rays in random directions instead of the grid's (a non-repeating scan pattern, a randomly
  /// thinned cloud): as many rays as the grid has, each drawn evenly over its field of view, in
  /// solid angle for pan/tilt (pan and the sine of tilt uniform), in u and v for a pinhole.
  /// angle_jitter is then moot.
  bool random_directions = false;
  /// Hits farther than this (before noise) return nothing.
  double max_range_m = 30.0;
};

/// What each point is a sample of.
enum class SurfaceKind : std::uint8_t {
  kFrontWall = 0,
  kDoorLeaf,
  kReveal,  ///< a jamb or the lintel of a recessed leaf's reveal
  kFloor,
  kCeiling,
  kSideWall,
  kBackRoom,  ///< any surface behind the front wall seen through its hole
  kOccluder,
};
const char* to_string(SurfaceKind kind);

/// One axis-aligned rectangle: coordinate `axis` equals offset_m; the other two, in the order
/// (axis + 1) % 3 then (axis + 2) % 3, lie in [lo_m, hi_m].
struct Surface {
  SurfaceKind kind = SurfaceKind::kFrontWall;
  std::uint8_t axis = 0;
  double offset_m = 0.0;
  double lo_m[2] = {0.0, 0.0};
  double hi_m[2] = {0.0, 0.0};
};

/// The truth of one generated scan. Areas are true surface areas (m^2), computed from the geometry
/// (see compute_truth), never from the points.
struct SceneTruth {
  DoorKind door_kind = DoorKind::kNone;
  /// Perpendicular distance from the sensor to the wall plane (room X).
  double wall_distance_m = 0.0;
  /// Wall rectangle inside the field of view, not shadowed by occluders, without the door's hole
  /// and the windows.
  double wall_visible_area_m2 = 0.0;
  /// The wall rectangle without the holes (what an unobstructed, wide view would show).
  double wall_full_area_m2 = 0.0;
  /// The windows' holes (width x height summed; 0 without windows).
  double window_area_m2 = 0.0;
  /// Leaf: its visible area (FOV, shadows, and for a recess the reveal's parallax). Opening: the
  /// hole's area in the wall plane inside the FOV and not shadowed. None: 0.
  double door_visible_area_m2 = 0.0;
  /// width x height of the leaf or opening (0 for none).
  double door_full_area_m2 = 0.0;
  double door_width_m = 0.0;
  double door_height_m = 0.0;
  /// Perpendicular distance from the sensor to the door's plane (leaf plane; wall plane for an
  /// opening).
  double door_distance_m = 0.0;
  Eigen::Vector3d door_center_room_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d door_center_sensor_m = Eigen::Vector3d::Zero();
  /// The wall's normal in the sensor frame, pointing from the sensor towards the wall; (1, 0, 0)
  /// when the scanner is square to it.
  Eigen::Vector3d wall_normal_sensor = Eigen::Vector3d::UnitX();
  /// The grid actually cast. kPinhole: the steps at the image centre, atan of the u and v steps.
  double pan_step_deg = 0.0;
  double tilt_step_deg = 0.0;
  std::size_t columns = 0;
  std::size_t rows = 0;
  std::size_t rays = 0;
  std::size_t points = 0;
  std::size_t dropouts = 0;  ///< rays dropped by dropout_probability
  std::size_t misses = 0;    ///< rays that hit nothing within max_range_m
};

/// The rays' angular step (degrees) before it is fitted to the limits: step_deg, or the angle of
/// spacing_m at the wall's perpendicular distance.
double requested_step_deg(const SceneSpec& scene, const ScannerSpec& scanner);

/// kOk when the room, door, windows and boxes are consistent (door and windows inside the wall,
/// windows above the floor and clear of the door's hole and of each other, boxes between the
/// sensor and the wall, positive sizes); kInvalidArgument otherwise.
Status validate(const SceneSpec& scene);
/// kOk when the scanner sits inside the room, in front of every box, with sane limits and error
/// model; kInvalidArgument otherwise, kOutOfRange when the grid would exceed kMaxRays.
Status validate(const SceneSpec& scene, const ScannerSpec& scanner);

/// Most rays one generate() call casts (a guard against a step of 1e-9 degrees).
inline constexpr std::size_t kMaxRays = std::size_t{1} << 24;

/// Every rectangle the rays can hit, in the room frame (the front wall split around its holes,
/// boxes as six faces each).
Status build_surfaces(const SceneSpec& scene, std::vector<Surface>& out);

/// The room-from-sensor rotation for the scanner's yaw/pitch/roll.
Eigen::Matrix3d room_from_sensor(const ScannerSpec& scanner);

/// Ray-casts the scene. xyz_out gets x y z per point (sensor frame, metres), truth_out the truth
/// and ray counters; labels_out, when given, one SurfaceKind per point. Same seed, same output.
Status generate(const SceneSpec& scene, const ScannerSpec& scanner, std::uint64_t seed,
                std::vector<float>& xyz_out, SceneTruth& truth_out,
                std::vector<SurfaceKind>* labels_out = nullptr);

/// The truth without casting: visible areas by exact scanline integration (see the .cpp): per row
/// of the wall (and leaf) plane the visible set is an interval list — rectangle, minus the hole,
/// cut to the field of view (whose boundary crossings are solved in closed form), minus each box's
/// shadow (the convex hull of its corners projected from the sensor). Rows are Gauss-integrated in
/// slices of at most max_slice_m between the breakpoints, bisected where needed (error ~1e-7 m^2).
Status compute_truth(const SceneSpec& scene, const ScannerSpec& scanner, SceneTruth& truth_out,
                     double max_slice_m = 0.002);

/// The slow, obvious reference for compute_truth: one jittered sample per cell_m cell (stratified,
/// unbiased), each tested by a ray back to the sensor against the FOV and every surface.
Status compute_truth_by_rays(const SceneSpec& scene, const ScannerSpec& scanner,
                             SceneTruth& truth_out, double cell_m = 0.002);

/// Limits for random_scene(): what varies and by how much.
struct RandomSceneOptions {
  /// Door kind to use; random among all four when `random_door` is true.
  DoorKind door = DoorKind::kLeafFlush;
  bool random_door = true;
  /// The door's size (its height at most 0.15 m under the ceiling).
  double door_width_min_m = 0.8;
  double door_width_max_m = 1.0;
  double door_height_min_m = 2.0;
  double door_height_max_m = 2.1;
  double wall_distance_min_m = 2.5;
  double wall_distance_max_m = 4.0;
  double wall_width_min_m = 3.0;
  double wall_width_max_m = 5.0;
  double room_height_min_m = 2.5;
  double room_height_max_m = 3.0;
  /// The scanner's height above the floor and its offset from the wall's centre line (|y|).
  double scanner_z_min_m = 1.0;
  double scanner_z_max_m = 1.5;
  double scanner_y_max_m = 0.3;
  int occluders_min = 0;
  int occluders_max = 2;
  /// When false (default), boxes are placed so their shadow misses the door by >= 5 cm.
  bool occluders_may_shadow_door = false;
  double max_yaw_deg = 3.0;
  double max_pitch_deg = 2.0;
  double max_roll_deg = 0.0;
  double max_noise_m = 0.01;
  double max_dropout_probability = 0.02;
  double spacing_min_m = 0.005;
  double spacing_max_m = 0.025;
  /// Tilt step over pan step, drawn log-uniformly in [1/max, max] when max > 1 (after every other
  /// draw, so a seed's other choices stay put); the spacings of both axes then stay within
  /// [spacing_min_m, spacing_max_m], their geometric mean as drawn where it can.
  double max_tilt_per_pan_step = 1.0;
  /// Field of view: the wall's outline in the sensor frame plus this margin on every side.
  double fov_margin_deg = 5.0;
  /// ScannerSpec::angle_jitter of every scene (not drawn).
  double angle_jitter = 0.0;
  /// ScannerSpec::random_directions of every scene (not drawn).
  bool random_directions = false;
  /// ScannerSpec::projection of every scene (not drawn; the draws are the same for both). For a
  /// pinhole the image is fitted to the wall like the pan/tilt limits (the wall's outline in u and
  /// v plus fov_margin_deg), then cut to the camera's widest image, +-pinhole_max_pan_deg x
  /// +-pinhole_max_tilt_deg (a wide depth camera's 90 x 70 degrees by default): near or wide walls
  /// leave the view. pinhole_full_image takes that whole image instead, whatever the wall.
  Projection projection = Projection::kPanTilt;
  double pinhole_max_pan_deg = 45.0;
  double pinhole_max_tilt_deg = 35.0;
  bool pinhole_full_image = false;
  /// Fixed values instead of draws (the draws are still made, so a seed's other choices stay put).
  std::optional<double> wall_distance_m;
  std::optional<double> yaw_deg;
  std::optional<double> pitch_deg;
  std::optional<double> roll_deg;
  std::optional<double> noise_m;
  std::optional<double> spacing_m;
  std::optional<double> dropout_probability;
  /// The wall left beside the door's hole on the side it stands nearer (as its centre's draw
  /// falls): a door next to a corner. Unset: the door's centre as drawn, its hole at least 0.3 m
  /// from either side.
  std::optional<double> door_side_m;
  /// How far behind the wall a recessed leaf stands: 5-20 cm as drawn, or mapped onto
  /// [min, max] of this (the same draw: every seed keeps its other choices).
  std::optional<std::pair<double, double>> leaf_recess_m;
  /// Windows per scene, drawn in [windows_min, windows_max] after every other draw (so the 0 of
  /// the default makes no draw and leaves every seed's scene as it was): 0.6-1.5 m wide,
  /// 0.8-1.5 m tall (less where the ceiling is near), sill 0.6-1.2 m, each at least
  /// window_clearance_m from the wall's edges, the ceiling, the door's hole and the other
  /// windows; one that finds no room is left out.
  int windows_min = 0;
  int windows_max = 0;
  double window_clearance_m = 0.15;
  /// Behind the windows: nothing (outdoors) with this probability, else a plane
  /// window_back_min_m..window_back_max_m behind the wall. window_back_m fixes it (0: nothing).
  double window_outdoors_probability = 0.3;
  double window_back_min_m = 0.5;
  double window_back_max_m = 5.0;
  std::optional<double> window_back_m;
  /// Behind the door's hole: a back room drawn as for each kind (an opening's 1.5-4 m deep, a
  /// leaf's 0.5-1.5 m or none), unless this fixes its depth (0: nothing, as a doorway onto the
  /// dark or beyond the scanner's range). No draw changes: every seed keeps its other choices.
  std::optional<double> back_room_depth_m;
};

/// A drawn scene and the scanner that looks at it.
struct RandomScene {
  SceneSpec scene;
  ScannerSpec scanner;
};

/// Draws a varied room and scanner from the seed (deterministic); always valid.
RandomScene draw_scene(std::uint64_t seed, const RandomSceneOptions& options = {});
/// draw_scene(seed, options).scene.
SceneSpec random_scene(std::uint64_t seed, const RandomSceneOptions& options = {});
/// A field of view covering the wall's outline seen from the scanner's pose plus the margin (the
/// scanner's limits are replaced, the rest kept): pan/tilt angles, or for a pinhole the image
/// rectangle's edges (the outline's extent in y/x and z/x, as angles, plus the margin). Limits
/// stay within +-85 degrees.
ScannerSpec fit_fov_to_wall(const SceneSpec& scene, ScannerSpec scanner, double margin_deg);

}  // namespace levelscan::sim
