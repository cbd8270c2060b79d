#include "bench_report.hpp"

#include <sys/resource.h>
#include <time.h>
#include <sys/utsname.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <fstream>
#include <map>
#include <string>
#include <utility>

namespace levelscan::bench {

namespace {

struct Entry {
  std::string baseline;
  std::vector<double> samples_ms, wall_ms;
  std::size_t points = 0;
  double goal_ms = 0, goal_ratio = 0;
};

struct Registry {
  std::vector<std::string> order;
  std::map<std::string, Entry> entries;
  std::vector<std::string> notes;
};

Registry& registry() {
  static Registry r;
  return r;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double hi = v[mid];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
}

/// The q-quantile (0..1) by the nearest rank: an iteration that was actually timed.
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  const std::size_t at = std::min(v.size() - 1, rank > 0 ? rank - 1 : 0);
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(at), v.end());
  return v[at];
}

std::string machine_line() {
  std::string cpu = "unknown cpu";
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) == 0) {
      const auto colon = line.find(':');
      if (colon != std::string::npos) cpu = line.substr(colon + 2);
      break;
    }
  }
  struct utsname u {};
  std::string os = uname(&u) == 0 ? std::string(u.sysname) + " " + u.release + " " + u.machine : "";
  return cpu + ", " + os;
}

long peak_rss_kib() {
  struct rusage ru {};
  return getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_maxrss : -1;
}

void print_summary(const char* title, const std::string& csv_path) {
  Registry& r = registry();
  std::time_t now = std::time(nullptr);
  char date[64];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
  std::printf("\n== %s: summary (every timed iteration of every repetition) ==\n", title);
  std::printf("machine: %s; %s\n", machine_line().c_str(), date);
  std::printf("times are CPU time of the benchmark thread; p99 = 99th percentile of the iterations "
              "(a worst case that one preemption does not make); wall = median wall-clock time\n");
  std::printf("%-38s %8s %7s %9s %9s %9s %9s %9s  %s\n", "benchmark", "points", "samples",
              "median ms", "p99 ms", "worst ms", "wall ms", "Mpoints/s", "ratio to baseline (medians)");
  std::FILE* csv = csv_path.empty() ? nullptr : std::fopen(csv_path.c_str(), "w");
  if (!csv_path.empty() && csv == nullptr) {
    std::fprintf(stderr, "cannot write %s\n", csv_path.c_str());
  }
  if (csv) {
    std::fprintf(csv, "name,points,samples,median_ms,worst_ms,wall_ms,mpoints_per_s,baseline,ratio,"
                 "p99_ms\n");
  }
  for (const std::string& name : r.order) {
    const Entry& e = r.entries[name];
    if (e.samples_ms.empty()) continue;  // filtered out
    const double med = median(e.samples_ms);
    const double worst = *std::max_element(e.samples_ms.begin(), e.samples_ms.end());
    const double mpts = med > 0 ? static_cast<double>(e.points) / (med * 1e3) : 0;
    std::string ratio_text;
    double ratio = 0;
    const auto base = r.entries.find(e.baseline);
    if (!e.baseline.empty() && base != r.entries.end() && !base->second.samples_ms.empty()) {
      const double b = median(base->second.samples_ms);
      ratio = b > 0 ? med / b : 0;
      char buf[160];
      std::snprintf(buf, sizeof buf, "%.1f x %s", ratio, e.baseline.c_str());
      ratio_text = buf;
    }
    const double wall = median(e.wall_ms);
    const double p99 = quantile(e.samples_ms, 0.99);
    std::printf("%-38s %8zu %7zu %9.3f %9.3f %9.3f %9.3f %9.3g  %s\n", name.c_str(), e.points,
                e.samples_ms.size(), med, p99, worst, wall, mpts, ratio_text.c_str());
    if (csv) {
      std::fprintf(csv, "%s,%zu,%zu,%.6f,%.6f,%.6f,%.3f,%s,%.4f,%.6f\n", name.c_str(), e.points,
                   e.samples_ms.size(), med, worst, wall, mpts, e.baseline.c_str(), ratio, p99);
    }
  }
  for (const std::string& name : r.order) {
    const Entry& e = r.entries[name];
    if (e.samples_ms.empty() || (e.goal_ms <= 0 && e.goal_ratio <= 0)) continue;
    const double med = median(e.samples_ms);
    const double worst = *std::max_element(e.samples_ms.begin(), e.samples_ms.end());
    const double p99 = quantile(e.samples_ms, 0.99);
    const auto verdict = [&e](double ms) { return ms <= e.goal_ms ? "met" : "MISSED"; };
    std::printf("goal %s:", name.c_str());
    if (e.goal_ms > 0) {
      std::printf(" median %.3f ms (<= %g ms: %s), p99 %.3f ms (%s), worst %.3f ms (%s)", med,
                  e.goal_ms, verdict(med), p99, verdict(p99), worst, verdict(worst));
    }
    const auto base = r.entries.find(e.baseline);
    if (e.goal_ratio > 0 && base != r.entries.end() && !base->second.samples_ms.empty()) {
      const double ratio = med / median(base->second.samples_ms);
      std::printf("; %s / %s = %.1f x (<= %g x: %s)", name.c_str(), e.baseline.c_str(), ratio,
                  e.goal_ratio, ratio <= e.goal_ratio ? "met" : "MISSED");
    }
    std::printf("\n");
  }
  for (const std::string& note : r.notes) std::printf("%s\n", note.c_str());
  std::printf("peak RSS of this process: %.1f MiB\n", static_cast<double>(peak_rss_kib()) / 1024.0);
  if (csv) std::fclose(csv);
}

}  // namespace

std::int64_t thread_cpu_ns() {
  struct timespec ts {};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void IterationTimes::publish(benchmark::State& state, std::size_t points) {
  state.SetItemsProcessed(state.iterations() * static_cast<benchmark::IterationCount>(points));
  state.counters["points"] = static_cast<double>(points);
  if (!samples_ms_.empty()) {
    state.counters["p50_ms"] = median(samples_ms_);
    state.counters["max_ms"] = *std::max_element(samples_ms_.begin(), samples_ms_.end());
  }
  Entry& e = registry().entries[name_];
  e.points = points;
  e.samples_ms.insert(e.samples_ms.end(), samples_ms_.begin(), samples_ms_.end());
  e.wall_ms.insert(e.wall_ms.end(), wall_ms_.begin(), wall_ms_.end());
  samples_ms_.clear();
  wall_ms_.clear();
}

benchmark::internal::Benchmark* add(const std::string& name, const std::string& baseline,
                                    std::function<void(benchmark::State&)> fn) {
  Registry& r = registry();
  if (std::find(r.order.begin(), r.order.end(), name) == r.order.end()) r.order.push_back(name);
  r.entries[name].baseline = baseline;
  return benchmark::RegisterBenchmark(name.c_str(), [fn](benchmark::State& s) { fn(s); })
      ->Unit(benchmark::kMillisecond);
}

void set_goal(const std::string& name, double max_ms, double max_ratio) {
  Entry& e = registry().entries[name];
  e.goal_ms = max_ms;
  e.goal_ratio = max_ratio;
}

void add_note(const std::string& text) { registry().notes.push_back(text); }

int run_main(int argc, char** argv, const char* title) {
  std::vector<char*> args;
  std::string csv_path;
  bool has_repetitions = false;
  for (int i = 0; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strncmp(a, "--summary_csv=", 14) == 0) {
      csv_path = a + 14;
      continue;
    }
    if (std::strncmp(a, "--benchmark_repetitions", 23) == 0) has_repetitions = true;
    args.push_back(argv[i]);
  }
  static char default_repetitions[] = "--benchmark_repetitions=5";
  if (!has_repetitions) args.push_back(default_repetitions);
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_summary(title, csv_path);
  return 0;
}

}  // namespace levelscan::bench
