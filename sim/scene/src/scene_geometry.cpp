// Scene description: names, validation, the surfaces the rays can hit, the sensor's pose and grid.
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "levelscan/sim/scene.hpp"
#include "scene_internal.hpp"

namespace levelscan::sim {

using detail::kDegToRad;

const char* to_string(DoorKind kind) {
  switch (kind) {
    case DoorKind::kNone: return "none";
    case DoorKind::kLeafRecessed: return "leaf_recessed";
    case DoorKind::kLeafFlush: return "leaf_flush";
    case DoorKind::kOpening: return "opening";
  }
  return "unknown";
}

Result<DoorKind> parse_door_kind(std::string_view name) {
  for (DoorKind k : {DoorKind::kNone, DoorKind::kLeafRecessed, DoorKind::kLeafFlush,
                     DoorKind::kOpening}) {
    if (name == to_string(k)) return k;
  }
  return Status::kInvalidArgument;
}

const char* to_string(SurfaceKind kind) {
  switch (kind) {
    case SurfaceKind::kFrontWall: return "front_wall";
    case SurfaceKind::kDoorLeaf: return "door_leaf";
    case SurfaceKind::kReveal: return "reveal";
    case SurfaceKind::kFloor: return "floor";
    case SurfaceKind::kCeiling: return "ceiling";
    case SurfaceKind::kSideWall: return "side_wall";
    case SurfaceKind::kBackRoom: return "back_room";
    case SurfaceKind::kOccluder: return "occluder";
  }
  return "unknown";
}

const char* to_string(Projection projection) {
  switch (projection) {
    case Projection::kPanTilt: return "pan-tilt";
    case Projection::kPinhole: return "pinhole";
  }
  return "unknown";
}

Result<Projection> parse_projection(std::string_view name) {
  for (Projection p : {Projection::kPanTilt, Projection::kPinhole}) {
    if (name == to_string(p)) return p;
  }
  return Status::kInvalidArgument;
}

namespace detail {

RectYZ door_rect(const SceneSpec& scene) {
  const DoorSpec& d = scene.door;
  return RectYZ{d.center_y_m - 0.5 * d.width_m, d.center_y_m + 0.5 * d.width_m, 0.0, d.height_m};
}

bool door_hole(const SceneSpec& scene, RectYZ* hole) {
  if (scene.door.kind == DoorKind::kNone) return false;
  RectYZ r = door_rect(scene);
  if (scene.door.kind == DoorKind::kLeafFlush) {
    const double g = scene.door.frame_gap_m;
    r.y0 -= g;
    r.y1 += g;
    r.z1 += g;
  }
  *hole = r;
  return true;
}

RectYZ window_rect(const WindowSpec& w) {
  return RectYZ{w.center_y_m - 0.5 * w.width_m, w.center_y_m + 0.5 * w.width_m, w.sill_m,
                w.sill_m + w.height_m};
}

std::vector<RectYZ> wall_holes(const SceneSpec& scene) {
  std::vector<RectYZ> holes;
  RectYZ hole;
  if (door_hole(scene, &hole)) holes.push_back(hole);
  for (const WindowSpec& w : scene.windows) holes.push_back(window_rect(w));
  return holes;
}

double door_plane_x(const SceneSpec& scene) {
  const bool leaf = scene.door.kind == DoorKind::kLeafFlush ||
                    scene.door.kind == DoorKind::kLeafRecessed;
  return scene.wall_x_m + (leaf ? scene.door.leaf_offset_m : 0.0);
}

double first_hit(const std::vector<Surface>& surfaces, const Eigen::Vector3d& s,
                 const Eigen::Vector3d& d, double t_min, double t_max, std::size_t* hit_index) {
  double best = t_max;
  std::size_t best_i = surfaces.size();
  for (std::size_t i = 0; i < surfaces.size(); ++i) {
    const Surface& f = surfaces[i];
    const int a = f.axis;
    const double da = d[a];
    if (da == 0.0) continue;
    const double t = (f.offset_m - s[a]) / da;
    if (!(t > t_min) || !(t < best)) continue;
    const int u = (a + 1) % 3;
    const int v = (a + 2) % 3;
    const double pu = s[u] + t * d[u];
    if (pu < f.lo_m[0] || pu > f.hi_m[0]) continue;
    const double pv = s[v] + t * d[v];
    if (pv < f.lo_m[1] || pv > f.hi_m[1]) continue;
    best = t;
    best_i = i;
  }
  if (best_i == surfaces.size()) return -1.0;
  if (hit_index != nullptr) *hit_index = best_i;
  return best;
}

FieldOfView::FieldOfView(const ScannerSpec& scanner)
    : pinhole(scanner.projection == Projection::kPinhole),
      pan_min(scanner.pan_min_deg * kDegToRad),
      pan_max(scanner.pan_max_deg * kDegToRad),
      tilt_min(scanner.tilt_min_deg * kDegToRad),
      tilt_max(scanner.tilt_max_deg * kDegToRad),
      tan_pan_min(std::tan(pan_min)),
      tan_pan_max(std::tan(pan_max)),
      tan_tilt_min(std::tan(tilt_min)),
      tan_tilt_max(std::tan(tilt_max)) {}

bool FieldOfView::contains(const Eigen::Vector3d& v) const {
  if (pinhole) {  // the pyramid's four planar sides, in front of the camera
    return v.x() > 0.0 && v.y() >= tan_pan_min * v.x() && v.y() <= tan_pan_max * v.x() &&
           v.z() >= tan_tilt_min * v.x() && v.z() <= tan_tilt_max * v.x();
  }
  const double pan = std::atan2(v.y(), v.x());
  if (pan < pan_min || pan > pan_max) return false;
  const double tilt = std::atan2(v.z(), std::hypot(v.x(), v.y()));
  return tilt >= tilt_min && tilt <= tilt_max;
}

namespace {

// A pinhole's image: the pan/tilt recipe in u = y/x and v = z/x, the step being the image centre's.
RayGrid pinhole_grid(const ScannerSpec& scanner, double step_deg) {
  RayGrid g;
  const double du = std::tan(step_deg * kDegToRad);
  const double u_span =
      std::tan(scanner.pan_max_deg * kDegToRad) - std::tan(scanner.pan_min_deg * kDegToRad);
  const double v_span =
      std::tan(scanner.tilt_max_deg * kDegToRad) - std::tan(scanner.tilt_min_deg * kDegToRad);
  const double limit = static_cast<double>(kMaxRays);
  const double u_n = std::max(1.0, std::round(u_span / du));
  const double v_n = std::max(1.0, std::round(v_span / (du * scanner.tilt_per_pan_step)));
  if (!(u_n < limit) || !(v_n < limit)) return g;
  g.columns = static_cast<std::size_t>(u_n) + 1;
  g.rows = static_cast<std::size_t>(v_n) + 1;
  g.pan_step = u_span / u_n;
  g.tilt_step = v_span / v_n;
  return g;
}

}  // namespace

RayGrid ray_grid(const SceneSpec& scene, const ScannerSpec& scanner) {
  RayGrid g;
  const double step = requested_step_deg(scene, scanner);
  if (!(step > 0.0) || !std::isfinite(step)) return g;
  if (scanner.projection == Projection::kPinhole) {
    return step < 90.0 ? pinhole_grid(scanner, step) : g;
  }
  const double pan_span = scanner.pan_max_deg - scanner.pan_min_deg;
  const double tilt_span = scanner.tilt_max_deg - scanner.tilt_min_deg;
  const double limit = static_cast<double>(kMaxRays);
  const double pan_n = std::max(1.0, std::round(pan_span / step));
  const double tilt_n = std::max(1.0, std::round(tilt_span / (step * scanner.tilt_per_pan_step)));
  if (!(pan_n < limit) || !(tilt_n < limit)) return g;
  g.columns = static_cast<std::size_t>(pan_n) + 1;
  g.rows = static_cast<std::size_t>(tilt_n) + 1;
  g.pan_step = pan_span / pan_n * kDegToRad;
  g.tilt_step = tilt_span / tilt_n * kDegToRad;
  return g;
}

}  // namespace detail

double requested_step_deg(const SceneSpec& scene, const ScannerSpec& scanner) {
  if (scanner.step_deg > 0.0) return scanner.step_deg;
  const double distance = scene.wall_x_m - scanner.position_m.x();
  if (!(distance > 0.0) || !(scanner.spacing_m > 0.0)) return 0.0;
  return std::atan(scanner.spacing_m / distance) / kDegToRad;
}

namespace {

bool finite(double v) { return std::isfinite(v); }
bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

constexpr double kMinSize = 1e-3;
constexpr double kWallMargin = 0.01;

Status validate_door(const SceneSpec& scene) {
  const DoorSpec& d = scene.door;
  if (static_cast<int>(d.kind) > static_cast<int>(DoorKind::kOpening)) {
    return Status::kInvalidArgument;
  }
  if (d.kind == DoorKind::kNone) return Status::kOk;
  if (!finite(d.width_m) || !finite(d.height_m) || !finite(d.center_y_m) ||
      !finite(d.leaf_offset_m) || !finite(d.frame_gap_m)) {
    return Status::kInvalidArgument;
  }
  if (d.width_m < 0.05 || d.height_m < 0.05) return Status::kInvalidArgument;
  if (d.leaf_offset_m < 0.0 || d.leaf_offset_m > 1.0 || d.frame_gap_m < 0.0 ||
      d.frame_gap_m > 0.5) {
    return Status::kInvalidArgument;
  }
  if (d.kind == DoorKind::kLeafRecessed && d.leaf_offset_m < kMinSize) {
    return Status::kInvalidArgument;
  }
  detail::RectYZ hole;
  (void)detail::door_hole(scene, &hole);
  const double half = 0.5 * scene.wall_width_m;
  if (hole.y0 < -half + kWallMargin || hole.y1 > half - kWallMargin ||
      hole.z1 > scene.room_height_m - kWallMargin) {
    return Status::kInvalidArgument;
  }
  const bool through = d.kind == DoorKind::kLeafFlush || d.kind == DoorKind::kOpening;
  if (through && scene.back_room_depth_m > 0.0 && d.kind == DoorKind::kLeafFlush &&
      scene.back_room_depth_m <= d.leaf_offset_m + kMinSize) {
    return Status::kInvalidArgument;
  }
  return Status::kOk;
}

bool overlap(const detail::RectYZ& a, const detail::RectYZ& b) {
  return a.y0 < b.y1 && b.y0 < a.y1 && a.z0 < b.z1 && b.z0 < a.z1;
}

// Windows lie inside the wall above the floor and below the ceiling, clear of the door's hole
// and of each other (touching is allowed: the wall between them is then nothing).
Status validate_windows(const SceneSpec& scene) {
  if (!finite(scene.window_back_depth_m) || scene.window_back_depth_m < 0.0 ||
      scene.window_back_depth_m > 1000.0) {
    return Status::kInvalidArgument;
  }
  const double half = 0.5 * scene.wall_width_m;
  const std::vector<detail::RectYZ> holes = detail::wall_holes(scene);
  const std::size_t first = holes.size() - scene.windows.size();
  for (std::size_t i = first; i < holes.size(); ++i) {
    const WindowSpec& w = scene.windows[i - first];
    if (!finite(w.center_y_m) || !finite(w.width_m) || !finite(w.sill_m) || !finite(w.height_m)) {
      return Status::kInvalidArgument;
    }
    if (w.width_m < 0.05 || w.height_m < 0.05) return Status::kInvalidArgument;
    const detail::RectYZ& r = holes[i];
    if (r.y0 < -half + kWallMargin || r.y1 > half - kWallMargin || r.z0 < kWallMargin ||
        r.z1 > scene.room_height_m - kWallMargin) {
      return Status::kInvalidArgument;
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (overlap(r, holes[j])) return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

}  // namespace

Status validate(const SceneSpec& scene) {
  if (!finite(scene.wall_x_m) || !finite(scene.wall_width_m) || !finite(scene.room_height_m) ||
      !finite(scene.back_x_m) || !finite(scene.back_room_depth_m) ||
      !finite(scene.back_room_width_m)) {
    return Status::kInvalidArgument;
  }
  if (scene.wall_width_m < 0.1 || scene.room_height_m < 0.1 ||
      scene.wall_x_m < scene.back_x_m + 0.1 || scene.back_room_depth_m < 0.0 ||
      scene.back_room_width_m < 0.0 || scene.wall_width_m > 1000.0 ||
      scene.room_height_m > 1000.0 || scene.wall_x_m - scene.back_x_m > 1000.0 ||
      scene.back_room_depth_m > 1000.0) {
    return Status::kInvalidArgument;
  }
  LEVELSCAN_TRY(validate_door(scene));
  LEVELSCAN_TRY(validate_windows(scene));
  const double half = 0.5 * scene.wall_width_m;
  for (const Box& b : scene.occluders) {
    if (!finite(b.min_m) || !finite(b.max_m)) return Status::kInvalidArgument;
    for (int a = 0; a < 3; ++a) {
      if (!(b.max_m[a] - b.min_m[a] >= kMinSize)) return Status::kInvalidArgument;
    }
    if (b.min_m.z() < 0.0 || b.max_m.z() > scene.room_height_m || b.min_m.x() <= scene.back_x_m ||
        b.max_m.x() > scene.wall_x_m || b.min_m.y() < -half || b.max_m.y() > half) {
      return Status::kInvalidArgument;
    }
  }
  return Status::kOk;
}

Status validate(const SceneSpec& scene, const ScannerSpec& scanner) {
  LEVELSCAN_TRY(validate(scene));
  const ScannerSpec& s = scanner;
  if (!finite(s.position_m) || !finite(s.yaw_deg) || !finite(s.pitch_deg) || !finite(s.roll_deg) ||
      !finite(s.pan_min_deg) || !finite(s.pan_max_deg) || !finite(s.tilt_min_deg) ||
      !finite(s.tilt_max_deg) || !finite(s.step_deg) || !finite(s.spacing_m) ||
      !finite(s.range_noise_m) || !finite(s.dropout_probability) || !finite(s.max_range_m) || !finite(s.angle_jitter) ||
      !finite(s.tilt_per_pan_step)) {
    return Status::kInvalidArgument;
  }
  const Eigen::Vector3d& p = s.position_m;
  const double half = 0.5 * scene.wall_width_m;
  if (!(p.x() > scene.back_x_m && p.x() < scene.wall_x_m - 0.05 && p.y() > -half &&
        p.y() < half && p.z() > 0.0 && p.z() < scene.room_height_m)) {
    return Status::kInvalidArgument;
  }
  for (const Box& b : scene.occluders) {
    if (!(b.min_m.x() > p.x() + kMinSize)) return Status::kInvalidArgument;
  }
  if (std::fabs(s.yaw_deg) > 45.0 || std::fabs(s.pitch_deg) > 45.0 ||
      std::fabs(s.roll_deg) > 45.0) {
    return Status::kInvalidArgument;
  }
  if (!(s.pan_min_deg < s.pan_max_deg) || s.pan_min_deg < -170.0 || s.pan_max_deg > 170.0 ||
      s.pan_max_deg - s.pan_min_deg >= 180.0) {
    return Status::kInvalidArgument;
  }
  const bool pinhole = s.projection == Projection::kPinhole;
  if (!pinhole && s.projection != Projection::kPanTilt) return Status::kInvalidArgument;
  if (pinhole && (s.pan_min_deg < -85.0 || s.pan_max_deg > 85.0)) {
    return Status::kInvalidArgument;  // the image plane's u = tan(pan) stays finite
  }
  if (!(s.tilt_min_deg < s.tilt_max_deg) || s.tilt_min_deg < -85.0 || s.tilt_max_deg > 85.0) {
    return Status::kInvalidArgument;
  }
  if (s.step_deg < 0.0 || (s.step_deg == 0.0 && !(s.spacing_m > 0.0))) {
    return Status::kInvalidArgument;
  }
  if (!(s.tilt_per_pan_step >= 0.01 && s.tilt_per_pan_step <= 100.0)) return Status::kInvalidArgument;
  if (!(s.angle_jitter >= 0.0 && s.angle_jitter <= 0.5)) return Status::kInvalidArgument;
  if (s.range_noise_m < 0.0 || s.range_noise_m > 1.0 || s.dropout_probability < 0.0 ||
      s.dropout_probability > 1.0 || !(s.max_range_m > 0.0)) {
    return Status::kInvalidArgument;
  }
  const detail::RayGrid g = detail::ray_grid(scene, scanner);
  if (g.columns == 0 || g.rows == 0) return Status::kOutOfRange;
  if (static_cast<double>(g.columns) * static_cast<double>(g.rows) >
      static_cast<double>(kMaxRays)) {
    return Status::kOutOfRange;
  }
  return Status::kOk;
}

Eigen::Matrix3d room_from_sensor(const ScannerSpec& scanner) {
  const double yaw = scanner.yaw_deg * kDegToRad;
  const double pitch = -scanner.pitch_deg * kDegToRad;  // positive pitch looks up
  const double roll = scanner.roll_deg * kDegToRad;
  Eigen::Matrix3d rz;
  rz << std::cos(yaw), -std::sin(yaw), 0.0, std::sin(yaw), std::cos(yaw), 0.0, 0.0, 0.0, 1.0;
  Eigen::Matrix3d ry;
  ry << std::cos(pitch), 0.0, std::sin(pitch), 0.0, 1.0, 0.0, -std::sin(pitch), 0.0,
      std::cos(pitch);
  Eigen::Matrix3d rx;
  rx << 1.0, 0.0, 0.0, 0.0, std::cos(roll), -std::sin(roll), 0.0, std::sin(roll), std::cos(roll);
  return rz * ry * rx;
}

namespace {

Surface make_surface(SurfaceKind kind, int axis, double offset, double lo0, double hi0, double lo1,
                     double hi1) {
  Surface s;
  s.kind = kind;
  s.axis = static_cast<std::uint8_t>(axis);
  s.offset_m = offset;
  s.lo_m[0] = lo0;
  s.hi_m[0] = hi0;
  s.lo_m[1] = lo1;
  s.hi_m[1] = hi1;
  return s;
}

// The wall with windows: cut into columns at every hole's sides, each column into the pieces
// between the holes that span it (holes do not overlap, so a column lies inside or beside each).
void add_front_wall_with_windows(const SceneSpec& scene, std::vector<Surface>& out) {
  const double half = 0.5 * scene.wall_width_m;
  const double h = scene.room_height_m;
  const std::vector<detail::RectYZ> holes = detail::wall_holes(scene);
  std::vector<double> ys = {-half, half};
  for (const detail::RectYZ& r : holes) {
    ys.push_back(r.y0);
    ys.push_back(r.y1);
  }
  std::sort(ys.begin(), ys.end());
  ys.erase(std::unique(ys.begin(), ys.end()), ys.end());
  for (std::size_t i = 0; i + 1 < ys.size(); ++i) {
    const double y0 = ys[i], y1 = ys[i + 1];
    std::vector<std::pair<double, double>> cuts;  // the holes' z spans over this column
    for (const detail::RectYZ& r : holes) {
      if (r.y0 <= y0 && r.y1 >= y1) cuts.emplace_back(r.z0, r.z1);
    }
    std::sort(cuts.begin(), cuts.end());
    double z = 0.0;
    for (const auto& c : cuts) {
      if (c.first > z) out.push_back(make_surface(SurfaceKind::kFrontWall, 0, scene.wall_x_m, y0, y1, z, c.first));
      z = std::max(z, c.second);
    }
    if (h > z) out.push_back(make_surface(SurfaceKind::kFrontWall, 0, scene.wall_x_m, y0, y1, z, h));
  }
}

// What the windows look out on: one plane behind the wall, wide enough for any ray through them.
void add_window_back(const SceneSpec& scene, std::vector<Surface>& out) {
  if (scene.windows.empty() || !(scene.window_back_depth_m > 0.0)) return;
  const double reach = 0.5 * scene.wall_width_m + 1000.0;
  out.push_back(make_surface(SurfaceKind::kBackRoom, 0, scene.wall_x_m + scene.window_back_depth_m,
                             -reach, reach, -1000.0, scene.room_height_m + 1000.0));
}

// Axis 0 surfaces span (y, z); axis 1 span (z, x); axis 2 span (x, y).
void add_front_wall(const SceneSpec& scene, std::vector<Surface>& out) {
  if (!scene.windows.empty()) {
    add_front_wall_with_windows(scene, out);
    return;
  }
  const double half = 0.5 * scene.wall_width_m;
  const double h = scene.room_height_m;
  const double x = scene.wall_x_m;
  detail::RectYZ hole;
  if (!detail::door_hole(scene, &hole)) {
    out.push_back(make_surface(SurfaceKind::kFrontWall, 0, x, -half, half, 0.0, h));
    return;
  }
  out.push_back(make_surface(SurfaceKind::kFrontWall, 0, x, -half, hole.y0, 0.0, h));
  out.push_back(make_surface(SurfaceKind::kFrontWall, 0, x, hole.y1, half, 0.0, h));
  out.push_back(make_surface(SurfaceKind::kFrontWall, 0, x, hole.y0, hole.y1, hole.z1, h));
}

void add_door(const SceneSpec& scene, std::vector<Surface>& out) {
  const DoorSpec& d = scene.door;
  const double x = scene.wall_x_m;
  const detail::RectYZ leaf = detail::door_rect(scene);
  detail::RectYZ hole;
  if (!detail::door_hole(scene, &hole)) return;
  if (d.kind == DoorKind::kLeafRecessed || d.kind == DoorKind::kLeafFlush) {
    const double xl = x + d.leaf_offset_m;
    out.push_back(make_surface(SurfaceKind::kDoorLeaf, 0, xl, leaf.y0, leaf.y1, 0.0, leaf.z1));
  }
  if (d.kind == DoorKind::kLeafRecessed) {
    const double xl = x + d.leaf_offset_m;
    out.push_back(make_surface(SurfaceKind::kFloor, 2, 0.0, x, xl, hole.y0, hole.y1));
    if (d.reveal_surfaces) {
      out.push_back(make_surface(SurfaceKind::kReveal, 1, hole.y0, 0.0, hole.z1, x, xl));
      out.push_back(make_surface(SurfaceKind::kReveal, 1, hole.y1, 0.0, hole.z1, x, xl));
      out.push_back(make_surface(SurfaceKind::kReveal, 2, hole.z1, x, xl, hole.y0, hole.y1));
    }
    return;
  }
  if (scene.back_room_depth_m <= 0.0) return;
  const double half = 0.5 * scene.wall_width_m;
  const double bw = std::max(scene.back_room_width_m, hole.y1 - hole.y0);
  const double by0 = std::max(-half, d.center_y_m - 0.5 * bw);
  const double by1 = std::min(half, d.center_y_m + 0.5 * bw);
  const double xb = x + scene.back_room_depth_m;
  const double h = scene.room_height_m;
  out.push_back(make_surface(SurfaceKind::kBackRoom, 0, xb, by0, by1, 0.0, h));
  out.push_back(make_surface(SurfaceKind::kBackRoom, 2, 0.0, x, xb, by0, by1));
  out.push_back(make_surface(SurfaceKind::kBackRoom, 2, h, x, xb, by0, by1));
  out.push_back(make_surface(SurfaceKind::kBackRoom, 1, by0, 0.0, h, x, xb));
  out.push_back(make_surface(SurfaceKind::kBackRoom, 1, by1, 0.0, h, x, xb));
}

void add_box(const Box& b, std::vector<Surface>& out) {
  const Eigen::Vector3d& lo = b.min_m;
  const Eigen::Vector3d& hi = b.max_m;
  for (double x : {lo.x(), hi.x()}) {
    out.push_back(make_surface(SurfaceKind::kOccluder, 0, x, lo.y(), hi.y(), lo.z(), hi.z()));
  }
  for (double y : {lo.y(), hi.y()}) {
    out.push_back(make_surface(SurfaceKind::kOccluder, 1, y, lo.z(), hi.z(), lo.x(), hi.x()));
  }
  for (double z : {lo.z(), hi.z()}) {
    out.push_back(make_surface(SurfaceKind::kOccluder, 2, z, lo.x(), hi.x(), lo.y(), hi.y()));
  }
}

}  // namespace

Status build_surfaces(const SceneSpec& scene, std::vector<Surface>& out) {
  out.clear();
  LEVELSCAN_TRY(validate(scene));
  const double half = 0.5 * scene.wall_width_m;
  const double h = scene.room_height_m;
  const double x0 = scene.back_x_m;
  const double x1 = scene.wall_x_m;
  add_front_wall(scene, out);
  add_door(scene, out);
  add_window_back(scene, out);
  if (scene.floor) out.push_back(make_surface(SurfaceKind::kFloor, 2, 0.0, x0, x1, -half, half));
  if (scene.ceiling) out.push_back(make_surface(SurfaceKind::kCeiling, 2, h, x0, x1, -half, half));
  if (scene.side_walls) {
    out.push_back(make_surface(SurfaceKind::kSideWall, 1, -half, 0.0, h, x0, x1));
    out.push_back(make_surface(SurfaceKind::kSideWall, 1, half, 0.0, h, x0, x1));
  }
  for (const Box& b : scene.occluders) add_box(b, out);
  return Status::kOk;
}

}  // namespace levelscan::sim
