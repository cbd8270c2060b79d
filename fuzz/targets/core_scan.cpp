// Bytes -> ScanParams and points -> LevelScanner::scan on a small fixed workspace (so capacities
// run out often). Invariants in core_checks.hpp: status is a known value, planes <= capacity,
// labels in range, counters consistent, no NaN/Inf in any plane statistic.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "cloud_source.hpp"
#include "core_checks.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace levelscan;
  FuzzedDataProvider in(data, size);
  // Small capacities: levels, pixels, components and planes all run out on some inputs.
  static LevelScanner scanner(Capacities{2048, 1u << 16, 512, 16, 64, 64});
  static std::vector<float> xyz;
  const ScanParams params = fuzz::take_params(in);
  // Never a null data(): CloudView::interleaved(nullptr, 0) is its own finding (see
  // tests/robustness/core_robustness_test.cpp); here the fuzzer looks past it.
  xyz.reserve(3 * 2300);
  fuzz::take_points(in, 2300, xyz);
  const bool finite_params = std::isfinite(params.lvlS_m) && std::isfinite(params.qD_m) &&
                             std::isfinite(params.lvlRS);
  const std::size_t n = xyz.size() / 3;
  const Status s = scanner.scan(CloudView::interleaved(xyz.data(), n), params);
  fuzz::check_scan(scanner, s, n, params, finite_params);
  // A second scan of the same input on the same workspace gives the same table (no stale state).
  if (s == Status::kOk && n > 0) {
    const std::uint32_t planes = scanner.summary().planes;
    const Status again = scanner.scan(CloudView::interleaved(xyz.data(), n), params);
    FUZZ_CHECK(again == s && scanner.summary().planes == planes, "scans are repeatable");
  }
  // rescan() with other pixels, kernels and limits sweeps the kept sort again: the same table as
  // a scan of the same points with those parameters (the forward view's fine pass relies on it).
  if (s == Status::kOk && n > 0) {
    ScanParams q = params;
    q.qD_m = fuzz::take_float(in, {0.01f, 0.05f, 0.003f, 0.2f});
    q.close_px = in.ConsumeIntegralInRange<int>(0, 3);
    q.open_px = in.ConsumeIntegralInRange<int>(0, 3);
    q.fill_holes_max_m2 = fuzz::take_float(in, {0.0f, 0.01f});
    q.min_area_m2 = fuzz::take_float(in, {0.0f, 0.02f});
    q.spacing_m = fuzz::take_float(in, {0.0f, 0.01f});
    q.label_points = in.ConsumeBool();
    const Status r = scanner.rescan(q);
    if (r == Status::kOk || r == Status::kResourceExhausted) {
      static std::vector<PlaneStats> kept;
      kept.assign(scanner.planes().begin(), scanner.planes().end());
      const ScanSummary rs = scanner.summary();
      const Status f = scanner.scan(CloudView::interleaved(xyz.data(), n), q);
      const ScanSummary& fs = scanner.summary();
      FUZZ_CHECK(f == r && fs.planes == rs.planes && fs.points_in == rs.points_in &&
                     fs.points_unscanned == rs.points_unscanned && fs.points_in_planes == rs.points_in_planes,
                 "rescan gives a scan's summary");
      for (std::size_t i = 0; i < kept.size() && i < scanner.planes().size(); ++i) {
        const PlaneStats& a = kept[i];
        const PlaneStats& b = scanner.planes()[i];
        FUZZ_CHECK(a.level_m == b.level_m && a.area_m2 == b.area_m2 && a.points == b.points &&
                       a.pixels == b.pixels && a.mean_m == b.mean_m,
                   "rescan gives a scan's planes");
      }
    }
  }
  return 0;
}
