// levelscan-scene: draw a room from a seed, ray-cast it, write the cloud and its truth JSON.
//
//   levelscan-scene --seed 7 --door leaf_flush --spacing-mm 10 --noise-mm 5 --yaw-deg 0
//                   --pitch-deg 0 --out scan.pcd --truth scan.truth.json
//   levelscan-scene --seed 7 --projection pinhole --out camera.pcd   (a depth camera's image grid)
//   levelscan-scene --seed 7 --windows 2 --window-back-m 0 --out w.pcd   (two windows, outdoors)
//
// Everything not given on the command line is drawn from the seed (see draw_scene); giving a value
// does not change the seed's other draws.
#include <array>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <fstream>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "levelscan/sim/point_io.hpp"
#include "levelscan/sim/scene.hpp"

namespace {

using levelscan::sim::DoorKind;
using levelscan::sim::RandomScene;
using levelscan::sim::SceneTruth;
using levelscan::sim::SurfaceKind;
using nlohmann::json;

json vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json truth_json(const RandomScene& r, const SceneTruth& t, std::uint64_t seed,
                const std::string& command, const std::array<std::size_t, 8>& per_label) {
  const auto& sc = r.scene;
  const auto& sn = r.scanner;
  json j;
  j["generator"] = "levelscan-scene";
  j["command"] = command;
  j["seed"] = seed;
  j["units"] = "m";
  j["frame"] = "sensor: +X forward, Y left, Z up";
  j["wall"] = {{"distance_m", t.wall_distance_m},
               {"visible_area_m2", t.wall_visible_area_m2},
               {"full_area_m2", t.wall_full_area_m2},
               {"width_m", sc.wall_width_m},
               {"height_m", sc.room_height_m},
               {"x_room_m", sc.wall_x_m},
               {"normal_sensor", vec(t.wall_normal_sensor)}};
  if (t.door_kind == DoorKind::kNone) {
    j["door"] = nullptr;
  } else {
    j["door"] = {{"kind", levelscan::sim::to_string(t.door_kind)},
                 {"visible_area_m2", t.door_visible_area_m2},
                 {"full_area_m2", t.door_full_area_m2},
                 {"width_m", t.door_width_m},
                 {"height_m", t.door_height_m},
                 {"distance_m", t.door_distance_m},
                 {"center_room_m", vec(t.door_center_room_m)},
                 {"center_sensor_m", vec(t.door_center_sensor_m)},
                 {"leaf_offset_m", sc.door.leaf_offset_m},
                 {"frame_gap_m", t.door_kind == DoorKind::kLeafFlush ? sc.door.frame_gap_m : 0.0}};
  }
  j["scanner"] = {{"position_room_m", vec(sn.position_m)},
                  {"yaw_deg", sn.yaw_deg},
                  {"pitch_deg", sn.pitch_deg},
                  {"roll_deg", sn.roll_deg},
                  {"pan_deg", json::array({sn.pan_min_deg, sn.pan_max_deg})},
                  {"tilt_deg", json::array({sn.tilt_min_deg, sn.tilt_max_deg})},
                  {"pan_step_deg", t.pan_step_deg},
                  {"tilt_step_deg", t.tilt_step_deg},
                  {"columns", t.columns},
                  {"rows", t.rows},
                  {"spacing_m", sn.spacing_m},
                  {"tilt_per_pan_step", sn.tilt_per_pan_step},
                  {"range_noise_m", sn.range_noise_m},
                  {"dropout_probability", sn.dropout_probability},
                  {"max_range_m", sn.max_range_m}};
  // (only when set: the bundled scans' truth files predate it)
  if (sn.angle_jitter > 0.0) j["scanner"]["angle_jitter"] = sn.angle_jitter;
  if (sn.random_directions) j["scanner"]["random_directions"] = true;
  // (likewise; a pinhole's pan_deg and tilt_deg are its image's edges, its steps the centre's)
  if (sn.projection != levelscan::sim::Projection::kPanTilt) {
    j["scanner"]["projection"] = levelscan::sim::to_string(sn.projection);
  }
  // (only with windows: the bundled scans' truth files predate them)
  if (!sc.windows.empty()) {
    json windows = json::array();
    for (const auto& w : sc.windows) {
      windows.push_back({{"center_y_m", w.center_y_m},
                         {"width_m", w.width_m},
                         {"sill_m", w.sill_m},
                         {"height_m", w.height_m}});
    }
    j["windows"] = {{"holes", windows},
                    {"area_m2", t.window_area_m2},
                    {"back_depth_m", sc.window_back_depth_m}};
  }
  json boxes = json::array();
  for (const auto& b : sc.occluders) boxes.push_back({{"min_m", vec(b.min_m)}, {"max_m", vec(b.max_m)}});
  j["scene"] = {{"room_height_m", sc.room_height_m},
                {"back_x_m", sc.back_x_m},
                {"back_room_depth_m", sc.back_room_depth_m},
                {"back_room_width_m", sc.back_room_width_m},
                {"occluders", boxes}};
  j["counts"] = {{"rays", t.rays}, {"points", t.points}, {"dropouts", t.dropouts},
                 {"misses", t.misses}};
  json labels;
  for (std::size_t k = 0; k < per_label.size(); ++k) {
    labels[levelscan::sim::to_string(static_cast<SurfaceKind>(k))] = per_label[k];
  }
  j["points_per_surface"] = labels;
  return j;
}

std::string window_note(const levelscan::sim::SceneSpec& sc, const SceneTruth& t) {
  if (sc.windows.empty()) return "";
  char buf[96];
  std::snprintf(buf, sizeof buf, ", %zu window(s) %.4f m2", sc.windows.size(), t.window_area_m2);
  return buf;
}

std::string default_truth_path(const std::string& out) {
  const auto slash = out.find_last_of('/');
  const auto dot = out.find_last_of('.');
  const bool has_ext = dot != std::string::npos && (slash == std::string::npos || dot > slash);
  return (has_ext ? out.substr(0, dot) : out) + ".truth.json";
}

int run(int argc, char** argv) {
  CLI::App app{"levelscan-scene: a synthetic forward-view scan with its ground truth"};
  std::uint64_t seed = 1;
  std::string door = "random";
  std::optional<double> spacing_mm;
  double tilt_per_pan_step = 1.0;
  double angle_jitter = 0.0;
  bool random_directions = false;
  std::optional<double> noise_mm;
  std::optional<double> yaw_deg;
  std::optional<double> pitch_deg;
  std::optional<double> roll_deg;
  std::optional<double> dropout;
  std::optional<double> wall_distance_m;
  std::optional<int> boxes;
  bool boxes_may_shadow_door = false;
  std::optional<int> windows;
  std::optional<double> window_back_m;
  std::optional<double> door_side_m;
  double fov_margin_deg = 5.0;
  std::string projection = "pan-tilt";
  levelscan::sim::RandomSceneOptions defaults;
  double pinhole_max_pan_deg = defaults.pinhole_max_pan_deg;
  double pinhole_max_tilt_deg = defaults.pinhole_max_tilt_deg;
  bool pinhole_full_image = false;
  std::string out;
  std::string truth_path;
  bool quiet = false;
  app.add_option("--seed", seed, "seed of every draw (room, pose, noise, dropouts)");
  app.add_option("--door", door, "door kind: none, leaf_recessed, leaf_flush, opening or random")
      ->capture_default_str();
  app.add_option("--spacing-mm", spacing_mm, "point spacing across the wall straight ahead, mm");
  app.add_option("--tilt-per-pan-step", tilt_per_pan_step,
                 "row spacing over column spacing of the scan grid (0.01..100)")
      ->capture_default_str();
  app.add_option("--angle-jitter", angle_jitter,
                 "encoder jitter: each ray moves by up to this share of a step (0..0.5)")
      ->capture_default_str();
  app.add_flag("--random-directions", random_directions,
               "rays in random directions over the field of view instead of a grid (as many)");
  app.add_option("--noise-mm", noise_mm, "range noise sigma along the ray, mm");
  app.add_option("--yaw-deg", yaw_deg, "scanner yaw misalignment (positive turns left), degrees");
  app.add_option("--pitch-deg", pitch_deg, "scanner pitch misalignment (positive up), degrees");
  app.add_option("--roll-deg", roll_deg, "scanner roll misalignment, degrees");
  app.add_option("--dropout", dropout, "probability that a ray returns nothing, 0..1");
  app.add_option("--wall-distance-m", wall_distance_m, "distance from the scanner to the wall, m");
  app.add_option("--boxes", boxes, "number of occluder boxes (0..4); default drawn 0..2");
  app.add_flag("--boxes-may-shadow-door", boxes_may_shadow_door,
               "allow boxes whose shadow falls on the door");
  app.add_option("--windows", windows,
                 "number of windows in the front wall (0..4; default 0), placed clear of the door");
  app.add_option("--window-back-m", window_back_m,
                 "with windows: distance behind the wall of the surface seen through them, m "
                 "(0: nothing there; default drawn)");
  app.add_option("--door-side-m", door_side_m,
                 "wall left beside the door's hole on its nearer side, m (a door next to a corner; "
                 "default: the door's centre as drawn, at least 0.3 m from either side)");
  app.add_option("--fov-margin-deg", fov_margin_deg, "field of view beyond the wall's outline")
      ->capture_default_str();
  app.add_option("--projection", projection,
                 "ray layout: pan-tilt (uniform in angle) or pinhole (a depth camera's image, "
                 "uniform in y/x and z/x)")
      ->capture_default_str();
  app.add_option("--pinhole-max-pan-deg", pinhole_max_pan_deg,
                 "pinhole: half the widest image's horizontal field of view")
      ->capture_default_str();
  app.add_option("--pinhole-max-tilt-deg", pinhole_max_tilt_deg,
                 "pinhole: half the widest image's vertical field of view")
      ->capture_default_str();
  app.add_flag("--pinhole-full-image", pinhole_full_image,
               "pinhole: use that whole image instead of fitting it to the wall");
  app.add_option("--out", out, "point file to write (.pcd, .ply, .xyz, .csv)")->required();
  app.add_option("--truth", truth_path, "truth JSON to write (default: <out>.truth.json)");
  app.add_flag("--quiet", quiet, "no summary on stderr");
  CLI11_PARSE(app, argc, argv);

  levelscan::sim::RandomSceneOptions opt;
  if (door != "random") {
    const auto kind = levelscan::sim::parse_door_kind(door);
    if (!kind.ok()) {
      std::fprintf(stderr, "levelscan-scene: --door: unknown kind '%s'\n", door.c_str());
      return 2;
    }
    opt.random_door = false;
    opt.door = *kind;
  }
  const auto proj = levelscan::sim::parse_projection(projection);
  if (!proj.ok()) {
    std::fprintf(stderr, "levelscan-scene: --projection: unknown '%s' (pan-tilt or pinhole)\n",
                 projection.c_str());
    return 2;
  }
  opt.projection = *proj;
  opt.pinhole_max_pan_deg = pinhole_max_pan_deg;
  opt.pinhole_max_tilt_deg = pinhole_max_tilt_deg;
  opt.pinhole_full_image = pinhole_full_image;
  if (boxes) {
    if (*boxes < 0 || *boxes > 4) {
      std::fprintf(stderr, "levelscan-scene: --boxes must be 0..4\n");
      return 2;
    }
    opt.occluders_min = *boxes;
    opt.occluders_max = *boxes;
  }
  opt.occluders_may_shadow_door = boxes_may_shadow_door;
  if (windows) {
    if (*windows < 0 || *windows > 4) {
      std::fprintf(stderr, "levelscan-scene: --windows must be 0..4\n");
      return 2;
    }
    opt.windows_min = *windows;
    opt.windows_max = *windows;
  }
  if (window_back_m && !(*window_back_m >= 0.0 && *window_back_m <= 1000.0)) {
    std::fprintf(stderr, "levelscan-scene: --window-back-m must be 0..1000\n");
    return 2;
  }
  opt.window_back_m = window_back_m;
  if (door_side_m && !(*door_side_m >= 0.0 && *door_side_m <= 100.0)) {
    std::fprintf(stderr, "levelscan-scene: --door-side-m must be 0..100\n");
    return 2;
  }
  opt.door_side_m = door_side_m;
  opt.fov_margin_deg = fov_margin_deg;
  if (spacing_mm) opt.spacing_m = *spacing_mm * 1e-3;
  if (noise_mm) opt.noise_m = *noise_mm * 1e-3;
  opt.yaw_deg = yaw_deg;
  opt.pitch_deg = pitch_deg;
  opt.roll_deg = roll_deg;
  opt.dropout_probability = dropout;
  opt.wall_distance_m = wall_distance_m;

  const auto t0 = std::chrono::steady_clock::now();
  RandomScene r = levelscan::sim::draw_scene(seed, opt);
  r.scanner.tilt_per_pan_step = tilt_per_pan_step;
  r.scanner.angle_jitter = angle_jitter;
  r.scanner.random_directions = random_directions;
  std::vector<float> xyz;
  std::vector<SurfaceKind> labels;
  SceneTruth truth;
  const levelscan::Status st = levelscan::sim::generate(r.scene, r.scanner, seed, xyz, truth, &labels);
  if (st != levelscan::Status::kOk) {
    const char* why = st == levelscan::Status::kOutOfRange
                          ? "more rays than the generator casts at once (spacing too fine?)"
                          : "inconsistent parameters (noise < 0, dropout outside 0..1, misalignment "
                            "beyond 45 degrees, tilt-per-pan-step outside 0.01..100, or a room the "
                            "door or boxes do not fit)";
    std::fprintf(stderr, "levelscan-scene: cannot generate this scene: %s: %s\n",
                 levelscan::to_string(st), why);
    return 1;
  }
  const auto t1 = std::chrono::steady_clock::now();
  const levelscan::sim::WriteResult w =
      levelscan::sim::write_points(out, levelscan::CloudView::interleaved(xyz.data(), truth.points));
  if (!w.ok()) {
    std::fprintf(stderr, "levelscan-scene: %s\n", w.error.c_str());
    return 1;
  }
  std::array<std::size_t, 8> per_label{};
  for (SurfaceKind k : labels) ++per_label[static_cast<std::size_t>(k)];
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(i ? argv[i] : "levelscan-scene");
  if (truth_path.empty()) truth_path = default_truth_path(out);
  std::ofstream f(truth_path);
  f << truth_json(r, truth, seed, command, per_label).dump(2) << "\n";
  f.close();
  if (!f) {
    std::fprintf(stderr, "levelscan-scene: %s: cannot write\n", truth_path.c_str());
    return 1;
  }
  if (!quiet) {
    const double ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    std::fprintf(stderr,
                 "levelscan-scene: %zu points (%zu rays) in %.1f ms; wall %.4f m2 at %.3f m, door "
                 "%s %.4f m2%s -> %s, %s\n",
                 truth.points, truth.rays, ms, truth.wall_visible_area_m2, truth.wall_distance_m,
                 levelscan::sim::to_string(truth.door_kind), truth.door_visible_area_m2,
                 window_note(r.scene, truth).c_str(), out.c_str(), truth_path.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const std::exception& e) {  // CLI11, JSON and allocation failures end here
    std::fprintf(stderr, "levelscan-scene: %s\n", e.what());
    return 1;
  }
}
