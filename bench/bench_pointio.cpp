// Parsing point files (issue 7 goal: a 200k-point binary PCD or PLY in <= 20 ms): the generated
// 200k-point room scan written as binary PCD, binary_compressed PCD and binary little-endian PLY
// into a temporary directory, then read back with pointio::read_points. The floor each is
// compared with: reading the same file's bytes into memory (one fread).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include <unistd.h>

#include <benchmark/benchmark.h>

#include "levelscan/sim/point_io.hpp"
#include "support/bench_report.hpp"
#include "support/room_scan.hpp"

namespace levelscan::bench {
namespace {

constexpr std::size_t kPoints = 200'000;

struct TempDir {
  std::filesystem::path path;
  TempDir() {
    path = std::filesystem::temp_directory_path() /
           ("levelscan-bench-pointio-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
};

TempDir& temp_dir() {
  static TempDir dir;
  return dir;
}

/// Writes the 200k scan as `file` once (per process) and returns its path.
std::string written(const std::string& file) {
  const std::filesystem::path path = temp_dir().path / file;
  if (!std::filesystem::exists(path)) {
    const CloudView view = cached_room_scan(kPoints).view();
    sim::WriteResult w;
    if (file == "scan_binary.pcd") w = sim::write_pcd(path.string(), view, sim::PcdEncoding::kBinary);
    if (file == "scan_compressed.pcd") {
      w = sim::write_pcd(path.string(), view, sim::PcdEncoding::kBinaryCompressed);
    }
    if (file == "scan_binary_le.ply") {
      w = sim::write_ply(path.string(), view, sim::PlyEncoding::kBinaryLittleEndian);
    }
    if (file == "scan_ascii.pcd") w = sim::write_pcd(path.string(), view, sim::PcdEncoding::kAscii);
    if (!w.ok()) std::fprintf(stderr, "write failed: %s\n", w.error.c_str());
  }
  return path.string();
}

std::size_t read_bytes(const std::string& path, std::vector<char>& buf) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return 0;
  buf.resize(std::filesystem::file_size(path));
  const std::size_t n = std::fread(buf.data(), 1, buf.size(), f);
  std::fclose(f);
  return n;
}

void bytes(benchmark::State& state, const std::string& name, const std::string& file) {
  const std::string path = written(file);
  std::vector<char> buf;
  IterationTimes times(name);
  std::size_t n = 0;
  for (auto _ : state) {
    times.start();
    n = read_bytes(path, buf);
    benchmark::DoNotOptimize(buf.data());
    times.stop();
  }
  state.counters["MB"] = static_cast<double>(n) * 1e-6;
  times.publish(state, kPoints);
}

void parse(benchmark::State& state, const std::string& name, const std::string& file) {
  const std::string path = written(file);
  std::size_t points = 0;
  IterationTimes times(name);
  for (auto _ : state) {
    times.start();
    sim::ReadResult r = sim::read_points(path);
    benchmark::DoNotOptimize(r.cloud.xyz.data());
    times.stop();
    if (!r.ok()) {
      state.SkipWithError(r.error.c_str());
      break;
    }
    points = r.cloud.size();
  }
  times.publish(state, points);
}

void register_all() {
  const char* files[] = {"scan_binary.pcd", "scan_binary_le.ply", "scan_compressed.pcd",
                         "scan_ascii.pcd"};
  for (const char* file : files) {
    const std::string b = std::string("read_bytes/") + file, p = std::string("parse/") + file;
    add(b, "", [b, file](benchmark::State& st) { bytes(st, b, file); });
    add(p, b, [p, file](benchmark::State& st) { parse(st, p, file); });
  }
  set_goal("parse/scan_binary.pcd", 20.0, 0);
  set_goal("parse/scan_binary_le.ply", 20.0, 0);
  add_note("parse: sim::read_points (format sniffed) of the generated ~200k-point room scan; "
           "read_bytes: the same file's bytes read into a buffer (page cache warm).");
}

}  // namespace
}  // namespace levelscan::bench

LEVELSCAN_BENCH_MAIN(register_all, "bench_pointio")
