// `levelscan bench [FILE...]`: the performance figures of issue 7 measured on the machine it runs
// on, in one run: per scan the forward view (wall and door, ForwardView::analyse) and the
// decomposition, each with its median and worst time over --repetitions runs, as a ratio to one
// plain pass over the same points (summing x, y, z: the memory-speed floor) and in points per
// second; then the workspace sizes for the configured capacities and the peak resident memory.
// Times are CPU time of the benchmarking thread (other load on the machine does not count); the
// median wall-clock time is shown beside them.
#include <sys/resource.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include <CLI/CLI.hpp>

#include "cloud_input.hpp"
#include "commands.hpp"
#include "levelscan/core/decompose.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "progress.hpp"

namespace levelscan::tools {

namespace {

struct BenchOptions {
  std::vector<std::string> files;
  std::string data_dir = "sim/data";
  unsigned repetitions = 10;
  unsigned decompose_repetitions = 3;
  float decompose_step_deg = 5.0f;
  std::uint32_t decompose_points = 12'500;
  bool no_decompose = false;
  std::uint32_t capacity_points = kDefaultMaxPoints;
  std::string units = "m";
  bool progress = false, quiet = false;
};

[[noreturn]] void fail(const std::string& message, int code = 1) {
  std::fprintf(stderr, "levelscan bench: %s\n", message.c_str());
  throw CLI::RuntimeError(code);
}

std::int64_t thread_cpu_ns() {
  struct timespec ts {};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// CPU and wall milliseconds of each run of one job.
struct Times {
  std::vector<double> cpu_ms, wall_ms;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}
double worst(const std::vector<double>& v) {
  return v.empty() ? 0 : *std::max_element(v.begin(), v.end());
}

/// Runs `job` once untimed (warm-up: first touch of the workspace), then `n` times timed. A job
/// returning a non-kOk status stops the command with `what` in the message.
template <typename F>
Times time_runs(unsigned n, const std::string& what, F&& job) {
  if (const Status s = job(); s != Status::kOk && s != Status::kResourceExhausted) {
    fail(what + ": " + to_string(s));
  }
  Times t;
  for (unsigned i = 0; i < n; ++i) {
    const auto w0 = std::chrono::steady_clock::now();
    const std::int64_t c0 = thread_cpu_ns();
    const Status s = job();
    const std::int64_t c1 = thread_cpu_ns();
    const auto w1 = std::chrono::steady_clock::now();
    if (s != Status::kOk && s != Status::kResourceExhausted) fail(what + ": " + to_string(s));
    t.cpu_ms.push_back(static_cast<double>(c1 - c0) * 1e-6);
    t.wall_ms.push_back(std::chrono::duration<double, std::milli>(w1 - w0).count());
  }
  return t;
}

/// One plain pass summing the coordinates, the floor every job is compared with.
double plain_pass(const CloudView& cloud) {
  double sx = 0, sy = 0, sz = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    sx += static_cast<double>(cloud.x(i));
    sy += static_cast<double>(cloud.y(i));
    sz += static_cast<double>(cloud.z(i));
  }
  return sx + sy + sz;
}

/// Median CPU time of the plain pass: enough runs (at least 20, about 50 ms) for a stable median.
double plain_ms(const CloudView& cloud) {
  volatile double sink = 0;
  std::vector<double> ms;
  double total = 0;
  for (int i = 0; i < 2000 && (i < 20 || total < 50.0); ++i) {
    const std::int64_t c0 = thread_cpu_ns();
    sink = sink + plain_pass(cloud);
    const double d = static_cast<double>(thread_cpu_ns() - c0) * 1e-6;
    ms.push_back(d);
    total += d;
  }
  return median(ms);
}

struct Row {
  std::string job, file;
  std::size_t points = 0;
  double median_ms = 0, worst_ms = 0, wall_ms = 0, plain_ms = 0;
  std::string note;
};

void print_rows(const std::vector<Row>& rows, unsigned reps, unsigned dreps) {
  std::printf("%-10s %-22s %8s %10s %10s %10s %9s %9s %10s  %s\n", "job", "scan", "points",
              "median ms", "worst ms", "wall ms", "plain ms", "x plain", "Mpoints/s", "");
  for (const Row& r : rows) {
    const double ratio = r.plain_ms > 0 ? r.median_ms / r.plain_ms : 0;
    const double mpts = r.median_ms > 0 ? static_cast<double>(r.points) / (r.median_ms * 1e3) : 0;
    std::printf("%-10s %-22s %8zu %10.3f %10.3f %10.3f %9.3f %9.1f %10.3g  %s\n", r.job.c_str(),
                r.file.c_str(), r.points, r.median_ms, r.worst_ms, r.wall_ms, r.plain_ms, ratio,
                mpts, r.note.c_str());
  }
  std::printf("median and worst: CPU time of one thread over %u runs (forward) and %u runs "
              "(decompose), after one untimed warm-up run; wall ms: median wall-clock time.\n",
              reps, dreps);
}

std::vector<std::string> default_files(const std::string& dir) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".pcd") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

double mib(std::size_t bytes) { return static_cast<double>(bytes) / (1024.0 * 1024.0); }

void run_bench(const BenchOptions& o) {
  sim::Units units = sim::Units::kMetres;
  if (std::string error; !parse_units_option(o.units, units, error)) fail(error);
  if (o.repetitions < 1 || o.repetitions > 100000) fail("--repetitions must be 1..100000");
  if (o.decompose_repetitions < 1 || o.decompose_repetitions > 1000) {
    fail("--decompose-repetitions must be 1..1000");
  }
  if (o.capacity_points < 1 || o.capacity_points > kMaxPointsLimit) {
    fail("--capacity must be 1.." + std::to_string(kMaxPointsLimit) + " points");
  }
  if (o.decompose_points < 1) fail("--decompose-points must be >= 1");
  DecomposeParams dparams;
  dparams.step_h_deg = dparams.step_v_deg = o.decompose_step_deg;
  if (!o.no_decompose && validate(dparams) != Status::kOk) {
    fail("--decompose-step must be a number in (0, 180] degrees");
  }
  const std::vector<std::string> files = o.files.empty() ? default_files(o.data_dir) : o.files;
  if (files.empty()) {
    fail("no scans: give point files, or --data DIR with .pcd files (default sim/data, "
         "run from the repository root)");
  }
  const Progress progress = Progress::from_flags(o.progress, o.quiet);

  Capacities caps;
  caps.max_points = o.capacity_points;
  std::vector<Row> rows;
  for (const std::string& path : files) {
    LoadedCloud in;
    std::string error;
    if (!load_cloud(path, units, progress, in, error)) fail(error);
    const CloudView cloud = in.cloud.view();
    const std::string name = std::filesystem::path(path).stem().string();
    if (cloud.size() > caps.max_points) {
      fail(path + ": " + std::to_string(cloud.size()) + " points exceed --capacity " +
           std::to_string(caps.max_points));
    }
    const double plain = plain_ms(cloud);

    progress.note("%s: forward view, %u runs", name.c_str(), o.repetitions);
    auto fv = std::make_unique<ForwardView>(caps);
    const ForwardParams fparams;
    ForwardResult result;
    const Times ft = time_runs(o.repetitions, path + ": forward view",
                               [&] { return fv->analyse(cloud, fparams, result); });
    char note[160];
    std::snprintf(note, sizeof note, "wall %.3f m2, door %s %.3f m2",
                  static_cast<double>(result.wall.area_m2),
                  result.door.kind == DoorKind::kNone ? "none" : "found",
                  static_cast<double>(result.door.area_m2));
    rows.push_back({"forward", name, cloud.size(), median(ft.cpu_ms), worst(ft.cpu_ms),
                    median(ft.wall_ms), plain, note});
    fv.reset();

    if (o.no_decompose) continue;
    // Every k-th point, so the decomposition sees at most decompose_points (a full 200k-point
    // scan at 5 degrees is 2,592 full scans; the paper's example has 12,500 points).
    const std::size_t k = (cloud.size() + o.decompose_points - 1) / o.decompose_points;
    const CloudView sub(cloud.channel(Axis::kX), cloud.channel(Axis::kY), cloud.channel(Axis::kZ),
                        cloud.size() / k, cloud.stride() * k);
    DecomposeCapacities dcaps;
    dcaps.scan.max_points = static_cast<std::uint32_t>(std::max<std::size_t>(sub.size(), 1));
    auto d = std::make_unique<Decomposer>(dcaps);
    progress.note("%s: decomposition of %zu points, %u runs", name.c_str(), sub.size(),
                  o.decompose_repetitions);
    const Times dt = time_runs(o.decompose_repetitions, path + ": decomposition",
                               [&] { return d->run(sub, dparams); });
    std::snprintf(note, sizeof note, "%g deg steps, %u orientations, every %zu%s point, %u planes",
                  static_cast<double>(o.decompose_step_deg), d->summary().orientations, k,
                  k == 1 ? "st" : k == 2 ? "nd" : k == 3 ? "rd" : "th", d->summary().planes);
    rows.push_back({"decompose", name, sub.size(), median(dt.cpu_ms), worst(dt.cpu_ms),
                    median(dt.wall_ms), plain_ms(sub), note});
  }
  print_rows(rows, o.repetitions, o.decompose_repetitions);

  const LevelScanner scanner(caps);
  const ForwardView forward(caps);
  DecomposeCapacities dcaps;
  dcaps.scan = caps;
  const Decomposer decomposer(dcaps);
  std::printf("\nworkspace for %u points, %u image pixels, %u planes, %u levels:\n",
              caps.max_points, caps.max_image_pixels, caps.max_planes, caps.max_levels);
  std::printf("  LevelScanner::workspace_bytes  %10zu  (%.2f MiB)\n", scanner.workspace_bytes(),
              mib(scanner.workspace_bytes()));
  std::printf("  ForwardView::workspace_bytes   %10zu  (%.2f MiB)\n", forward.workspace_bytes(),
              mib(forward.workspace_bytes()));
  std::printf("  Decomposer::workspace_bytes    %10zu  (%.2f MiB)\n", decomposer.workspace_bytes(),
              mib(decomposer.workspace_bytes()));
  struct rusage ru {};
  if (getrusage(RUSAGE_SELF, &ru) == 0) {
    std::printf("peak resident memory of this process (ru_maxrss): %.1f MiB\n",
                static_cast<double>(ru.ru_maxrss) / 1024.0);
  }
}

}  // namespace

void add_bench_command(CLI::App& app) {
  auto o = std::make_shared<BenchOptions>();
  CLI::App* cmd = app.add_subcommand(
      "bench", "Measure the forward view and the decomposition on this machine");
  cmd->footer(
      "Per scan: the forward view (wall and door) and the decomposition, median and worst time\n"
      "over the runs, as a ratio to one plain pass over the same points, and points per second;\n"
      "then the workspace sizes for the configured capacities and the peak resident memory.\n"
      "The decomposition runs on every k-th point (at most --decompose-points).\n"
      "Without files: every .pcd in --data (default sim/data, the bundled scans).");
  cmd->add_option("FILE", o->files, "point files (PCD, PLY, XYZ, CSV); default: --data/*.pcd");
  cmd->add_option("--data", o->data_dir, "folder of .pcd scans used when no FILE is given")
      ->default_val(o->data_dir);
  cmd->add_option("--repetitions,-n", o->repetitions, "timed runs of the forward view per scan")
      ->default_val(o->repetitions);
  cmd->add_option("--decompose-repetitions", o->decompose_repetitions,
                  "timed runs of the decomposition per scan")
      ->default_val(o->decompose_repetitions);
  cmd->add_option("--decompose-step", o->decompose_step_deg, "orientation step, degrees (h and v)")
      ->default_val(o->decompose_step_deg);
  cmd->add_option("--decompose-points", o->decompose_points,
                  "most points the decomposition sees (every k-th point)")
      ->default_val(o->decompose_points);
  cmd->add_flag("--no-decompose", o->no_decompose, "forward view only");
  cmd->add_option("--capacity", o->capacity_points, "workspace point capacity")
      ->default_val(o->capacity_points);
  cmd->add_option("--units", o->units, "length unit of the files' coordinates")
      ->check(CLI::IsMember({"m", "cm", "mm"}))
      ->default_str("m");
  cmd->add_flag("--progress", o->progress, "progress notes on stderr (default: when a terminal)");
  cmd->add_flag("--quiet", o->quiet, "no progress notes");
  cmd->callback([o] { run_bench(*o); });
}

}  // namespace levelscan::tools
