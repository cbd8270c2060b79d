// Ground truth: the visible areas of the wall and of the door, from the geometry alone.
//
// Method. A surface of interest lies in a plane x = X (wall, leaf). On one row z of that plane the
// visible part is a list of y intervals, built exactly:
//   the rectangle [y0, y1]                          (for a leaf: cut to the hole as seen through
//                                                    the wall plane, i.e. the hole projected from
//                                                    the sensor onto the leaf plane)
//   minus the wall's hole                           (wall only)
//   intersected with the field of view              (each pan limit crosses the row where a linear
//                                                    function of y vanishes, each tilt limit where a
//                                                    quadratic does; between those crossings the
//                                                    FOV test is constant, so one atan2 test at each
//                                                    piece's midpoint decides it. A pinhole's FOV
//                                                    is a pyramid of four planes: each crosses the
//                                                    row where a linear function vanishes, as does
//                                                    the camera's plane x = 0, behind which y/x
//                                                    flips)
//   minus each box's shadow                         (the central projection of a convex box from the
//                                                    sensor is the convex hull of its 8 projected
//                                                    corners; a row cuts it in one interval)
// The area is the integral of the row length L(z). Between breakpoints (rectangle and hole edges,
// shadow vertices, crossings of shadow edges with each other and with the vertical edges) L(z) is
// linear when the FOV does not cut the surface, so the 2-point Gauss rule is exact. FOV boundaries
// are smooth curves: slices of max_slice_m, bisected adaptively where L(z) is not smooth (a
// boundary tangent to a row), keep the error near 1e-7 m^2. A pinhole's FOV boundaries are lines:
// their crossings with every other edge and each other are breakpoints too, so L(z) is linear
// between breakpoints and the rule exact (a horizontal one, which makes L(z) jump, included).
#include <algorithm>
#include <cmath>

#include "levelscan/sim/scene.hpp"
#include "scene_internal.hpp"
#include "splitmix.hpp"

namespace levelscan::sim {

namespace {

using detail::RectYZ;

struct Interval {
  double a;
  double b;
};
using Intervals = std::vector<Interval>;

struct Point2 {
  double y;
  double z;
};
using Polygon = std::vector<Point2>;

double cross(const Point2& o, const Point2& a, const Point2& b) {
  return (a.y - o.y) * (b.z - o.z) - (a.z - o.z) * (b.y - o.y);
}

// Andrew's monotone chain; counter-clockwise, no repeated points.
Polygon convex_hull(std::vector<Point2> pts) {
  std::sort(pts.begin(), pts.end(), [](const Point2& p, const Point2& q) {
    return p.y < q.y || (p.y == q.y && p.z < q.z);
  });
  if (pts.size() < 3) return pts;
  Polygon hull(2 * pts.size());
  std::size_t k = 0;
  for (const Point2& p : pts) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p) <= 0.0) --k;
    hull[k++] = p;
  }
  const std::size_t lower = k + 1;
  for (std::size_t i = pts.size() - 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 2], hull[k - 1], pts[i]) <= 0.0) --k;
    hull[k++] = pts[i];
  }
  hull.resize(k - 1);
  return hull;
}

// The shadow a box casts from the sensor onto the plane x = plane_x (box wholly between them).
Polygon box_shadow(const Box& b, const Eigen::Vector3d& s, double plane_x) {
  std::vector<Point2> pts;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1) ? b.max_m.x() : b.min_m.x(), (i & 2) ? b.max_m.y() : b.min_m.y(),
                            (i & 4) ? b.max_m.z() : b.min_m.z());
    const double f = (plane_x - s.x()) / (c.x() - s.x());
    pts.push_back(Point2{s.y() + (c.y() - s.y()) * f, s.z() + (c.z() - s.z()) * f});
  }
  return convex_hull(std::move(pts));
}

bool polygon_row(const Polygon& poly, double z, Interval* out) {
  double lo = 0.0;
  double hi = 0.0;
  bool any = false;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % poly.size()];
    if ((p.z < z) == (q.z < z)) continue;
    const double y = p.y + (q.y - p.y) * (z - p.z) / (q.z - p.z);
    lo = any ? std::min(lo, y) : y;
    hi = any ? std::max(hi, y) : y;
    any = true;
  }
  if (any && hi > lo) *out = Interval{lo, hi};
  return any && hi > lo;
}

void subtract(Intervals& set, const Interval& cut, Intervals& scratch) {
  scratch.clear();
  for (const Interval& iv : set) {
    if (cut.b <= iv.a || cut.a >= iv.b) {
      scratch.push_back(iv);
      continue;
    }
    if (cut.a > iv.a) scratch.push_back(Interval{iv.a, cut.a});
    if (cut.b < iv.b) scratch.push_back(Interval{cut.b, iv.b});
  }
  set.swap(scratch);
}

void intersect(Intervals& set, const Intervals& other, Intervals& scratch) {
  scratch.clear();
  std::size_t i = 0;
  std::size_t j = 0;
  while (i < set.size() && j < other.size()) {
    const double a = std::max(set[i].a, other[j].a);
    const double b = std::min(set[i].b, other[j].b);
    if (b > a) scratch.push_back(Interval{a, b});
    if (set[i].b < other[j].b) {
      ++i;
    } else {
      ++j;
    }
  }
  set.swap(scratch);
}

// One plane's visibility problem.
// The line ny y + nz z = c in a plane x = const.
struct LineYZ {
  double ny;
  double nz;
  double c;
};

struct PlaneJob {
  double x = 0.0;
  RectYZ rect;
  /// Cut from the rectangle (the wall's: the door's hole, then the windows).
  std::vector<RectYZ> holes;
  std::vector<Polygon> shadows;
  /// A pinhole's field of view in this plane: its side planes' and the camera plane's lines.
  std::vector<LineYZ> fov_lines;
};

class RowSolver {
 public:
  explicit RowSolver(const ScannerSpec& scanner)
      : fov_(scanner), rt_(room_from_sensor(scanner).transpose()), s_(scanner.position_m) {
    b_ = rt_.col(1);
    tan_pan_[0] = fov_.tan_pan_min;
    tan_pan_[1] = fov_.tan_pan_max;
    tan_tilt_[0] = fov_.tan_tilt_min;
    tan_tilt_[1] = fov_.tan_tilt_max;
    for (int i = 0; i < 2; ++i) {
      const double p = i == 0 ? fov_.pan_min : fov_.pan_max;
      cos_pan_[i] = std::cos(p);
      sin_pan_[i] = std::sin(p);
      const double k = std::tan(i == 0 ? fov_.tilt_min : fov_.tilt_max);
      tan2_tilt_[i] = k * k;
    }
  }

  // The y intervals of row z in plane x, within [ya, yb], that the field of view covers.
  void fov_intervals(double x, double z, double ya, double yb, Intervals& out,
                     std::vector<double>& cuts) const {
    out.clear();
    cuts.clear();
    const Eigen::Vector3d a = rt_ * (Eigen::Vector3d(x, 0.0, z) - s_);
    const Eigen::Vector3d& b = b_;
    cuts.push_back(ya);
    cuts.push_back(yb);
    auto add = [&](double y) {
      if (y > ya && y < yb) cuts.push_back(y);
    };
    if (fov_.pinhole) {
      pinhole_cuts(a, add);
    } else {
      pan_tilt_cuts(a, add);
    }
    std::sort(cuts.begin(), cuts.end());
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      const double lo = cuts[i];
      const double hi = cuts[i + 1];
      if (!(hi > lo)) continue;
      if (!fov_.contains(a + 0.5 * (lo + hi) * b)) continue;
      if (!out.empty() && out.back().b == lo) {
        out.back().b = hi;
      } else {
        out.push_back(Interval{lo, hi});
      }
    }
  }

 private:
  // Where the row a + y b (sensor frame) crosses the pan/tilt limits.
  template <typename Add>
  void pan_tilt_cuts(const Eigen::Vector3d& a, Add&& add) const {
    const Eigen::Vector3d& b = b_;
    for (int i = 0; i < 2; ++i) {
      const double den = cos_pan_[i] * b.y() - sin_pan_[i] * b.x();
      if (den != 0.0) add(-(cos_pan_[i] * a.y() - sin_pan_[i] * a.x()) / den);
    }
    if (b.y() != 0.0) add(-a.y() / b.y());  // atan2's branch cut
    for (int i = 0; i < 2; ++i) {
      const double k2 = tan2_tilt_[i];
      const double qa = b.z() * b.z() - k2 * (b.x() * b.x() + b.y() * b.y());
      const double qb = 2.0 * (a.z() * b.z() - k2 * (a.x() * b.x() + a.y() * b.y()));
      const double qc = a.z() * a.z() - k2 * (a.x() * a.x() + a.y() * a.y());
      if (qa != 0.0) {
        add(-qb / (2.0 * qa));  // a double root may be lost to rounding: keep the vertex too
        const double disc = qb * qb - 4.0 * qa * qc;
        if (disc >= 0.0) {
          const double q = -0.5 * (qb + std::copysign(std::sqrt(disc), qb));
          add(q / qa);
          if (q != 0.0) add(qc / q);
        }
      } else if (qb != 0.0) {
        add(-qc / qb);
      }
    }
  }

  // Where the row crosses the pinhole's side planes y = k x, z = k x and the plane x = 0.
  template <typename Add>
  void pinhole_cuts(const Eigen::Vector3d& a, Add&& add) const {
    const Eigen::Vector3d& b = b_;
    auto root = [&](double c0, double c1) {
      if (c1 != 0.0) add(-c0 / c1);
    };
    root(a.x(), b.x());
    for (int i = 0; i < 2; ++i) {
      root(a.y() - tan_pan_[i] * a.x(), b.y() - tan_pan_[i] * b.x());
      root(a.z() - tan_tilt_[i] * a.x(), b.z() - tan_tilt_[i] * b.x());
    }
  }

  detail::FieldOfView fov_;
  Eigen::Matrix3d rt_;
  Eigen::Vector3d s_;
  Eigen::Vector3d b_;
  double cos_pan_[2] = {0.0, 0.0};
  double sin_pan_[2] = {0.0, 0.0};
  double tan2_tilt_[2] = {0.0, 0.0};
  double tan_pan_[2] = {0.0, 0.0};
  double tan_tilt_[2] = {0.0, 0.0};
};

struct RowScratch {
  Intervals set;
  Intervals fov;
  Intervals tmp;
  std::vector<double> cuts;
  /// How the FOV met the last row: kFovFull, kFovEmpty or kFovPartial.
  int fov_state = 0;
};

constexpr int kFovFull = 0;
constexpr int kFovEmpty = 1;
constexpr int kFovPartial = 2;

double row_length(const PlaneJob& job, const RowSolver& solver, double z, RowScratch& w) {
  w.set.clear();
  w.set.push_back(Interval{job.rect.y0, job.rect.y1});
  for (const RectYZ& hole : job.holes) {
    if (z > hole.z0 && z < hole.z1) subtract(w.set, Interval{hole.y0, hole.y1}, w.tmp);
  }
  solver.fov_intervals(job.x, z, job.rect.y0, job.rect.y1, w.fov, w.cuts);
  if (w.fov.empty()) {
    w.fov_state = kFovEmpty;
  } else if (w.fov.size() == 1 && w.fov[0].a == job.rect.y0 && w.fov[0].b == job.rect.y1) {
    w.fov_state = kFovFull;
  } else {
    w.fov_state = kFovPartial;
  }
  if (w.set.empty()) return 0.0;
  intersect(w.set, w.fov, w.tmp);
  for (const Polygon& poly : job.shadows) {
    Interval iv{0.0, 0.0};
    if (polygon_row(poly, z, &iv)) subtract(w.set, iv, w.tmp);
  }
  double length = 0.0;
  for (const Interval& iv : w.set) length += iv.b - iv.a;
  return length;
}

// Heights where L(z) may have a kink or jump: edges, shadow vertices, edge crossings (with a
// pinhole's field-of-view lines too).
std::vector<double> breakpoints(const PlaneJob& job) {
  std::vector<double> zs = {job.rect.z0, job.rect.z1};
  std::vector<double> lines = {job.rect.y0, job.rect.y1};
  for (const RectYZ& hole : job.holes) {
    zs.push_back(hole.z0);
    zs.push_back(hole.z1);
    lines.push_back(hole.y0);
    lines.push_back(hole.y1);
  }
  for (std::size_t pi = 0; pi < job.shadows.size(); ++pi) {
    const Polygon& poly = job.shadows[pi];
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Point2& p = poly[i];
      const Point2& q = poly[(i + 1) % poly.size()];
      zs.push_back(p.z);
      for (double y : lines) {
        if ((p.y < y) != (q.y < y)) zs.push_back(p.z + (q.z - p.z) * (y - p.y) / (q.y - p.y));
      }
      for (std::size_t pj = pi + 1; pj < job.shadows.size(); ++pj) {
        const Polygon& other = job.shadows[pj];
        for (std::size_t j = 0; j < other.size(); ++j) {
          const Point2& r = other[j];
          const Point2& t = other[(j + 1) % other.size()];
          const double den = (q.y - p.y) * (t.z - r.z) - (q.z - p.z) * (t.y - r.y);
          if (den == 0.0) continue;
          const double u = ((r.y - p.y) * (t.z - r.z) - (r.z - p.z) * (t.y - r.y)) / den;
          const double v = ((r.y - p.y) * (q.z - p.z) - (r.z - p.z) * (q.y - p.y)) / den;
          if (u > 0.0 && u < 1.0 && v > 0.0 && v < 1.0) zs.push_back(p.z + u * (q.z - p.z));
        }
      }
    }
  }
  for (std::size_t i = 0; i < job.fov_lines.size(); ++i) {
    const LineYZ& f = job.fov_lines[i];
    if (f.nz != 0.0) {
      for (double y : lines) zs.push_back((f.c - f.ny * y) / f.nz);
    }
    for (std::size_t j = i + 1; j < job.fov_lines.size(); ++j) {
      const LineYZ& g = job.fov_lines[j];
      const double det = f.ny * g.nz - g.ny * f.nz;
      if (det != 0.0) zs.push_back((f.ny * g.c - g.ny * f.c) / det);
    }
    for (const Polygon& poly : job.shadows) {
      for (std::size_t k = 0; k < poly.size(); ++k) {
        const Point2& p = poly[k];
        const Point2& q = poly[(k + 1) % poly.size()];
        const double den = f.ny * (q.y - p.y) + f.nz * (q.z - p.z);
        if (den == 0.0) continue;
        const double t = (f.c - f.ny * p.y - f.nz * p.z) / den;
        if (t > 0.0 && t < 1.0) zs.push_back(p.z + t * (q.z - p.z));
      }
    }
  }
  std::vector<double> inside;
  for (double z : zs) {
    if (z >= job.rect.z0 && z <= job.rect.z1) inside.push_back(z);
  }
  std::sort(inside.begin(), inside.end());
  inside.erase(std::unique(inside.begin(), inside.end()), inside.end());
  return inside;
}

// 2-point Gauss on [a, b]; *uniform tells whether the FOV met both rows the same way without
// cutting them (full or empty).
double gauss2(const PlaneJob& job, const RowSolver& solver, double a, double b, RowScratch& w,
              int* state = nullptr) {
  const double g = 0.5 / std::sqrt(3.0);
  const double h = b - a;
  const double mid = a + 0.5 * h;
  const double lo = row_length(job, solver, mid - g * h, w);
  const int lo_state = w.fov_state;
  const double hi = row_length(job, solver, mid + g * h, w);
  if (state != nullptr) *state = lo_state == w.fov_state ? lo_state : kFovPartial;
  return 0.5 * h * (lo + hi);
}

// The FOV state of the row at z (its length is not needed).
int fov_state_at(const PlaneJob& job, const RowSolver& solver, double z, RowScratch& w) {
  (void)row_length(job, solver, z, w);
  return w.fov_state;
}

// Adaptive bisection: where the FOV boundary is tangent to a row, L(z) behaves like sqrt(z - z0)
// and a fixed rule converges slowly; bisect until the halves agree with the whole.
double integrate_slice(const PlaneJob& job, const RowSolver& solver, double a, double b,
                       double whole, double tol, int depth, RowScratch& w) {
  const double m = 0.5 * (a + b);
  const double left = gauss2(job, solver, a, m, w);
  const double right = gauss2(job, solver, m, b, w);
  const double halves = left + right;
  if (depth >= 24 || std::fabs(halves - whole) <= tol) return halves;
  return integrate_slice(job, solver, a, m, left, 0.5 * tol, depth + 1, w) +
         integrate_slice(job, solver, m, b, right, 0.5 * tol, depth + 1, w);
}

double integrate(const PlaneJob& job, const RowSolver& solver, double max_slice) {
  if (!(job.rect.y1 > job.rect.y0) || !(job.rect.z1 > job.rect.z0)) return 0.0;
  const std::vector<double> zs = breakpoints(job);
  RowScratch w;
  // Per-slice tolerance: about 1e-7 m^2 summed over a 3 m tall surface at the default slice.
  const double tol_per_m = 1e-7 / 3.0;
  // Between breakpoints, where the FOV covers (or misses) the whole of the slice's edge rows and
  // both Gauss rows, L(z) is linear and the 2-point rule is exact: no bisection needed. A FOV
  // boundary inside the slice makes at least one of those rows partial.
  double area = 0.0;
  for (std::size_t i = 0; i + 1 < zs.size(); ++i) {
    const double span = zs[i + 1] - zs[i];
    if (!(span > 0.0)) continue;
    const double n = std::max(1.0, std::ceil(span / max_slice));
    const double h = span / n;
    const auto slices = static_cast<std::size_t>(n);
    int edge_state = fov_state_at(job, solver, zs[i], w);
    for (std::size_t k = 0; k < slices; ++k) {
      const double a = zs[i] + static_cast<double>(k) * h;
      const double b = (k + 1 == slices) ? zs[i + 1] : a + h;
      int inner_state = kFovPartial;
      const double whole = gauss2(job, solver, a, b, w, &inner_state);
      const int top_state = fov_state_at(job, solver, b, w);
      const bool smooth =
          inner_state != kFovPartial && inner_state == edge_state && inner_state == top_state;
      edge_state = top_state;
      area += smooth ? whole : integrate_slice(job, solver, a, b, whole, tol_per_m * h, 0, w);
    }
  }
  return area;
}

RectYZ wall_rect(const SceneSpec& scene) {
  const double half = 0.5 * scene.wall_width_m;
  return RectYZ{-half, half, 0.0, scene.room_height_m};
}

// The hole as seen from the sensor, projected onto the plane x = plane_x behind the wall.
RectYZ project_hole(const RectYZ& hole, const Eigen::Vector3d& s, double wall_x, double plane_x) {
  const double f = (plane_x - s.x()) / (wall_x - s.x());
  return RectYZ{s.y() + (hole.y0 - s.y()) * f, s.y() + (hole.y1 - s.y()) * f,
                s.z() + (hole.z0 - s.z()) * f, s.z() + (hole.z1 - s.z()) * f};
}

RectYZ intersection(const RectYZ& a, const RectYZ& b) {
  RectYZ r{std::max(a.y0, b.y0), std::min(a.y1, b.y1), std::max(a.z0, b.z0), std::min(a.z1, b.z1)};
  if (r.y1 < r.y0) r.y1 = r.y0;
  if (r.z1 < r.z0) r.z1 = r.z0;
  return r;
}

void fill_geometry(const SceneSpec& scene, const ScannerSpec& scanner, SceneTruth& t) {
  t = SceneTruth{};
  const Eigen::Matrix3d rt = room_from_sensor(scanner).transpose();
  const Eigen::Vector3d& s = scanner.position_m;
  t.door_kind = scene.door.kind;
  t.wall_distance_m = scene.wall_x_m - s.x();
  t.wall_normal_sensor = rt * Eigen::Vector3d::UnitX();
  t.wall_full_area_m2 = wall_rect(scene).area();
  RectYZ hole;
  if (detail::door_hole(scene, &hole)) {
    const RectYZ door = detail::door_rect(scene);
    t.wall_full_area_m2 -= hole.area();
    t.door_width_m = scene.door.width_m;
    t.door_height_m = scene.door.height_m;
    t.door_full_area_m2 = door.area();
    t.door_distance_m = detail::door_plane_x(scene) - s.x();
    t.door_center_room_m =
        Eigen::Vector3d(detail::door_plane_x(scene), scene.door.center_y_m, 0.5 * door.z1);
    t.door_center_sensor_m = rt * (t.door_center_room_m - s);
  }
  for (const WindowSpec& w : scene.windows) t.window_area_m2 += detail::window_rect(w).area();
  t.wall_full_area_m2 -= t.window_area_m2;
  const detail::RayGrid grid = detail::ray_grid(scene, scanner);
  t.columns = grid.columns;
  t.rows = grid.rows;
  t.rays = grid.columns * grid.rows;
  const bool pinhole = scanner.projection == Projection::kPinhole;
  t.pan_step_deg = (pinhole ? std::atan(grid.pan_step) : grid.pan_step) / detail::kDegToRad;
  t.tilt_step_deg = (pinhole ? std::atan(grid.tilt_step) : grid.tilt_step) / detail::kDegToRad;
}

// A pinhole's field of view meets the plane x = plane_x in lines: L(z) kinks where they cross
// the other edges, and jumps where one is horizontal (no roll, no yaw), so their crossings become
// breakpoints and the Gauss rule stays exact between them.
std::vector<LineYZ> pinhole_lines(const ScannerSpec& scanner, double plane_x) {
  if (scanner.projection != Projection::kPinhole) return {};
  const detail::FieldOfView fov(scanner);
  const Eigen::Matrix3d r = room_from_sensor(scanner);
  const Eigen::Vector3d& s = scanner.position_m;
  // Sensor-frame normals of y = k x, z = k x and x = 0.
  const Eigen::Vector3d normals[5] = {{-fov.tan_pan_min, 1.0, 0.0},
                                      {-fov.tan_pan_max, 1.0, 0.0},
                                      {-fov.tan_tilt_min, 0.0, 1.0},
                                      {-fov.tan_tilt_max, 0.0, 1.0},
                                      {1.0, 0.0, 0.0}};
  std::vector<LineYZ> out;
  for (const Eigen::Vector3d& ns : normals) {
    const Eigen::Vector3d n = r * ns;  // n . (p - s) = 0 with p = (plane_x, y, z)
    out.push_back(LineYZ{n.y(), n.z(), n.y() * s.y() + n.z() * s.z() - n.x() * (plane_x - s.x())});
  }
  return out;
}

// The two jobs (wall; door when there is one) for a validated scene.
void plane_jobs(const SceneSpec& scene, const ScannerSpec& scanner, PlaneJob* wall,
                PlaneJob* door, bool* has_door) {
  const Eigen::Vector3d& s = scanner.position_m;
  wall->x = scene.wall_x_m;
  wall->fov_lines = pinhole_lines(scanner, wall->x);
  wall->rect = wall_rect(scene);
  RectYZ hole;
  *has_door = detail::door_hole(scene, &hole);
  wall->holes = detail::wall_holes(scene);
  for (const Box& b : scene.occluders) wall->shadows.push_back(box_shadow(b, s, wall->x));
  if (!*has_door) return;
  door->x = detail::door_plane_x(scene);
  door->fov_lines = pinhole_lines(scanner, door->x);
  if (scene.door.kind == DoorKind::kOpening) {
    door->rect = hole;
  } else {
    door->rect = intersection(detail::door_rect(scene),
                              project_hole(hole, s, scene.wall_x_m, door->x));
  }
  for (const Box& b : scene.occluders) door->shadows.push_back(box_shadow(b, s, door->x));
}

}  // namespace

namespace detail {

bool shadow_overlaps(const Box& box, const Eigen::Vector3d& s, double plane_x,
                     const RectYZ& rect) {
  const Polygon poly = box_shadow(box, s, plane_x);
  double y0 = poly[0].y;
  double y1 = y0;
  double z0 = poly[0].z;
  double z1 = z0;
  for (const Point2& p : poly) {
    y0 = std::min(y0, p.y);
    y1 = std::max(y1, p.y);
    z0 = std::min(z0, p.z);
    z1 = std::max(z1, p.z);
  }
  if (y1 <= rect.y0 || y0 >= rect.y1 || z1 <= rect.z0 || z0 >= rect.z1) return false;
  // Separating axis: an edge of the (counter-clockwise) hull with every rectangle corner outside.
  const Point2 corners[4] = {{rect.y0, rect.z0}, {rect.y1, rect.z0}, {rect.y1, rect.z1},
                             {rect.y0, rect.z1}};
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point2& p = poly[i];
    const Point2& q = poly[(i + 1) % poly.size()];
    bool all_outside = true;
    for (const Point2& c : corners) all_outside = all_outside && cross(p, q, c) <= 0.0;
    if (all_outside) return false;
  }
  return true;
}

}  // namespace detail

Status compute_truth(const SceneSpec& scene, const ScannerSpec& scanner, SceneTruth& truth_out,
                     double max_slice_m) {
  truth_out = SceneTruth{};
  if (!(max_slice_m > 1e-6) || !(max_slice_m <= 1.0)) return Status::kInvalidArgument;
  LEVELSCAN_TRY(validate(scene, scanner));
  fill_geometry(scene, scanner, truth_out);
  PlaneJob wall;
  PlaneJob door;
  bool has_door = false;
  plane_jobs(scene, scanner, &wall, &door, &has_door);
  const RowSolver solver(scanner);
  truth_out.wall_visible_area_m2 = integrate(wall, solver, max_slice_m);
  if (has_door) truth_out.door_visible_area_m2 = integrate(door, solver, max_slice_m);
  return Status::kOk;
}

namespace {

// Stratified sum over rect in plane x: one sample per cell, jittered inside it (a fixed
// splitmix64 stream, so the estimate is deterministic but unbiased: a straight edge along the cell
// grid would otherwise err by the same fraction of a cell all along it). A sample counts when
// `on_surface` holds and the segment back to the sensor is inside the FOV and meets no surface
// before it reaches the sample.
template <typename OnSurface>
double area_by_rays(const std::vector<Surface>& surfaces, const ScannerSpec& scanner, double x,
                    const RectYZ& rect, double cell, OnSurface on_surface) {
  const detail::FieldOfView fov(scanner);
  const Eigen::Matrix3d rt = room_from_sensor(scanner).transpose();
  const Eigen::Vector3d& s = scanner.position_m;
  const double ny = std::max(1.0, std::ceil((rect.y1 - rect.y0) / cell));
  const double nz = std::max(1.0, std::ceil((rect.z1 - rect.z0) / cell));
  const double cy = (rect.y1 - rect.y0) / ny;
  const double cz = (rect.z1 - rect.z0) / nz;
  detail::SplitMix64 jitter(0x6a09e667f3bcc909ULL);
  const auto rows = static_cast<std::size_t>(nz);
  const auto cols = static_cast<std::size_t>(ny);
  std::size_t visible = 0;
  for (std::size_t j = 0; j < rows; ++j) {
    for (std::size_t i = 0; i < cols; ++i) {
      const double y = rect.y0 + (static_cast<double>(i) + jitter.uniform(0.0, 1.0)) * cy;
      const double z = rect.z0 + (static_cast<double>(j) + jitter.uniform(0.0, 1.0)) * cz;
      if (!on_surface(y, z)) continue;
      const Eigen::Vector3d d = Eigen::Vector3d(x, y, z) - s;
      if (!fov.contains(rt * d)) continue;
      if (detail::first_hit(surfaces, s, d, 0.0, 1.0 - 1e-9, nullptr) >= 0.0) continue;
      ++visible;
    }
  }
  return static_cast<double>(visible) * cy * cz;
}

}  // namespace

Status compute_truth_by_rays(const SceneSpec& scene, const ScannerSpec& scanner,
                             SceneTruth& truth_out, double cell_m) {
  truth_out = SceneTruth{};
  if (!(cell_m > 1e-4) || !(cell_m <= 1.0)) return Status::kInvalidArgument;
  LEVELSCAN_TRY(validate(scene, scanner));
  fill_geometry(scene, scanner, truth_out);
  std::vector<Surface> surfaces;
  LEVELSCAN_TRY(build_surfaces(scene, surfaces));
  RectYZ hole;
  const bool has_hole = detail::door_hole(scene, &hole);
  const std::vector<RectYZ> holes = detail::wall_holes(scene);
  truth_out.wall_visible_area_m2 =
      area_by_rays(surfaces, scanner, scene.wall_x_m, wall_rect(scene), cell_m, [&](double y, double z) {
        for (const RectYZ& r : holes) {
          if (r.contains(y, z)) return false;
        }
        return true;
      });
  if (!has_hole) return Status::kOk;
  const RectYZ door = scene.door.kind == DoorKind::kOpening ? hole : detail::door_rect(scene);
  truth_out.door_visible_area_m2 =
      area_by_rays(surfaces, scanner, detail::door_plane_x(scene), door, cell_m,
                   [](double, double) { return true; });
  return Status::kOk;
}

}  // namespace levelscan::sim
