// `levelscan scan FILE`: one level scan of a point file. Along X (the forward view) it reports the
// wall and the door; along Y or Z it is a plain scan. Prints the plane table (paper Table 1) and
// the wall and door lines, or one JSON object with --json; --images DIR writes PNGs.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "cloud_input.hpp"
#include "commands.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "number_text.hpp"
#include "plane_json.hpp"
#include "plane_table.hpp"
#include "png_image.hpp"
#include "progress.hpp"
#include "scan_images.hpp"

namespace levelscan::tools {

namespace {

using nlohmann::json;

struct ScanOptions {
  std::string file;
  std::string axis = "x";
  float lvlS_m = ScanParams{}.lvlS_m;
  float lvlRS = ScanParams{}.lvlRS;
  float qD_m = ScanParams{}.qD_m;
  int close_px = ScanParams{}.close_px;
  int open_px = ScanParams{}.open_px;
  float fill_holes_m2 = ScanParams{}.fill_holes_max_m2;
  float min_area_m2 = ScanParams{}.min_area_m2;
  std::uint32_t min_points = ScanParams{}.min_points;
  std::vector<float> range_m;
  std::string units = "m";
  std::uint32_t decimate = 1;
  bool json = false;
  std::string images_dir;
  bool no_align = false;
  bool file_frame = false;
  float max_yaw_deg = ForwardParams{}.max_yaw_deg, max_pitch_deg = ForwardParams{}.max_pitch_deg;
  float max_roll_deg = ForwardParams{}.max_roll_deg;
  bool progress = false, quiet = false;
  // Which of the tuning options the user gave (they switch the forward view's auto-tuning off).
  CLI::Option* qd_opt = nullptr;
  CLI::Option* close_opt = nullptr;
  CLI::Option* open_opt = nullptr;
  CLI::Option* fill_opt = nullptr;
};

[[noreturn]] void fail(const std::string& message, int code = 1) {
  std::fprintf(stderr, "levelscan scan: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

/// Parameters out of their domain, named as the user typed them.
void check_options(const ScanOptions& o) {
  const auto positive = [](const char* name, float v) {
    if (!(v > 0) || !std::isfinite(v)) fail(std::string(name) + " must be a number > 0 (got " + num(v) + ")");
  };
  const auto non_negative = [](const char* name, float v) {
    if (!(v >= 0) || !std::isfinite(v)) fail(std::string(name) + " must be a number >= 0 (got " + num(v) + ")");
  };
  positive("--lvlS", o.lvlS_m);
  if (!(o.lvlRS >= 1) || !std::isfinite(o.lvlRS)) {
    fail("--lvlRS must be a number >= 1 (got " + num(o.lvlRS) + ")");
  }
  positive("--qD", o.qD_m);
  if (o.close_px < 0 || o.close_px > kMaxKernelRadius) {
    fail("--close must be 0.." + std::to_string(kMaxKernelRadius) + " pixels (got " +
         std::to_string(o.close_px) + ")");
  }
  if (o.open_px < 0 || o.open_px > kMaxKernelRadius) {
    fail("--open must be 0.." + std::to_string(kMaxKernelRadius) + " pixels (got " +
         std::to_string(o.open_px) + ")");
  }
  non_negative("--fill-holes", o.fill_holes_m2);
  if (!(o.max_yaw_deg >= 0 && o.max_yaw_deg <= 45)) fail("--max-yaw must be 0..45 degrees (got " + num(o.max_yaw_deg) + ")");
  if (!(o.max_roll_deg >= 0 && o.max_roll_deg <= 45)) fail("--max-roll must be 0..45 degrees (got " + num(o.max_roll_deg) + ")");
  if (!(o.max_pitch_deg >= 0 && o.max_pitch_deg <= 45)) {
    fail("--max-pitch must be 0..45 degrees (got " + num(o.max_pitch_deg) + ")");
  }
  non_negative("--min-area", o.min_area_m2);
  if (!o.range_m.empty()) {
    if (!std::isfinite(o.range_m[0]) || !std::isfinite(o.range_m[1]) || !(o.range_m[0] < o.range_m[1])) {
      fail("--range must be two finite numbers LO < HI (got " + num(o.range_m[0]) + " " +
           num(o.range_m[1]) + ")");
    }
  }
}

Axis parse_axis(const std::string& a) {
  return a == "y" ? Axis::kY : a == "z" ? Axis::kZ : Axis::kX;
}

ScanParams params_from(const ScanOptions& o) {
  ScanParams p;
  p.axis = parse_axis(o.axis);
  p.lvlS_m = o.lvlS_m;
  p.lvlRS = o.lvlRS;
  p.qD_m = o.qD_m;
  p.close_px = o.close_px;
  p.open_px = o.open_px;
  p.fill_holes_max_m2 = o.fill_holes_m2;
  p.min_area_m2 = o.min_area_m2;
  p.min_points = o.min_points;
  if (!o.range_m.empty()) {
    p.has_range = true;
    p.range_lo_m = o.range_m[0];
    p.range_hi_m = o.range_m[1];
  }
  return p;
}

/// What one run produced, whichever engine ran.
struct ScanRun {
  Status status = Status::kOk;
  bool forward = false;
  bool auto_tune = false;
  ForwardResult fwd;
  LevelScanner* scanner = nullptr;
  const BitImage* wall_mask = nullptr;  ///< the forward view's clipped wall mask
  std::size_t workspace_bytes = 0;
  double scan_ms = 0, images_ms = 0;
  std::vector<std::string> images;

  /// The orientation the planes were found at: the self-alignment's Rx(roll) Rz(yaw) Ry(pitch),
  /// whose Rz(yaw) Ry(pitch) is the decomposition's R(h; v) = Rz(h) Ry(v) with h = yaw, v = pitch.
  RotationDeg rotation() const {
    return forward ? RotationDeg{fwd.yaw_deg, fwd.pitch_deg, fwd.roll_deg} : RotationDeg{};
  }
  /// The door's centre in the input's (sensor) frame: (level, u, v) rotated back by R^T.
  Eigen::Vector3f door_position_m() const {
    return forward_rotation(fwd).transpose() *
           Eigen::Vector3f(fwd.door.level_m, fwd.door.center_m.x(), fwd.door.center_m.y());
  }
};

void print_text(const LoadedCloud& in, const ScanRun& run, const ScanSummary& s) {
  const ScanParams& p = run.scanner->params();
  std::printf("%s: %zu points (%llu rejected), scan along %s\n", in.path.c_str(), in.cloud.size(),
              static_cast<unsigned long long>(in.stats.nan_skipped) + s.points_rejected +
                  s.points_over_capacity,
              to_string(p.axis));
  if (in.decimate > 1) {
    std::printf("decimate: 1 point in %u of the file kept, %llu left out\n", in.decimate,
                static_cast<unsigned long long>(in.decimated_out));
  }
  std::printf("params: lvlS %g m, lvlRS %g, qD %g m%s, close %d px, open %d px, fill holes %g m2, "
              "min area %g m2, min points %u\n",
              static_cast<double>(p.lvlS_m), static_cast<double>(p.lvlRS),
              static_cast<double>(p.qD_m), run.auto_tune ? " (auto)" : "", p.close_px, p.open_px,
              static_cast<double>(p.fill_holes_max_m2), static_cast<double>(p.min_area_m2),
              static_cast<unsigned>(p.min_points));
  std::printf("levels %u, components %u, planes %u; load %.1f ms, scan %.1f ms\n", s.levels,
              s.components, s.planes, in.load_ms, run.scan_ms);
  if (in.viewpoint.given()) {
    const sim::Viewpoint& v = in.viewpoint;
    std::printf("viewpoint: origin (x;y;z) %g;%g;%g m, q (w;x;y;z) %g;%g;%g;%g: %s\n", v.origin_m[0],
                v.origin_m[1], v.origin_m[2], v.q_wxyz[0], v.q_wxyz[1], v.q_wxyz[2], v.q_wxyz[3],
                in.in_sensor_frame ? "points moved into the sensor's frame" : "points left in the file's frame");
  }
  const std::vector<RotationDeg> rotations(run.scanner->planes().size(), run.rotation());
  print_plane_table(stdout, run.scanner->planes(), Span<const RotationDeg>(rotations));
  if (!run.forward) {
    std::printf("wall: - (the forward view is scanned along x)\ndoor: -\n");
    return;
  }
  if (run.fwd.align_scans > 0) {
    std::printf("alignment: yaw %.2f deg, pitch %.2f deg, roll %.2f deg (%u scans; planes are in the aligned frame)\n",
                static_cast<double>(run.fwd.yaw_deg), static_cast<double>(run.fwd.pitch_deg),
                static_cast<double>(run.fwd.roll_deg), run.fwd.align_scans);
  }
  if (run.fwd.used.cells == CellModel::kPinhole) {  // (a pan/tilt grid's output stays as it was)
    std::printf("samples: a pinhole's image grid (a depth camera), step %.4f in y/x and z/x\n",
                static_cast<double>(run.fwd.step_rad));
  }
  if (run.fwd.used.cell_roll_rad != 0) {
    std::printf("samples: a grid rolled %.1f deg on the wall (the cloud levelled after the scan); cells turned with it\n",
                static_cast<double>(run.fwd.used.cell_roll_rad) * 57.29578);
  }
  if (run.fwd.cell_scale != 1.0f) {  // (only then: a grid's output stays as it was)
    std::printf("samples: their cells cover %.2f of what they add up to (a grid: 1), cells scaled by %.2f\n",
                static_cast<double>(run.fwd.cell_tiling), static_cast<double>(run.fwd.cell_scale));
  }
  const WallReport& w = run.fwd.wall;
  if (w.found) {
    std::printf("wall: plane %u, area %.4f m2, level %.3f m, width %.3f m, height %.3f m\n",
                static_cast<unsigned>(w.plane), static_cast<double>(w.area_m2),
                static_cast<double>(w.level_m), static_cast<double>(w.width_m),
                static_cast<double>(w.height_m));
  } else {
    std::printf("wall: none\n");
  }
  const DoorReport& d = run.fwd.door;
  if (d.kind == DoorKind::kNone) {
    std::printf("door: none\n");
    return;
  }
  char plane[32] = "";
  if (d.plane != kNoPlane) std::snprintf(plane, sizeof plane, ", plane %u", static_cast<unsigned>(d.plane));
  const Eigen::Vector3f at = run.door_position_m();
  std::printf("door: %s%s, area %.4f m2, width %.3f m, height %.3f m, level %.3f m, "
              "centre (x;y;z) %.3f;%.3f;%.3f m\n",
              to_string(d.kind), plane, static_cast<double>(d.area_m2),
              static_cast<double>(d.width_m), static_cast<double>(d.height_m),
              static_cast<double>(d.level_m), static_cast<double>(at.x()),
              static_cast<double>(at.y()), static_cast<double>(at.z()));
  if (d.hidden_m2 > 0) {
    std::printf("door: objects in front hide %.4f m2 more of it (the area is what the scan sees)\n",
                static_cast<double>(d.hidden_m2));
  }
}

json make_json(const LoadedCloud& in, const ScanOptions& o, const ScanRun& run,
               const Capacities& caps, const ScanSummary& s, double total_ms) {
  json j;
  j["command"] = "scan";
  j["input"] = input_json(in, std::uint64_t{s.points_rejected} + s.points_over_capacity);
  json params = scan_params_json(run.scanner->params());
  params["auto_tune"] = run.auto_tune;
  params["self_align"] = run.forward && !o.no_align;
  params["max_yaw_deg"] = json_number(o.max_yaw_deg);
  params["max_pitch_deg"] = json_number(o.max_pitch_deg);
  params["max_roll_deg"] = json_number(o.max_roll_deg);
  params["requested"] = scan_params_json(params_from(o));
  j["params"] = params;
  j["status"] = to_string(run.status);
  j["summary"] = summary_json(s);
  j["capacities"] = capacities_json(caps);
  j["workspace_bytes"] = run.workspace_bytes;
  j["timing_ms"] = {{"load", in.load_ms}, {"scan", run.scan_ms}, {"images", run.images_ms},
                    {"total", total_ms}};
  json planes = json::array();
  for (const PlaneStats& p : run.scanner->planes()) planes.push_back(plane_json(p, run.rotation()));
  j["planes"] = planes;
  if (run.forward) {
    j["wall"] = wall_json(run.fwd.wall);
    json door = door_json(run.fwd.door);
    if (!door.is_null()) {
      // center_m is (u, v) in the aligned frame, as the core reports it; position_m is the
      // centre in the input's frame.
      door["position_m"] = json_vec3(run.door_position_m());
    }
    j["door"] = door;
    const ForwardResult& f = run.fwd;
    j["forward"] = {
        {"spacing_m", json_number(f.spacing_m)},
        {"angular_step_deg", json_number(f.step_rad * 57.29578f)},
        {"tilt_per_pan_step", json_number(f.tilt_per_pan_step)},
        {"cell_tiling", json_number(f.cell_tiling)},
        {"cell_scale", json_number(f.cell_scale)},
        {"notches", f.notches},
        {"shadowed", f.shadowed},
        {"fov_clipped_px", f.fov_clipped_px},
        {"wall_corners", f.wall_corners},
        {"corner_line_m", {{"bottom_z", json_number(f.corner_line_m[0])},
                           {"top_z", json_number(f.corner_line_m[1])},
                           {"left_y", json_number(f.corner_line_m[2])},
                           {"right_y", json_number(f.corner_line_m[3])}}},
        {"alignment", {{"yaw_deg", json_number(f.yaw_deg)},
                       {"pitch_deg", json_number(f.pitch_deg)},
                       {"roll_deg", json_number(f.roll_deg)},
                       {"scans", f.align_scans}}},
    };
  } else {
    j["wall"] = nullptr;
    j["door"] = nullptr;
    j["forward"] = nullptr;
  }
  if (!o.images_dir.empty()) j["images"] = run.images;
  return j;
}

void write_images(const ScanOptions& o, const LoadedCloud& in, ScanRun& run,
                  const Progress& progress) {
  const Stopwatch clock;
  std::string error;
  if (!create_images_dir(o.images_dir, error)) fail(error);
  progress.note("writing images to %s", o.images_dir.c_str());
  if (!write_plane_images(*run.scanner, o.images_dir, run.images, error)) fail(error);
  OverviewMarks marks;
  if (run.forward) {
    marks.wall = &run.fwd.wall;
    marks.door = &run.fwd.door;
    marks.rotation_deg = run.rotation();
    marks.wall_mask = run.wall_mask;
  }
  const std::string name = std::filesystem::path(in.path).filename().string();
  char title[160];
  std::snprintf(title, sizeof title, "%s  %s SCAN  QD %.4g m  %u PLANES", name.c_str(),
                to_string(run.scanner->params().axis), static_cast<double>(run.scanner->params().qD_m),
                run.scanner->summary().planes);
  marks.title = title;
  const std::string overview = o.images_dir + "/overview.png";
  if (!write_overview(*run.scanner, in.cloud.view(), marks, overview, error)) fail(error);
  run.images.push_back(overview);
  run.images_ms = clock.ms();
}

void run_scan(const ScanOptions& o) {
  const Stopwatch total;
  check_options(o);
  sim::Units units = sim::Units::kMetres;
  if (std::string error; !parse_units_option(o.units, units, error)) fail(error);
  const Progress progress = Progress::from_flags(o.progress, o.quiet);

  LoadedCloud in;
  std::string error;
  if (!load_cloud(o.file, units, progress, in, error)) fail(error);
  decimate_cloud(in, o.decimate);
  if (const std::string hint = unit_hint(in); !hint.empty()) {
    std::fprintf(stderr, "levelscan scan: warning: %s\n", hint.c_str());
  }

  const ScanParams params = params_from(o);
  ScanRun run;
  run.forward = params.axis == Axis::kX;
  // The forward view models rays from the origin: a PCD's VIEWPOINT says where they came from.
  if (run.forward && !o.file_frame && !move_to_sensor_frame(in, progress, error)) fail(error);
  const bool manual = o.qd_opt->count() > 0 || o.close_opt->count() > 0 ||
                      o.open_opt->count() > 0 || o.fill_opt->count() > 0;
  run.auto_tune = run.forward && !manual;
  Capacities caps;
  if (!capacities_for(in, params, run.auto_tune, caps, error)) fail(error);

  progress.note("scanning %zu points along %s%s", in.cloud.size(), to_string(params.axis),
                run.auto_tune ? " (auto-tuned)" : "");
  std::unique_ptr<ForwardView> fv;
  std::unique_ptr<LevelScanner> plain;
  if (run.forward) {
    fv = std::make_unique<ForwardView>(caps);
  } else {
    plain = std::make_unique<LevelScanner>(caps);
  }
  const Stopwatch scan_clock;  // the workspace is made: time the scan alone
  if (run.forward) {
    ForwardParams fp;
    fp.scan = params;
    fp.auto_tune = run.auto_tune;
    fp.self_align = !o.no_align;
    fp.max_yaw_deg = o.max_yaw_deg;
    fp.max_pitch_deg = o.max_pitch_deg;
    fp.max_roll_deg = o.max_roll_deg;
    run.status = fv->analyse(in.cloud.view(), fp, run.fwd);
    run.scanner = &fv->scanner();
    run.wall_mask = &fv->wall_mask();
    run.workspace_bytes = fv->workspace_bytes();
  } else {
    run.status = plain->scan(in.cloud.view(), params);
    run.scanner = plain.get();
    run.workspace_bytes = plain->workspace_bytes();
  }
  run.scan_ms = scan_clock.ms();
  const ScanSummary& s = run.scanner->summary();
  if (run.status != Status::kOk && run.status != Status::kResourceExhausted) {
    fail(in.path + ": scan failed: " + to_string(run.status) +
         (run.status == Status::kInvalidArgument ? " (parameters out of range for this cloud)" : ""));
  }
  progress.note("%u planes in %.1f ms", s.planes, run.scan_ms);
  if (run.status == Status::kResourceExhausted) {
    std::fprintf(stderr,
                 "levelscan scan: warning: %s: a capacity ran out (points over capacity %u, "
                 "unscanned %u, planes dropped %u); results are partial\n",
                 in.path.c_str(), s.points_over_capacity, s.points_unscanned, s.planes_dropped);
  }
  if (!o.images_dir.empty()) write_images(o, in, run, progress);

  if (o.json) {
    std::printf("%s\n", make_json(in, o, run, caps, s, total.ms()).dump(2).c_str());
  } else {
    print_text(in, run, s);
  }
  if (std::fflush(stdout) != 0) fail("cannot write the output");
}

}  // namespace

void add_scan_command(CLI::App& app) {
  auto o = std::make_shared<ScanOptions>();
  CLI::App* cmd = app.add_subcommand(
      "scan", "Level-scan a point file: plane table (paper Table 1); along x also wall and door");
  cmd->footer(
      "Along x (the forward view: +X forward, Y left, Z up, scanner at the origin) qD, the\n"
      "morphology kernels and hole filling are derived from the wall's point spacing, unless\n"
      "any of --qD/--close/--open/--fill-holes is given: then no auto-tuning, the given values\n"
      "are used and the others keep their defaults. Along y or z it is a plain scan (no wall or\n"
      "door). Along x the scanner also aligns itself first: it searches yaw and pitch for the\n"
      "rotation that maximises the wall's area (--no-align to skip); R(h;v) in the table is that\n"
      "rotation (h = yaw, v = pitch) and the planes are in the rotated frame.\n"
      "Along x a PCD whose VIEWPOINT is not the identity has its points moved into that\n"
      "sensor's frame first (--file-frame keeps the file's frame); along y or z they stay.\n"
      "Output is metres and m2 whatever --units. Exit status 0 on success, non-zero with\n"
      "a one-line message on stderr otherwise.");
  cmd->add_option("FILE", o->file, "point file: PCD, PLY, XYZ or CSV (format sniffed)")->required();
  cmd->add_option("--axis", o->axis, "scan axis")
      ->check(CLI::IsMember({"x", "y", "z"}, CLI::ignore_case))
      ->default_str("x");
  cmd->add_option("--lvlS", o->lvlS_m, "level step lvlS, m: half-width of a level, max std along the axis")
      ->default_val(o->lvlS_m);
  cmd->add_option("--lvlRS", o->lvlRS, "level range step lvlRS (>= 1): estimation window lvlS*lvlRS")
      ->default_val(o->lvlRS);
  o->qd_opt = cmd->add_option("--qD", o->qD_m, "pixel size of the level images, m (x: auto)")
                  ->default_val(o->qD_m);
  o->close_opt = cmd->add_option("--close", o->close_px, "close radius, pixels (kernel 2r+1; x: auto)")
                     ->default_val(o->close_px);
  o->open_opt = cmd->add_option("--open", o->open_px, "open radius, pixels (kernel 2r+1; x: auto)")
                    ->default_val(o->open_px);
  o->fill_opt = cmd->add_option("--fill-holes", o->fill_holes_m2,
                                "fill enclosed holes up to this area, m2 (0 off; x: auto)")
                    ->default_val(o->fill_holes_m2);
  cmd->add_option("--min-area", o->min_area_m2, "smallest accepted plane, m2")->default_val(o->min_area_m2);
  cmd->add_option("--min-points", o->min_points, "fewest points of an accepted plane")
      ->default_val(o->min_points);
  cmd->add_option("--range", o->range_m, "scan range LO HI along the axis, m (default: the cloud's)")
      ->expected(2);
  cmd->add_option("--units", o->units, "length unit of the file's coordinates")
      ->check(CLI::IsMember({"m", "cm", "mm"}))
      ->default_str("m");
  cmd->add_option("--decimate", o->decimate, "keep every Nth point of the file (clouds beyond the core's point limit)")
      ->check(CLI::Range(1u, 1000000u))
      ->default_val(1);
  cmd->add_flag("--no-align", o->no_align, "x: do not search yaw/pitch for the wall (self-alignment)");
  cmd->add_option("--max-yaw", o->max_yaw_deg, "x: self-alignment searches yaw within +-this, deg")
      ->default_val(o->max_yaw_deg);
  cmd->add_option("--max-pitch", o->max_pitch_deg, "x: self-alignment searches pitch within +-this, deg")
      ->default_val(o->max_pitch_deg);
  cmd->add_option("--max-roll", o->max_roll_deg,
                  "x: self-alignment levels a roll within +-this from the floor and ceiling, deg (0: off)")
      ->default_val(o->max_roll_deg);
  cmd->add_flag("--file-frame", o->file_frame, "x: ignore a PCD's VIEWPOINT (sensor pose); keep the file's frame");
  cmd->add_flag("--json", o->json, "print one JSON object instead of the table");
  cmd->add_option("--images", o->images_dir, "write plane_NNN.png and overview.png into DIR")
      ->type_name("DIR");
  cmd->add_flag("--progress", o->progress, "progress notes on stderr (default: when a terminal)");
  cmd->add_flag("--quiet", o->quiet, "no progress notes");
  cmd->callback([o] {
    for (char& c : o->axis) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    run_scan(*o);
  });
}

}  // namespace levelscan::tools
