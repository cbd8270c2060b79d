#pragma once
/// The benchmarks' input: a forward-view scan of a room with a wall and a flush door (sim/scene),
/// ray-cast with the point spacing that gives about the requested number of points.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "levelscan/core/cloud_view.hpp"
#include "levelscan/sim/scene.hpp"

namespace levelscan::bench {

/// One generated scan and what it is.
struct RoomScan {
  std::vector<float> xyz;  ///< interleaved x y z, sensor frame, metres
  double spacing_m = 0;    ///< point spacing on the wall straight ahead
  sim::SceneTruth truth;

  std::size_t size() const { return xyz.size() / 3; }
  CloudView view() const { return CloudView::interleaved(xyz.data(), size()); }
};

/// A 4 m x 2.7 m wall 3 m ahead with a 0.9 m x 2.05 m flush door, floor, ceiling and side walls,
/// 5 mm range noise, 1 % dropouts, the field of view fitted to the wall plus 5 degrees; the
/// spacing is refined until the point count is within 2 % of `target_points`. Deterministic.
RoomScan make_room_scan(std::size_t target_points, std::uint64_t seed = 7);

/// make_room_scan() results kept for the life of the process (generating 2M points takes a while
/// and several benchmarks share a size). The reference stays valid.
const RoomScan& cached_room_scan(std::size_t target_points);

}  // namespace levelscan::bench
