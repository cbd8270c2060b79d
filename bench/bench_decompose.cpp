// The decomposition of the 12,500-point paper-like cloud at 5 degree steps (2,592 orientations)
// in <= 1 s: issue 7 asks it of one core (Decomposer::run on one thread), issue 6 of this machine
// using both its cores (sim::ParallelDecomposer, 2 threads, wall time). Both against one plain pass
// over the same points.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "levelscan/core/decompose.hpp"
#include "levelscan/sim/parallel_decomposer.hpp"
#include "paper_cloud.hpp"   // tests/decompose: the paper-like cloud (section 3, Table 1)
#include "paper_params.hpp"  // tests/decompose: the decomposition tests' parameters for it
#include "support/bench_report.hpp"
#include "support/plain_pass.hpp"

namespace levelscan::bench {
namespace {

/// The cloud in metres, as `levelscan decompose --units cm` hands it to the engine.
const std::vector<float>& paper_cloud_m() {
  static const std::vector<float> xyz = testing::to_metres(testing::make_paper_cloud().xyz_cm);
  return xyz;
}

CloudView paper_view() {
  const std::vector<float>& xyz = paper_cloud_m();
  return CloudView::interleaved(xyz.data(), xyz.size() / 3);
}

void decompose(benchmark::State& state, const std::string& name, float step_deg) {
  const CloudView cloud = paper_view();
  Decomposer d(testing::caps_for(cloud.size()));
  const DecomposeParams params = testing::paper_params(step_deg);
  if (d.run(cloud, params) != Status::kOk) {
    state.SkipWithError(("decompose failed: " + std::string(to_string(d.summary().status))).c_str());
    return;
  }
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    const Status s = d.run(cloud, params);
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  state.counters["planes"] = static_cast<double>(d.summary().planes);
  state.counters["orientations"] = static_cast<double>(d.summary().orientations);
  state.counters["ws_MiB"] = static_cast<double>(d.workspace_bytes()) / (1024.0 * 1024.0);
  times.publish(state, cloud.size());
}

/// Two threads: the CPU time of the calling thread misses the workers', so wall time is what
/// this one reports in its "median" column (see the note).
void decompose_mt(benchmark::State& state, const std::string& name, float step_deg) {
  const CloudView cloud = paper_view();
  sim::ParallelDecomposer pd(testing::caps_for(cloud.size()), 2);
  const DecomposeParams params = testing::paper_params(step_deg);
  if (pd.run(cloud, params) != Status::kOk) {
    state.SkipWithError("parallel decompose failed");
    return;
  }
  IterationTimes times(name, IterationTimes::Clock::kWall);
  for (auto _ : state) {
    times.start();
    const Status s = pd.run(cloud, params);
    benchmark::DoNotOptimize(s);
    times.stop();
  }
  state.counters["planes"] = static_cast<double>(pd.result().summary().planes);
  times.publish(state, cloud.size());
}

void register_all() {
  add("plain/paper_cloud", "",
      [](benchmark::State& st) { time_plain_pass(st, "plain/paper_cloud", paper_view()); });
  for (float step : {10.0f, 5.0f}) {
    const std::string s = "decompose/paper_cloud:step" + std::to_string(static_cast<int>(step));
    add(s, "plain/paper_cloud", [s, step](benchmark::State& st) { decompose(st, s, step); })
        ->Iterations(step < 6 ? 3 : 10);
  }
  set_goal("decompose/paper_cloud:step5", 1000.0, 0);
  const std::string mt = "decompose_2threads/paper_cloud:step5";
  add(mt, "plain/paper_cloud", [mt](benchmark::State& st) { decompose_mt(st, mt, 5.0f); })
      ->Iterations(3)
      ->UseRealTime();
  set_goal(mt, 1000.0, 0);
  add_note("decompose: Decomposer::run (begin, every orientation, finish) of the paper-like cloud "
           "(tests/decompose/paper_cloud.hpp, 12,4xx points); decompose_2threads: "
           "sim::ParallelDecomposer with 2 threads, its times are wall-clock.");
}

}  // namespace
}  // namespace levelscan::bench

LEVELSCAN_BENCH_MAIN(register_all, "bench_decompose")
