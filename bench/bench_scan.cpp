// The level-scan engine (issue 2 "Speed", issue 7): a full X sweep of a 200k-point forward-view
// scan of a room with a wall and a door, against one plain pass over the same points, in one run;
// scaling with the point count (10k..2M) and with the pixel size qD (5 cm..5 mm).
//
//   bench_scan                                   everything, 5 repetitions, summary at the end
//   bench_scan --benchmark_filter='points:200000$'   the headline pair only
#include <cstdio>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <benchmark/benchmark.h>

#include "levelscan/core/level_scanner.hpp"
#include "support/bench_report.hpp"
#include "support/plain_pass.hpp"
#include "support/room_scan.hpp"

namespace levelscan::bench {
namespace {

constexpr std::size_t kHeadlinePoints = 200'000;
const std::vector<std::size_t> kPointCounts = {10'000,  20'000,  50'000,    100'000,
                                               200'000, 500'000, 1'000'000, 2'000'000};
const std::vector<double> kQdMm = {50, 40, 30, 20, 15, 10, 7.5, 5};

std::string points_name(const char* what, std::size_t n) {
  return std::string(what) + "/points:" + std::to_string(n);
}

/// The sweep's parameters: the engine's defaults (axis X, lvlS 3 cm, lvlRS 3, qD 2 cm, close and
/// open of one pixel), with a given qD.
ScanParams sweep_params(float qd_m) {
  ScanParams p;
  p.axis = Axis::kX;
  p.qD_m = qd_m;
  return p;
}

Capacities caps_for(std::size_t points) {
  Capacities c;
  c.max_points = std::max<std::uint32_t>(c.max_points, static_cast<std::uint32_t>(points));
  c.max_image_pixels = 1u << 21;
  return c;
}

/// The scan as the forward view and the decomposition run it, through scan(cloud, params, R),
/// which rotates inside its passes. R is the identity so that the scene, and so every level and
/// plane, is the sweep's own: the difference to `sweep` is the rotation's cost alone.
Status scan_turned(LevelScanner& scanner, const CloudView& view, const ScanParams& params) {
  return scanner.scan(view, params, Eigen::Matrix3f::Identity());
}

void sweep(benchmark::State& state, const std::string& name, std::size_t n, float qd_m,
           bool rotated = false) {
  const RoomScan& scan = cached_room_scan(n);
  LevelScanner scanner(caps_for(scan.size()));
  const ScanParams params = sweep_params(qd_m);
  auto run = [&] {
    return rotated ? scan_turned(scanner, scan.view(), params) : scanner.scan(scan.view(), params);
  };
  if (run() != Status::kOk) {  // warm-up, and a check
    state.SkipWithError(("scan failed: " + std::string(to_string(scanner.summary().status))).c_str());
    return;
  }
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    const Status s = run();
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  state.counters["planes"] = static_cast<double>(scanner.summary().planes);
  state.counters["levels"] = static_cast<double>(scanner.summary().levels);
  times.publish(state, scan.size());
}

void register_all() {
  for (std::size_t n : kPointCounts) {
    const std::string p = points_name("plain", n), s = points_name("sweep", n);
    add(p, "", [p, n](benchmark::State& st) { time_plain_pass(st, p, cached_room_scan(n).view()); });
    add(s, p, [s, n](benchmark::State& st) { sweep(st, s, n, 0.02f); });
  }
  set_goal(points_name("sweep", kHeadlinePoints), 2.0, 10.0);
  const std::string base = points_name("plain", kHeadlinePoints);
  const std::string turned = points_name("sweep_rotated", kHeadlinePoints);
  add(turned, base, [turned](benchmark::State& st) { sweep(st, turned, kHeadlinePoints, 0.02f, true); });
  for (double qd_mm : kQdMm) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "sweep/qD_mm:%g", qd_mm);
    const std::string s = buf;
    const float qd = static_cast<float>(qd_mm * 1e-3);
    add(s, base, [s, qd](benchmark::State& st) { sweep(st, s, kHeadlinePoints, qd); });
  }
  add_note("sweep: LevelScanner::scan, axis X, lvlS 3 cm, lvlRS 3, close/open 1 px, qD 2 cm unless "
           "named; sweep_rotated: the same through scan(cloud, params, R) with R = identity (the "
           "rotation's own cost); plain: one pass summing x, y, z (double) through the same "
           "CloudView.");
}

}  // namespace
}  // namespace levelscan::bench

LEVELSCAN_BENCH_MAIN(register_all, "bench_scan")
