// Drawing varied rooms and scanners from a seed, and fitting the field of view to the wall.
#include <algorithm>
#include <cmath>

#include "levelscan/sim/scene.hpp"
#include "scene_internal.hpp"
#include "splitmix.hpp"

namespace levelscan::sim {

ScannerSpec fit_fov_to_wall(const SceneSpec& scene, ScannerSpec scanner, double margin_deg) {
  const Eigen::Matrix3d rt = room_from_sensor(scanner).transpose();
  const Eigen::Vector3d& s = scanner.position_m;
  const double half = 0.5 * scene.wall_width_m;
  const double h = scene.room_height_m;
  const Eigen::Vector3d corners[4] = {{scene.wall_x_m, -half, 0.0},
                                      {scene.wall_x_m, half, 0.0},
                                      {scene.wall_x_m, half, h},
                                      {scene.wall_x_m, -half, h}};
  double pan_lo = 1e9;
  double pan_hi = -1e9;
  double tilt_lo = 1e9;
  double tilt_hi = -1e9;
  const bool pinhole = scanner.projection == Projection::kPinhole;
  constexpr int kSamples = 128;
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector3d& a = corners[e];
    const Eigen::Vector3d& b = corners[(e + 1) % 4];
    for (int i = 0; i <= kSamples; ++i) {
      const Eigen::Vector3d q = a + (b - a) * (static_cast<double>(i) / kSamples);
      const Eigen::Vector3d v = rt * (q - s);
      const double pan = std::atan2(v.y(), v.x()) / detail::kDegToRad;
      // A pinhole's image edges are planes: the tilt that bounds the outline is atan(z/x).
      const double tilt = (pinhole ? std::atan2(v.z(), v.x())
                                   : std::atan2(v.z(), std::hypot(v.x(), v.y()))) /
                          detail::kDegToRad;
      pan_lo = std::min(pan_lo, pan);
      pan_hi = std::max(pan_hi, pan);
      tilt_lo = std::min(tilt_lo, tilt);
      tilt_hi = std::max(tilt_hi, tilt);
    }
  }
  scanner.pan_min_deg = std::max(-85.0, pan_lo - margin_deg);
  scanner.pan_max_deg = std::min(85.0, pan_hi + margin_deg);
  scanner.tilt_min_deg = std::max(-85.0, tilt_lo - margin_deg);
  scanner.tilt_max_deg = std::min(85.0, tilt_hi + margin_deg);
  return scanner;
}

namespace {

bool boxes_overlap(const Box& a, const Box& b, double gap) {
  for (int i = 0; i < 3; ++i) {
    if (a.max_m[i] + gap <= b.min_m[i] || b.max_m[i] + gap <= a.min_m[i]) return false;
  }
  return true;
}

void place_occluders(detail::SplitMix64& rng, const RandomSceneOptions& o, RandomScene& r) {
  SceneSpec& sc = r.scene;
  const Eigen::Vector3d& s = r.scanner.position_m;
  const int wanted = rng.uniform_int(std::max(0, o.occluders_min),
                                     std::max(std::max(0, o.occluders_min), o.occluders_max));
  detail::RectYZ hole;
  const bool has_hole = detail::door_hole(sc, &hole);
  constexpr double kDoorClearance = 0.05;
  hole.y0 -= kDoorClearance;
  hole.y1 += kDoorClearance;
  hole.z1 += kDoorClearance;
  const double half = 0.5 * sc.wall_width_m;
  for (int n = 0; n < wanted; ++n) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double width = rng.uniform(0.4, 1.2);
      const double depth = rng.uniform(0.3, 0.8);
      const double height = rng.uniform(0.5, std::min(1.8, sc.room_height_m - 0.2));
      const double x_lo = s.x() + 1.0 + depth;
      const double x_max = rng.uniform(x_lo, std::max(x_lo, sc.wall_x_m - 0.1));
      const double y_c = rng.uniform(-half + 0.5 * width + 0.05, half - 0.5 * width - 0.05);
      Box b;
      b.min_m = Eigen::Vector3d(x_max - depth, y_c - 0.5 * width, 0.0);
      b.max_m = Eigen::Vector3d(x_max, y_c + 0.5 * width, height);
      if (b.max_m.x() > sc.wall_x_m || b.min_m.x() <= s.x() + 0.5) continue;
      bool ok = true;
      for (const Box& other : sc.occluders) ok = ok && !boxes_overlap(b, other, 0.05);
      if (ok && has_hole && !o.occluders_may_shadow_door) {
        ok = !detail::shadow_overlaps(b, s, sc.wall_x_m, hole);
      }
      if (ok) {
        sc.occluders.push_back(b);
        break;
      }
    }
  }
}

// A pinhole's image cut to the camera's widest (or, pinhole_full_image, that whole image).
void fit_to_camera_image(const RandomSceneOptions& o, ScannerSpec& sn) {
  const double pan = std::clamp(o.pinhole_max_pan_deg, 1.0, 85.0);
  const double tilt = std::clamp(o.pinhole_max_tilt_deg, 1.0, 85.0);
  if (o.pinhole_full_image) {
    sn.pan_min_deg = -pan;
    sn.pan_max_deg = pan;
    sn.tilt_min_deg = -tilt;
    sn.tilt_max_deg = tilt;
    return;
  }
  // A wall outside the image on one side: keep a sliver rather than an empty (invalid) range.
  sn.pan_min_deg = std::clamp(sn.pan_min_deg, -pan, pan - 1.0);
  sn.pan_max_deg = std::clamp(sn.pan_max_deg, sn.pan_min_deg + 1.0, pan);
  sn.tilt_min_deg = std::clamp(sn.tilt_min_deg, -tilt, tilt - 1.0);
  sn.tilt_max_deg = std::clamp(sn.tilt_max_deg, sn.tilt_min_deg + 1.0, tilt);
}

// Windows drawn after everything else (a seed's other draws stay put), each tried until it keeps
// clear of the wall's edges, the ceiling, the door's hole and the windows placed before it.
void place_windows(detail::SplitMix64& rng, const RandomSceneOptions& o, SceneSpec& sc) {
  const int lo = std::max(0, o.windows_min);
  const int wanted = rng.uniform_int(lo, std::max(lo, o.windows_max));
  const double outdoors = rng.uniform(0.0, 1.0);
  const double depth = rng.uniform(o.window_back_min_m, std::max(o.window_back_min_m, o.window_back_max_m));
  sc.window_back_depth_m = o.window_back_m.value_or(outdoors < o.window_outdoors_probability ? 0.0 : depth);
  const double clear = std::max(0.0, o.window_clearance_m);
  const double half = 0.5 * sc.wall_width_m;
  for (int n = 0; n < wanted; ++n) {
    for (int attempt = 0; attempt < 200; ++attempt) {
      WindowSpec w;
      w.width_m = rng.uniform(0.6, 1.5);
      w.sill_m = rng.uniform(0.6, 1.2);
      w.height_m = std::min(rng.uniform(0.8, 1.5), sc.room_height_m - clear - w.sill_m);
      const double c_lim = half - clear - 0.5 * w.width_m;
      w.center_y_m = rng.uniform(-c_lim, c_lim);
      if (!(c_lim > 0.0) || !(w.height_m >= 0.05)) continue;
      detail::RectYZ grown = detail::window_rect(w);
      grown.y0 -= clear;
      grown.y1 += clear;
      grown.z0 -= clear;
      grown.z1 += clear;
      bool ok = true;
      for (const detail::RectYZ& r : detail::wall_holes(sc)) {
        ok = ok && !(grown.y0 < r.y1 && r.y0 < grown.y1 && grown.z0 < r.z1 && r.z0 < grown.z1);
      }
      if (ok) {
        sc.windows.push_back(w);
        break;
      }
    }
  }
}

}  // namespace

RandomScene draw_scene(std::uint64_t seed, const RandomSceneOptions& o) {
  detail::SplitMix64 rng(detail::splitmix64(seed ^ 0x5ce9e5ce9e5ce9e5ULL));
  RandomScene r;
  SceneSpec& sc = r.scene;
  ScannerSpec& sn = r.scanner;
  const double d = rng.uniform(o.wall_distance_min_m, o.wall_distance_max_m);
  sc.wall_width_m = rng.uniform(o.wall_width_min_m, o.wall_width_max_m);
  sc.room_height_m = rng.uniform(o.room_height_min_m, o.room_height_max_m);
  const DoorKind kinds[4] = {DoorKind::kNone, DoorKind::kLeafRecessed, DoorKind::kLeafFlush,
                             DoorKind::kOpening};
  const DoorKind drawn_kind = kinds[rng.uniform_int(0, 3)];
  DoorSpec& door = sc.door;
  door.kind = o.random_door ? drawn_kind : o.door;
  door.width_m = rng.uniform(o.door_width_min_m, o.door_width_max_m);
  door.height_m = std::min(rng.uniform(o.door_height_min_m, o.door_height_max_m), sc.room_height_m - 0.15);
  double recess = rng.uniform(0.05, 0.20);
  if (o.leaf_recess_m) {
    recess = o.leaf_recess_m->first + (recess - 0.05) / 0.15 * (o.leaf_recess_m->second - o.leaf_recess_m->first);
  }
  const double flush = rng.uniform(0.0, 0.02);
  door.leaf_offset_m = door.kind == DoorKind::kLeafRecessed ? recess : flush;
  door.frame_gap_m = rng.uniform(0.02, 0.04);
  const double gap = door.kind == DoorKind::kLeafFlush ? door.frame_gap_m : 0.0;
  const double hole_half = 0.5 * door.width_m + gap;
  const double c_lim = std::max(0.0, 0.5 * sc.wall_width_m - hole_half - 0.3);
  door.center_y_m = rng.uniform(-c_lim, c_lim);
  if (o.door_side_m) {
    const double side = door.center_y_m < 0.0 ? -1.0 : 1.0;
    door.center_y_m = side * std::max(0.0, 0.5 * sc.wall_width_m - hole_half - *o.door_side_m);
  }
  const double back_depth = rng.uniform(0.5, 1.5);
  const bool back_empty = rng.uniform(0.0, 1.0) < 0.2;
  const double open_depth = rng.uniform(1.5, 4.0);
  sc.back_room_width_m = rng.uniform(1.5, 3.0);
  if (door.kind == DoorKind::kOpening) {
    sc.back_room_depth_m = open_depth;
  } else {
    sc.back_room_depth_m = back_empty ? 0.0 : back_depth;
  }
  if (o.back_room_depth_m) sc.back_room_depth_m = *o.back_room_depth_m;

  // One draw per statement: the order of a call's arguments is unspecified (gcc drew z first,
  // clang y), so the same seed gave different scenes per compiler. z first keeps gcc's scenes.
  const double scanner_z = rng.uniform(o.scanner_z_min_m, o.scanner_z_max_m);
  const double scanner_y = rng.uniform(-o.scanner_y_max_m, o.scanner_y_max_m);
  sn.position_m = Eigen::Vector3d(0.0, scanner_y, scanner_z);
  sc.back_x_m = sn.position_m.x() - 1.0;
  sc.wall_x_m = o.wall_distance_m.value_or(d) + sn.position_m.x();
  const double yaw = rng.uniform(-o.max_yaw_deg, o.max_yaw_deg);
  const double pitch = rng.uniform(-o.max_pitch_deg, o.max_pitch_deg);
  const double roll = rng.uniform(-o.max_roll_deg, o.max_roll_deg);
  const double noise = rng.uniform(0.0, o.max_noise_m);
  const double dropout = rng.uniform(0.0, o.max_dropout_probability);
  const double spacing = rng.uniform(o.spacing_min_m, o.spacing_max_m);
  sn.yaw_deg = o.yaw_deg.value_or(yaw);
  sn.pitch_deg = o.pitch_deg.value_or(pitch);
  sn.roll_deg = o.roll_deg.value_or(roll);
  sn.range_noise_m = o.noise_m.value_or(noise);
  sn.dropout_probability = o.dropout_probability.value_or(dropout);
  sn.spacing_m = o.spacing_m.value_or(spacing);
  sn.step_deg = 0.0;
  sn.angle_jitter = o.angle_jitter;
  sn.random_directions = o.random_directions;
  sn.projection = o.projection;
  sn = fit_fov_to_wall(sc, sn, o.fov_margin_deg);
  if (sn.projection == Projection::kPinhole) fit_to_camera_image(o, sn);
  place_occluders(rng, o, r);
  if (o.max_tilt_per_pan_step > 1.0) {
    const double lm = std::log(o.max_tilt_per_pan_step);
    const double ratio = std::exp(rng.uniform(-lm, lm));
    // Pan and tilt spacings s / sqrt(ratio) and s * sqrt(ratio), moved into the limits.
    const double lo = std::min(1.0, ratio), hi = std::max(1.0, ratio);
    double pan = sn.spacing_m / std::sqrt(ratio);
    pan = std::min(pan, o.spacing_max_m / hi);
    pan = std::max(pan, o.spacing_min_m / lo);
    sn.spacing_m = pan;
    sn.tilt_per_pan_step = ratio;
  }
  if (o.windows_max > 0) place_windows(rng, o, sc);
  return r;
}

SceneSpec random_scene(std::uint64_t seed, const RandomSceneOptions& options) {
  return draw_scene(seed, options).scene;
}

}  // namespace levelscan::sim
