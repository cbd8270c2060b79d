// The product's real job (issue 7): ForwardView::analyse -- the auto-tuning coarse pass, the fine
// pass and the wall/door search -- on the generated 200k-point room scan, on each bundled scan
// (sim/data/*.pcd), and scaled from 10k to 2M points; each against one plain pass.
#include <algorithm>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "levelscan/sim/point_io.hpp"
#include "support/bench_report.hpp"
#include "support/plain_pass.hpp"
#include "support/room_scan.hpp"

#ifndef LEVELSCAN_SIM_DATA_DIR
#define LEVELSCAN_SIM_DATA_DIR "sim/data"
#endif

namespace levelscan::bench {
namespace {

const std::vector<std::size_t> kPointCounts = {10'000,  20'000,  50'000,    100'000,
                                               200'000, 500'000, 1'000'000, 2'000'000};

Capacities caps_for(std::size_t points) {
  Capacities c;
  c.max_points = std::max<std::uint32_t>(c.max_points, static_cast<std::uint32_t>(points));
  return c;
}

void forward(benchmark::State& state, const std::string& name, const CloudView& cloud,
             bool self_align) {
  ForwardView fv(caps_for(cloud.size()));
  ForwardParams params;  // auto-tuned, as the firmware and `levelscan scan` run it
  params.self_align = self_align;
  ForwardResult result;
  if (fv.analyse(cloud, params, result) != Status::kOk) {  // warm-up, and a check
    state.SkipWithError("ForwardView::analyse failed");
    return;
  }
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    const Status s = fv.analyse(cloud, params, result);
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  state.counters["wall_m2"] = static_cast<double>(result.wall.area_m2);
  state.counters["door_m2"] = static_cast<double>(result.door.area_m2);
  state.counters["align_scans"] = static_cast<double>(result.align_scans);
  state.counters["qD_mm"] = static_cast<double>(result.used.qD_m) * 1e3;
  state.counters["ws_MiB"] = static_cast<double>(fv.workspace_bytes()) / (1024.0 * 1024.0);
  times.publish(state, cloud.size());
}

/// The forward view's fine pass alone: one LevelScanner::scan of the points with the parameters
/// the analysis chose (ForwardResult::used, with no self-alignment). No forward view can take
/// less while it needs that pass; the goal's gap is measured against it.
void fine_sweep(benchmark::State& state, const std::string& name, const CloudView& cloud) {
  const Capacities caps = caps_for(cloud.size());
  ForwardView fv(caps);
  ForwardParams params;
  params.self_align = false;
  ForwardResult result;
  if (fv.analyse(cloud, params, result) != Status::kOk) {
    state.SkipWithError("ForwardView::analyse failed");
    return;
  }
  LevelScanner scanner(caps);
  if (scanner.scan(cloud, result.used) != Status::kOk) {  // warm-up, and a check
    state.SkipWithError("LevelScanner::scan failed");
    return;
  }
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    const Status s = scanner.scan(cloud, result.used);
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  state.counters["qD_mm"] = static_cast<double>(result.used.qD_m) * 1e3;
  state.counters["planes"] = static_cast<double>(scanner.planes().size());
  times.publish(state, cloud.size());
}

/// plain/<tag>, forward/<tag> (defaults: self-alignment on) and forward_noalign/<tag>.
void add_pair(const std::string& tag, std::function<CloudView()> cloud) {
  const std::string p = "plain/" + tag, f = "forward/" + tag, g = "forward_noalign/" + tag;
  add(p, "", [p, cloud](benchmark::State& st) { time_plain_pass(st, p, cloud()); });
  add(f, p, [f, cloud](benchmark::State& st) { forward(st, f, cloud(), true); });
  add(g, p, [g, cloud](benchmark::State& st) { forward(st, g, cloud(), false); });
}

void register_all() {
  for (std::size_t n : kPointCounts) {
    add_pair("points:" + std::to_string(n), [n] { return cached_room_scan(n).view(); });
  }
  add("fine_sweep/points:200000", "plain/points:200000", [](benchmark::State& st) {
    fine_sweep(st, "fine_sweep/points:200000", cached_room_scan(200'000).view());
  });
  set_goal("forward/points:200000", 2.0, 10.0);
  set_goal("forward_noalign/points:200000", 2.0, 10.0);

  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(LEVELSCAN_SIM_DATA_DIR, ec)) {
    if (e.path().extension() == ".pcd") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  static std::vector<sim::PointCloud> clouds;  // stable: reserved before any pointer is taken
  clouds.reserve(files.size());
  for (const auto& path : files) {
    sim::ReadResult r = sim::read_points(path.string());
    if (!r.ok()) {
      add_note("skipped " + path.string() + ": " + r.error);
      continue;
    }
    clouds.push_back(std::move(r.cloud));
    const sim::PointCloud* c = &clouds.back();
    add_pair("file:" + path.stem().string(), [c] { return c->view(); });
  }
  add_note("forward: ForwardView::analyse with default ForwardParams (self-alignment search, "
           "auto_tune coarse pass, fine pass, wall and door); forward_noalign: the same with "
           "self_align off; fine_sweep: the fine pass alone (LevelScanner::scan with the "
           "parameters forward_noalign chose); plain: one pass summing x, y, z through the same view.");
}

}  // namespace
}  // namespace levelscan::bench

LEVELSCAN_BENCH_MAIN(register_all, "bench_forward")
