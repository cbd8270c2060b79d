#pragma once
/// Shared harness of the levelscan benchmarks: per-iteration CPU times (so the worst case is
/// reported, not only means; CPU time so that other load on the machine does not count), benchmarks registered with a baseline, and a summary printed after the run:
///
///   name                      points   median ms   p99 ms   worst ms   Mpoints/s   x baseline
///   sweep/points:200000       200000       1.234    1.398      1.456       162.1     9.8 x plain/points:200000
///
/// Google Benchmark's own output (means per repetition) comes first and stays unchanged.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

namespace levelscan::bench {

/// CPU time of the calling thread in nanoseconds (CLOCK_THREAD_CPUTIME_ID): what one core
/// spends, unaffected by other processes on a shared machine (wall time is also reported).
std::int64_t thread_cpu_ns();

/// Times each iteration of one benchmark's loop (thread CPU time and wall time); publish() files
/// the samples under its name.
class IterationTimes {
 public:
  /// What the summary's median and worst columns show: this thread's CPU time, or wall time
  /// (for work spread over several threads).
  enum class Clock { kThreadCpu, kWall };
  explicit IterationTimes(std::string name, Clock clock = Clock::kThreadCpu)
      : name_(std::move(name)), clock_(clock) {}
  void start() {
    wall0_ = std::chrono::steady_clock::now();
    cpu0_ns_ = thread_cpu_ns();
  }
  void stop() {
    const std::int64_t cpu_ns = thread_cpu_ns() - cpu0_ns_;
    const auto dt = std::chrono::steady_clock::now() - wall0_;
    const double wall_ms = std::chrono::duration<double, std::milli>(dt).count();
    samples_ms_.push_back(clock_ == Clock::kWall ? wall_ms : static_cast<double>(cpu_ns) * 1e-6);
    wall_ms_.push_back(wall_ms);
  }
  /// Sets the counters points, p50_ms and max_ms and the items processed; keeps the samples
  /// for the summary (every call of the benchmark function adds to them).
  void publish(benchmark::State& state, std::size_t points);

 private:
  std::string name_;
  Clock clock_;
  std::chrono::steady_clock::time_point wall0_{};
  std::int64_t cpu0_ns_ = 0;
  std::vector<double> samples_ms_, wall_ms_;
};

/// Registers benchmark `name`; the summary shows its median as a ratio to `baseline`'s (another
/// registered name; empty for none). Returns Google Benchmark's handle for further settings.
benchmark::internal::Benchmark* add(const std::string& name, const std::string& baseline,
                                    std::function<void(benchmark::State&)> fn);

/// A goal checked in the summary: median <= max_ms (0: none) and ratio <= max_ratio (0: none);
/// the 99th percentile and the worst case are shown against the same limit.
void set_goal(const std::string& name, double max_ms, double max_ratio);

/// A line printed after the summary (goals, bus rates); `text` as it should appear.
void add_note(const std::string& text);

/// Runs the registered benchmarks and prints the summary. Flags are Google Benchmark's, plus
/// --summary_csv=FILE (the summary as CSV, for bench/plot_scaling.py). Without
/// --benchmark_repetitions, every benchmark runs 5 repetitions.
int run_main(int argc, char** argv, const char* title);

}  // namespace levelscan::bench

/// The main() of a benchmark binary (as BENCHMARK_MAIN() is Google Benchmark's):
/// levelscan::bench::register_fn() adds the benchmarks, run_main runs them under `title`.
#define LEVELSCAN_BENCH_MAIN(register_fn, title)          \
  int main(int argc, char** argv) {                       \
    levelscan::bench::register_fn();                      \
    return levelscan::bench::run_main(argc, argv, title); \
  }
