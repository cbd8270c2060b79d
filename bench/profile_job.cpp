// A plain driver for profilers (no Google Benchmark, whose runner valgrind did not survive here):
// runs one job a few times on the same inputs as the benchmarks.
//
//   valgrind --tool=callgrind bench/profile_job sweep 200000 3
//   profile_job forward 200000 5 | profile_job forward_noalign 200000 5 | profile_job decompose 0 1 | profile_job plain 200000 100
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "levelscan/core/decompose.hpp"
#include "levelscan/core/forward_view.hpp"
#include "levelscan/core/level_scanner.hpp"
#include "paper_cloud.hpp"
#include "support/bench_report.hpp"
#include "support/plain_pass.hpp"
#include "support/room_scan.hpp"

namespace lb = levelscan::bench;

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: profile_job sweep|sweep_rotated|forward|forward_noalign|decompose|plain [POINTS] [RUNS]\n");
    return 2;
  }
  const std::string job = argv[1];
  const std::size_t points = argc > 2 ? std::strtoul(argv[2], nullptr, 10) : 200'000;
  const int runs = argc > 3 ? std::atoi(argv[3]) : 3;
  levelscan::Capacities caps;
  caps.max_points = std::max<std::uint32_t>(caps.max_points, static_cast<std::uint32_t>(points));
  std::int64_t total_ns = 0;
  levelscan::Status s = levelscan::Status::kOk;
  if (job == "decompose") {
    const std::vector<float> xyz =
        levelscan::testing::to_metres(levelscan::testing::make_paper_cloud().xyz_cm);
    const levelscan::CloudView cloud = levelscan::CloudView::interleaved(xyz.data(), xyz.size() / 3);
    levelscan::DecomposeCapacities dc;
    dc.scan.max_points = static_cast<std::uint32_t>(cloud.size());
    dc.scan.max_image_pixels = 1u << 20;
    dc.scan.max_image_side = 2048;
    dc.scan.max_levels = 8192;
    dc.scan.max_planes = 1024;
    levelscan::Decomposer d(dc);
    levelscan::DecomposeParams p;  // as bench_decompose
    p.scan.lvlS_m = 0.03f;
    p.scan.qD_m = 0.04f;
    for (int i = 0; i < runs; ++i) {
      const std::int64_t t0 = lb::thread_cpu_ns();
      s = d.run(cloud, p);
      total_ns += lb::thread_cpu_ns() - t0;
    }
    std::printf("decompose: %u planes\n", d.summary().planes);
  } else {
    const lb::RoomScan scan = lb::make_room_scan(points);
    const levelscan::CloudView cloud = scan.view();
    if (job == "sweep_rotated") {  // the same through scan(cloud, params, R), R = identity
      levelscan::LevelScanner scanner(caps);
      for (int i = 0; i < runs; ++i) {
        const std::int64_t t0 = lb::thread_cpu_ns();
        s = scanner.scan(cloud, levelscan::ScanParams{}, Eigen::Matrix3f::Identity());
        total_ns += lb::thread_cpu_ns() - t0;
      }
      std::printf("sweep_rotated: %u planes, %u levels\n", scanner.summary().planes,
                  scanner.summary().levels);
    } else if (job == "sweep") {
      levelscan::LevelScanner scanner(caps);
      for (int i = 0; i < runs; ++i) {
        const std::int64_t t0 = lb::thread_cpu_ns();
        s = scanner.scan(cloud, levelscan::ScanParams{});
        total_ns += lb::thread_cpu_ns() - t0;
      }
      std::printf("sweep: %u planes, %u levels\n", scanner.summary().planes, scanner.summary().levels);
    } else if (job == "forward" || job == "forward_noalign") {  // as bench_forward's two rows
      levelscan::ForwardView fv(caps);
      levelscan::ForwardResult r;
      levelscan::ForwardParams params;
      params.self_align = job == "forward";
      for (int i = 0; i < runs; ++i) {
        const std::int64_t t0 = lb::thread_cpu_ns();
        s = fv.analyse(cloud, params, r);
        total_ns += lb::thread_cpu_ns() - t0;
      }
      std::printf("%s: wall %.3f m2 door %.3f m2\n", job.c_str(),
                  static_cast<double>(r.wall.area_m2), static_cast<double>(r.door.area_m2));
    } else if (job == "plain") {
      double sum = 0;
      for (int i = 0; i < runs; ++i) {
        const std::int64_t t0 = lb::thread_cpu_ns();
        const lb::CoordinateSums c = lb::plain_pass(cloud);
        total_ns += lb::thread_cpu_ns() - t0;
        sum += c.x + c.y + c.z;
      }
      std::printf("plain: %g\n", sum);
    } else {
      std::fprintf(stderr, "unknown job %s\n", job.c_str());
      return 2;
    }
    std::printf("%zu points\n", cloud.size());
  }
  std::printf("%s: status %s, %.3f ms CPU per run over %d runs\n", job.c_str(),
              levelscan::to_string(s), static_cast<double>(total_ns) * 1e-6 / runs, runs);
  return s == levelscan::Status::kOk ? 0 : 1;
}
