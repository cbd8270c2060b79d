#pragma once
/// Geometry shared by the ray caster, the truth integrator and the scene drawer.
#include <vector>

#include <Eigen/Core>

#include "levelscan/sim/scene.hpp"

namespace levelscan::sim::detail {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;

/// An axis-aligned rectangle in the (y, z) coordinates of a plane x = const.
struct RectYZ {
  double y0 = 0.0;
  double y1 = 0.0;
  double z0 = 0.0;
  double z1 = 0.0;
  bool contains(double y, double z) const { return y >= y0 && y <= y1 && z >= z0 && z <= z1; }
  double area() const { return (y1 - y0) * (z1 - z0); }
};

/// The hole the door cuts in the wall (the leaf grown by the frame gap for a flush leaf); false
/// when there is no door.
bool door_hole(const SceneSpec& scene, RectYZ* hole);
/// The leaf or opening itself (width x height at the door's centre).
RectYZ door_rect(const SceneSpec& scene);
/// A window's hole.
RectYZ window_rect(const WindowSpec& window);
/// Every hole in the front wall: the door's first (when there is a door), then the windows'.
std::vector<RectYZ> wall_holes(const SceneSpec& scene);
/// X of the plane the door's truth lives in: the leaf plane, or the wall plane for an opening.
double door_plane_x(const SceneSpec& scene);

/// Parameter t of the first hit of S + t d against the surfaces, with t in (t_min, t_max), or -1.
/// *hit_index receives the surface's index.
double first_hit(const std::vector<Surface>& surfaces, const Eigen::Vector3d& s,
                 const Eigen::Vector3d& d, double t_min, double t_max, std::size_t* hit_index);

/// The scanner's field of view, tested on sensor-frame directions: angle limits (radians) for a
/// pan/tilt head; for a pinhole the pyramid x > 0, tan_pan_min <= y/x <= tan_pan_max,
/// tan_tilt_min <= z/x <= tan_tilt_max.
struct FieldOfView {
  bool pinhole = false;
  double pan_min = 0.0;
  double pan_max = 0.0;
  double tilt_min = 0.0;
  double tilt_max = 0.0;
  double tan_pan_min = 0.0;
  double tan_pan_max = 0.0;
  double tan_tilt_min = 0.0;
  double tan_tilt_max = 0.0;
  explicit FieldOfView(const ScannerSpec& scanner);
  bool contains(const Eigen::Vector3d& v) const;
};

/// The grid actually cast: a whole number of steps spanning each range exactly. Steps are radians
/// of pan and tilt (kPanTilt) or steps of u = y/x and v = z/x (kPinhole).
struct RayGrid {
  std::size_t columns = 0;
  std::size_t rows = 0;
  double pan_step = 0.0;
  double tilt_step = 0.0;
};
RayGrid ray_grid(const SceneSpec& scene, const ScannerSpec& scanner);

/// Whether the box's shadow, cast from s onto the plane x = plane_x, overlaps the rectangle there.
bool shadow_overlaps(const Box& box, const Eigen::Vector3d& s, double plane_x, const RectYZ& rect);

}  // namespace levelscan::sim::detail
