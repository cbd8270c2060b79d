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
  return 0;
}
