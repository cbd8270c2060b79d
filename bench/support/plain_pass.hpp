#pragma once
/// The memory-speed floor every benchmark is compared with: one plain pass over the same points
/// that sums their coordinates (what computing a centroid costs), read through the same view.
#include <cstddef>
#include <string>

#include <benchmark/benchmark.h>

#include "levelscan/core/cloud_view.hpp"
#include "bench_report.hpp"

namespace levelscan::bench {

/// Sums of x, y and z over `cloud` (double accumulators, one pass, in input order).
struct CoordinateSums {
  double x = 0, y = 0, z = 0;
};

inline CoordinateSums plain_pass(const CloudView& cloud) {
  CoordinateSums s;
  const std::size_t n = cloud.size();
  for (std::size_t i = 0; i < n; ++i) {
    s.x += static_cast<double>(cloud.x(i));
    s.y += static_cast<double>(cloud.y(i));
    s.z += static_cast<double>(cloud.z(i));
  }
  return s;
}

/// The baseline benchmark: plain_pass over `cloud` every iteration, each timed and filed under
/// `name` (IterationTimes).
inline void time_plain_pass(benchmark::State& state, const std::string& name,
                            const CloudView& cloud) {
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    CoordinateSums s = plain_pass(cloud);
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  times.publish(state, cloud.size());
}

}  // namespace levelscan::bench
