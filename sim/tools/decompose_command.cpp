// `levelscan decompose FILE`: the whole cloud decomposed into planes over orientations (paper
// 2.4): a level scan along Z' of the cloud rotated to every R(h; v) = Rz(h) Ry(v) of the grid,
// each point labelled with the largest plane it was part of (Eq. 10), near-duplicates merged.
// Prints the plane table (paper Table 1) plus each plane's normal and centroid in the input's
// frame, or one JSON object with --json; --images DIR writes PNGs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "canvas.hpp"
#include "cloud_input.hpp"
#include "commands.hpp"
#include "levelscan/core/decompose.hpp"
#include "levelscan/sim/parallel_decomposer.hpp"
#include "number_text.hpp"
#include "plane_json.hpp"
#include "plane_table.hpp"
#include "png_image.hpp"
#include "progress.hpp"

namespace levelscan::tools {

namespace {

using nlohmann::json;

/// Defaults for scans like the paper's (samples a few cm apart): lvlS 3 cm, qD 4 cm.
struct DecomposeOptions {
  std::string file;
  float step_h_deg = 5.0f, step_v_deg = 5.0f;
  float lvlS_m = 0.03f;
  float lvlRS = ScanParams{}.lvlRS;
  float qD_m = 0.04f;
  int close_px = 1, open_px = 1;
  float fill_holes_m2 = 0;
  float min_area_m2 = ScanParams{}.min_area_m2;
  std::uint32_t min_points = ScanParams{}.min_points;
  float merge_angle_deg = DecomposeParams{}.merge_angle_deg;
  float merge_overlap = DecomposeParams{}.merge_overlap;
  unsigned threads = 0;  // 0: one per core
  std::string units = "m";
  std::uint32_t decimate = 1;
  bool json = false;
  std::string images_dir;
  bool progress = false, quiet = false;
};

[[noreturn]] void fail(const std::string& message, int code = 1) {
  std::fprintf(stderr, "levelscan decompose: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

void check_options(const DecomposeOptions& o) {
  const auto in_range = [](const char* name, float v, float lo, bool lo_open, float hi) {
    const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
    if (!ok) {
      fail(std::string(name) + " must be a number in " + (lo_open ? "(" : "[") + num(lo) + ", " +
           num(hi) + "] (got " + num(v) + ")");
    }
  };
  in_range("--step-h", o.step_h_deg, 0, true, 360);
  in_range("--step-v", o.step_v_deg, 0, true, 180);
  in_range("--lvlS", o.lvlS_m, 0, true, 1e6f);
  in_range("--lvlRS", o.lvlRS, 1, false, 1000);
  in_range("--qD", o.qD_m, 0, true, 1e6f);
  in_range("--fill-holes", o.fill_holes_m2, 0, false, 1e12f);
  in_range("--min-area", o.min_area_m2, 0, false, 1e12f);
  in_range("--merge-angle", o.merge_angle_deg, 0, false, 90);
  in_range("--merge-overlap", o.merge_overlap, 0, true, 1);
  if (o.close_px < 0 || o.close_px > kMaxKernelRadius || o.open_px < 0 || o.open_px > kMaxKernelRadius) {
    fail("--close and --open must be 0.." + std::to_string(kMaxKernelRadius) + " pixels");
  }
  if (o.threads > 256) fail("--threads must be 0..256 (got " + std::to_string(o.threads) + ")");
}

DecomposeParams params_from(const DecomposeOptions& o) {
  DecomposeParams p;
  p.step_h_deg = o.step_h_deg;
  p.step_v_deg = o.step_v_deg;
  p.merge_angle_deg = o.merge_angle_deg;
  p.merge_overlap = o.merge_overlap;
  p.scan.axis = Axis::kZ;
  p.scan.lvlS_m = o.lvlS_m;
  p.scan.lvlRS = o.lvlRS;
  p.scan.qD_m = o.qD_m;
  p.scan.close_px = o.close_px;
  p.scan.open_px = o.open_px;
  p.scan.fill_holes_max_m2 = o.fill_holes_m2;
  p.scan.min_area_m2 = o.min_area_m2;
  p.scan.min_points = o.min_points;
  return p;
}

/// Capacities for any orientation: levels and level images sized by the cloud's diagonal, which
/// bounds its extent along every rotated axis.
bool decompose_capacities(const LoadedCloud& in, const DecomposeParams& p, DecomposeCapacities& out,
                          std::string& error) {
  out = DecomposeCapacities{};
  if (!within_point_limit(in, error)) return false;
  const std::size_t n = in.cloud.size();
  const CloudBox box = bounding_box(in.cloud.view());
  const double diag = static_cast<double>((box.max_m - box.min_m).norm());
  const double levels = std::ceil(diag / static_cast<double>(p.scan.lvlS_m)) + 2.0;
  if (levels > kMaxLevelsLimit) {
    error = "--lvlS " + num(p.scan.lvlS_m) + ": " + std::to_string(static_cast<long long>(levels)) +
            " levels over the cloud's " + num(diag) + " m diagonal exceed the core's limit of " +
            std::to_string(kMaxLevelsLimit) + "; use a larger --lvlS";
    return false;
  }
  const double side = std::ceil(diag / static_cast<double>(p.scan.qD_m)) + 8.0 +
                      2.0 * (p.scan.close_px + p.scan.open_px);
  if (side > kMaxImageSideLimit || side * side > kMaxImagePixelsLimit) {
    error = "--qD " + num(p.scan.qD_m) + ": level images up to " +
            std::to_string(static_cast<long long>(side)) + " pixels a side over the cloud's " +
            num(diag) + " m diagonal exceed the core's limit; use a larger --qD";
    return false;
  }
  out.scan.max_points = static_cast<std::uint32_t>(std::max<std::size_t>(n, 1));
  out.scan.max_levels = std::max(kDefaultMaxLevels, static_cast<std::uint32_t>(levels));
  out.scan.max_image_side = static_cast<std::uint32_t>(side);
  out.scan.max_image_pixels = static_cast<std::uint32_t>(std::max(side * side, 4096.0));
  out.scan.max_planes = kMaxPlanesLimit;
  out.max_planes = 1024;
  out.max_candidates = 8192;
  return true;
}

json decomposed_json(const DecomposedPlane& p) {
  json j = plane_json(p.stats, RotationDeg{p.h_deg, p.v_deg});
  j["number"] = p.number;
  j["orientation"] = p.orientation;
  j["scan_plane"] = p.scan_plane;
  j["normal"] = json_vec3(p.normal);
  j["centroid_m"] = json_vec3(p.centroid_m);
  j["rms_m"] = json_number(p.rms_m);
  j["candidates"] = p.candidates;
  json rot = json::array();
  for (int r = 0; r < 3; ++r) {
    rot.push_back(json::array({json_number(p.rotation(r, 0)), json_number(p.rotation(r, 1)),
                               json_number(p.rotation(r, 2))}));
  }
  j["rotation_matrix"] = rot;
  json outline = json::array();
  for (std::uint16_t k = 0; k < p.outline_count; ++k) outline.push_back(json_vec3(p.outline_m[k]));
  j["outline_m"] = outline;
  return j;
}

json decompose_summary_json(const DecomposeSummary& s) {
  return {
      {"status", to_string(s.status)},
      {"orientations", s.orientations},
      {"orientations_scanned", s.orientations_scanned},
      {"scans_exhausted", s.scans_exhausted},
      {"levels", s.levels},
      {"candidates_seen", s.candidates_seen},
      {"candidates_dropped", s.candidates_dropped},
      {"candidates_kept", s.candidates_kept},
      {"candidates_merged", s.candidates_merged},
      {"planes", s.planes},
      {"planes_small", s.planes_small},
      {"planes_dropped", s.planes_dropped},
      {"masks_dropped", s.masks_dropped},
      {"points_in", s.points_in},
      {"points_rejected", s.points_rejected},
      {"points_over_capacity", s.points_over_capacity},
      {"points_in_planes", s.points_in_planes},
  };
}

struct Run {
  Status status = Status::kOk;
  unsigned threads = 1;
  std::size_t workspace_bytes = 0;
  double sweep_ms = 0, images_ms = 0;
  std::vector<std::string> images;
};

void print_text(const LoadedCloud& in, const DecomposeParams& p, const Decomposer& d, const Run& run) {
  const DecomposeSummary& s = d.summary();
  const unsigned long long rejected = in.stats.nan_skipped + std::uint64_t{s.points_rejected} +
                                      std::uint64_t{s.points_over_capacity};
  std::printf("%s: %zu points (%llu rejected), decomposed over %u orientations (h step %g, v step "
              "%g deg) on %u thread%s\n",
              in.path.c_str(), in.cloud.size(), rejected,
              s.orientations, static_cast<double>(p.step_h_deg), static_cast<double>(p.step_v_deg),
              run.threads, run.threads == 1 ? "" : "s");
  std::printf("params: lvlS %g m, lvlRS %g, qD %g m, close %d px, open %d px, min area %g m2, min "
              "points %u, merge within %g deg, overlap %g\n",
              static_cast<double>(p.scan.lvlS_m), static_cast<double>(p.scan.lvlRS),
              static_cast<double>(p.scan.qD_m), p.scan.close_px, p.scan.open_px,
              static_cast<double>(p.scan.min_area_m2), static_cast<unsigned>(p.scan.min_points),
              static_cast<double>(p.merge_angle_deg), static_cast<double>(p.merge_overlap));
  std::printf("levels %llu, candidates %llu (kept %u, merged %u), planes %u, points in planes %u; "
              "load %.1f ms, decompose %.1f ms (%.3f ms per orientation)\n",
              static_cast<unsigned long long>(s.levels), static_cast<unsigned long long>(s.candidates_seen),
              s.candidates_kept, s.candidates_merged, s.planes, s.points_in_planes, in.load_ms,
              run.sweep_ms, s.orientations ? run.sweep_ms / s.orientations : 0.0);
  // Table 1: statistics in the frame R(h; v) where each plane was found (p' = R^T p).
  std::vector<PlaneStats> stats;
  std::vector<RotationDeg> rot;
  for (const DecomposedPlane& q : d.planes()) {
    stats.push_back(q.stats);
    rot.push_back({q.h_deg, q.v_deg});
  }
  print_plane_table(stdout, Span<const PlaneStats>(stats), Span<const RotationDeg>(rot));
  std::printf("%4s %26s %26s %8s %5s\n", "#", "normal(x;y;z)", "centroid(x;y;z)_m", "rms_m", "cand");
  for (const DecomposedPlane& q : d.planes()) {
    char n[64], c[64];
    std::snprintf(n, sizeof n, "%.4f;%.4f;%.4f", static_cast<double>(q.normal.x()),
                  static_cast<double>(q.normal.y()), static_cast<double>(q.normal.z()));
    std::snprintf(c, sizeof c, "%.3f;%.3f;%.3f", static_cast<double>(q.centroid_m.x()),
                  static_cast<double>(q.centroid_m.y()), static_cast<double>(q.centroid_m.z()));
    std::printf("%4u %26s %26s %8.4f %5u\n", static_cast<unsigned>(q.stats.id), n, c,
                static_cast<double>(q.rms_m), static_cast<unsigned>(q.candidates));
  }
}

json make_json(const LoadedCloud& in, const DecomposeParams& p, const Decomposer& d,
               const DecomposeCapacities& caps, const Run& run, double total_ms, bool images) {
  json j;
  j["command"] = "decompose";
  j["input"] = input_json(
      in, std::uint64_t{d.summary().points_rejected} + d.summary().points_over_capacity);
  json params = scan_params_json(p.scan);
  params["step_h_deg"] = json_number(p.step_h_deg);
  params["step_v_deg"] = json_number(p.step_v_deg);
  params["merge_angle_deg"] = json_number(p.merge_angle_deg);
  params["merge_overlap"] = json_number(p.merge_overlap);
  params["threads"] = run.threads;
  params["rotation"] = "R = Rz(h) * Ry(v); scanned along z' of p' = R^T p";
  j["params"] = params;
  j["status"] = to_string(run.status);
  j["summary"] = decompose_summary_json(d.summary());
  json c = capacities_json(caps.scan);
  c["max_candidates"] = caps.max_candidates;
  c["max_final_planes"] = caps.max_planes;
  c["max_mask_words"] = caps.max_mask_words;
  j["capacities"] = c;
  j["workspace_bytes"] = run.workspace_bytes;
  j["timing_ms"] = {{"load", in.load_ms},
                    {"decompose", run.sweep_ms},
                    {"per_orientation", d.summary().orientations ? run.sweep_ms / d.summary().orientations : 0.0},
                    {"images", run.images_ms},
                    {"total", total_ms}};
  json planes = json::array();
  for (const DecomposedPlane& q : d.planes()) planes.push_back(decomposed_json(q));
  j["planes"] = planes;
  if (images) j["images"] = run.images;
  return j;
}

/// A distinct colour per plane number.
Rgb plane_colour(unsigned k) {
  static const Rgb kColours[] = {{230, 25, 75},  {60, 180, 75},   {255, 225, 25}, {0, 130, 200},
                                 {245, 130, 48}, {145, 30, 180},  {70, 240, 240}, {240, 50, 230},
                                 {210, 245, 60}, {250, 190, 212}, {0, 128, 128},  {220, 190, 255}};
  return kColours[k % (sizeof kColours / sizeof kColours[0])];
}

/// Top view (x right, y up) of the cloud, points tinted by their plane, numbers at the centroids.
bool write_top_view(const LoadedCloud& in, const Decomposer& d, const std::string& path, std::string& error) {
  const CloudBox box = bounding_box(in.cloud.view());
  const float span = std::max(box.max_m.x() - box.min_m.x(), box.max_m.y() - box.min_m.y());
  const float px = std::max(span / 1000.0f, 1e-6f);
  const auto w = static_cast<std::uint32_t>((box.max_m.x() - box.min_m.x()) / px) + 41u;
  const auto h = static_cast<std::uint32_t>((box.max_m.y() - box.min_m.y()) / px) + 41u;
  RgbImage img(w, h, 0);
  auto at = [&](float x, float y, int& ix, int& iy) {
    ix = static_cast<int>((x - box.min_m.x()) / px) + 20;
    iy = static_cast<int>(h) - 1 - (static_cast<int>((y - box.min_m.y()) / px) + 20);
  };
  const Span<const std::int16_t> labels = d.labels();
  for (std::size_t i = 0; i < in.cloud.size(); ++i) {
    int ix = 0, iy = 0;
    at(in.cloud.xyz[3 * i], in.cloud.xyz[3 * i + 1], ix, iy);
    const Rgb c = i < labels.size() && labels[i] >= 0 ? plane_colour(static_cast<unsigned>(labels[i]))
                                                      : Rgb{110, 110, 110};
    fill_box(img, ix, iy, ix + 1, iy + 1, c);
  }
  for (const DecomposedPlane& q : d.planes()) {
    int ix = 0, iy = 0;
    at(q.centroid_m.x(), q.centroid_m.y(), ix, iy);
    const std::string label = std::to_string(q.stats.id);
    const Rgb bg{0, 0, 0};
    draw_text(img, ix - text_width(label, 2) / 2, iy - kGlyphHeight, label, 2, Rgb{255, 255, 255}, &bg);
  }
  const Rgb bg{0, 0, 0};
  draw_text(img, 4, 4, "TOP VIEW (X RIGHT, Y UP)  " + std::to_string(d.planes().size()) + " PLANES", 2,
            Rgb{255, 255, 255}, &bg);
  return write_png(path, img, error);
}

void write_images(const DecomposeOptions& o, const LoadedCloud& in, Decomposer& d, Run& run,
                  const Progress& progress) {
  const Stopwatch clock;
  std::string error;
  if (!create_images_dir(o.images_dir, error)) fail(error);
  progress.note("writing images to %s", o.images_dir.c_str());
  std::vector<std::uint64_t> words;
  for (const DecomposedPlane& q : d.planes()) {
    words.assign(BitImage::words_for(q.stats.image_width, q.stats.image_height), 0);
    BitImage img;
    if (d.render_plane(q.stats.id, Span<std::uint64_t>(words), img) != Status::kOk) {
      fail(o.images_dir + ": cannot render plane " + std::to_string(q.stats.id));
    }
    char name[32];
    std::snprintf(name, sizeof name, "/plane_%03u.png", static_cast<unsigned>(q.stats.id));
    const std::string path = o.images_dir + name;
    if (!write_png(path, img, false, error)) fail(error);
    run.images.push_back(path);
  }
  const std::string top = o.images_dir + "/top_view.png";
  if (!write_top_view(in, d, top, error)) fail(error);
  run.images.push_back(top);
  run.images_ms = clock.ms();
}

void run_decompose(const DecomposeOptions& o) {
  const Stopwatch total;
  check_options(o);
  sim::Units units = sim::Units::kMetres;
  if (std::string error; !parse_units_option(o.units, units, error)) fail(error);
  const Progress progress = Progress::from_flags(o.progress, o.quiet);

  LoadedCloud in;
  std::string error;
  if (!load_cloud(o.file, units, progress, in, error)) fail(error);
  decimate_cloud(in, o.decimate);
  const DecomposeParams params = params_from(o);
  if (validate(params) != Status::kOk) fail("parameters out of range");
  DecomposeCapacities caps;
  if (!decompose_capacities(in, params, caps, error)) fail(error);

  Run run;
  run.threads = o.threads != 0 ? o.threads : std::max(1u, std::thread::hardware_concurrency());
  sim::ParallelDecomposer pd(caps, run.threads);
  if (!pd.ok()) fail(in.path + ": no valid workspace for this cloud and these parameters");
  run.workspace_bytes = pd.workspace_bytes();
  progress.note("decomposing %zu points over %u orientations on %u threads", in.cloud.size(),
                make_orientation_grid(params.step_h_deg, params.step_v_deg)->count(), run.threads);
  const Stopwatch sweep;  // the workspaces exist: time the decomposition alone
  run.status = pd.run(in.cloud.view(), params);
  run.sweep_ms = sweep.ms();
  Decomposer& d = pd.result();
  const DecomposeSummary& s = d.summary();
  if (run.status != Status::kOk && run.status != Status::kResourceExhausted) {
    fail(in.path + ": decomposition failed: " + to_string(run.status));
  }
  progress.note("%u planes in %.1f ms", s.planes, run.sweep_ms);
  if (run.status == Status::kResourceExhausted) {
    std::fprintf(stderr,
                 "levelscan decompose: warning: %s: a capacity ran out (points over capacity %u, "
                 "scans exhausted %u, candidates dropped %u, planes dropped %u); results are partial\n",
                 in.path.c_str(), s.points_over_capacity, s.scans_exhausted, s.candidates_dropped,
                 s.planes_dropped);
  }
  if (!o.images_dir.empty()) write_images(o, in, d, run, progress);
  if (o.json) {
    std::printf("%s\n", make_json(in, params, d, caps, run, total.ms(), !o.images_dir.empty()).dump(2).c_str());
  } else {
    print_text(in, params, d, run);
  }
  if (std::fflush(stdout) != 0) fail("cannot write the output");
}

}  // namespace

void add_decompose_command(CLI::App& app) {
  auto o = std::make_shared<DecomposeOptions>();
  CLI::App* cmd = app.add_subcommand(
      "decompose", "Decompose a whole cloud into planes over orientations (paper 2.4, Table 1)");
  cmd->footer(
      "Every orientation R(h; v) = Rz(h) Ry(v), h over [0, 360) and v over [0, 180) in the given\n"
      "steps, is one level scan along z' of the cloud p' = R^T p; each point keeps the largest\n"
      "plane it was part of (Eq. 10) and the same surface seen from neighbouring orientations\n"
      "is merged into one plane. Table 1's columns are in the frame R(h; v) where a plane was\n"
      "found; the normal (facing the origin) and centroid are in the file's frame. Defaults\n"
      "(lvlS 3 cm, qD 4 cm) suit scans with samples a few cm apart; output is metres and m2\n"
      "whatever --units. Exit status 0 on success, non-zero with a one-line message otherwise.");
  cmd->add_option("FILE", o->file, "point file: PCD, PLY, XYZ or CSV (format sniffed)")->required();
  cmd->add_option("--step-h", o->step_h_deg, "horizontal step, degrees (0, 360]")->default_val(o->step_h_deg);
  cmd->add_option("--step-v", o->step_v_deg, "vertical step, degrees (0, 180]")->default_val(o->step_v_deg);
  cmd->add_option("--lvlS", o->lvlS_m, "level step lvlS, m: half-width of a level, max std along it")
      ->default_val(o->lvlS_m);
  cmd->add_option("--lvlRS", o->lvlRS, "level range step lvlRS (>= 1)")->default_val(o->lvlRS);
  cmd->add_option("--qD", o->qD_m, "pixel size of the level images, m")->default_val(o->qD_m);
  cmd->add_option("--close", o->close_px, "close radius, pixels")->default_val(o->close_px);
  cmd->add_option("--open", o->open_px, "open radius, pixels")->default_val(o->open_px);
  cmd->add_option("--fill-holes", o->fill_holes_m2, "fill enclosed holes up to this area, m2 (0 off)")
      ->default_val(o->fill_holes_m2);
  cmd->add_option("--min-area", o->min_area_m2, "smallest plane, m2")->default_val(o->min_area_m2);
  cmd->add_option("--min-points", o->min_points, "fewest points of a plane")->default_val(o->min_points);
  cmd->add_option("--merge-angle", o->merge_angle_deg, "normals further apart never merge, degrees")
      ->default_val(o->merge_angle_deg);
  cmd->add_option("--merge-overlap", o->merge_overlap, "share of a candidate's points on a plane to join it")
      ->default_val(o->merge_overlap);
  cmd->add_option("--threads", o->threads, "worker threads (0: one per core)")->default_val(o->threads);
  cmd->add_option("--units", o->units, "length unit of the file's coordinates")
      ->check(CLI::IsMember({"m", "cm", "mm"}))
      ->default_str("m");
  cmd->add_option("--decimate", o->decimate, "keep every Nth point of the file (clouds beyond the core's point limit)")
      ->check(CLI::Range(1u, 1000000u))
      ->default_val(1);
  cmd->add_flag("--json", o->json, "print one JSON object instead of the table");
  cmd->add_option("--images", o->images_dir, "write plane_NNN.png and top_view.png into DIR")
      ->type_name("DIR");
  cmd->add_flag("--progress", o->progress, "progress notes on stderr (default: when a terminal)");
  cmd->add_flag("--quiet", o->quiet, "no progress notes");
  cmd->callback([o] { run_decompose(*o); });
}

}  // namespace levelscan::tools
