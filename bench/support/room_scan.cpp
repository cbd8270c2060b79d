#include "room_scan.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>

namespace levelscan::bench {

namespace {

sim::SceneSpec room() {
  sim::SceneSpec scene;  // wall 3 m ahead, 4 m x 2.7 m, flush leaf 0.9 m x 2.05 m
  scene.door.kind = sim::DoorKind::kLeafFlush;
  return scene;
}

sim::ScannerSpec scanner_for(const sim::SceneSpec& scene, double spacing_m) {
  sim::ScannerSpec s;
  s.range_noise_m = 0.005;
  s.dropout_probability = 0.01;
  s.spacing_m = spacing_m;
  return sim::fit_fov_to_wall(scene, s, 5.0);
}

}  // namespace

RoomScan make_room_scan(std::size_t target_points, std::uint64_t seed) {
  const sim::SceneSpec scene = room();
  RoomScan out;
  double spacing = 0.01;
  for (int round = 0; round < 6; ++round) {
    out.xyz.clear();
    const Status s = sim::generate(scene, scanner_for(scene, spacing), seed, out.xyz, out.truth);
    if (s != Status::kOk) {
      std::fprintf(stderr, "make_room_scan: sim::generate failed: %s\n", to_string(s));
      std::abort();
    }
    out.spacing_m = spacing;
    const double n = static_cast<double>(out.size());
    const double want = static_cast<double>(target_points);
    if (n > 0 && std::fabs(n - want) <= 0.02 * want) break;
    spacing *= std::sqrt(n / want);  // points grow as 1 / spacing^2
  }
  return out;
}

const RoomScan& cached_room_scan(std::size_t target_points) {
  static std::map<std::size_t, std::unique_ptr<RoomScan>> cache;
  std::unique_ptr<RoomScan>& slot = cache[target_points];
  if (!slot) slot = std::make_unique<RoomScan>(make_room_scan(target_points));
  return *slot;
}

}  // namespace levelscan::bench
