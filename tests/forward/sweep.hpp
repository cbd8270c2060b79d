#pragma once
// The forward view against the scene generator's ground truth, over many generated scenes.
#include <cmath>
#include <cstdint>
#include <vector>

#include "levelscan/core/forward_view.hpp"
#include "levelscan/sim/scene.hpp"

namespace levelscan::testing {

struct SweepCase {
  std::uint64_t seed = 0;
  sim::DoorKind truth_kind = sim::DoorKind::kNone;
  DoorKind found_kind = DoorKind::kNone;
  double spacing_m = 0, noise_m = 0;
  double wall_true_m2 = 0, wall_m2 = 0, door_true_m2 = 0, door_m2 = 0;
  double wall_err() const { return wall_true_m2 > 0 ? (wall_m2 - wall_true_m2) / wall_true_m2 : 0; }
  double door_err() const { return door_true_m2 > 0 ? (door_m2 - door_true_m2) / door_true_m2 : 0; }
  bool kind_ok() const {
    const bool truth_leaf = truth_kind == sim::DoorKind::kLeafFlush || truth_kind == sim::DoorKind::kLeafRecessed;
    if (truth_kind == sim::DoorKind::kNone) return found_kind == DoorKind::kNone;
    if (truth_leaf) return found_kind == DoorKind::kLeaf;
    return found_kind == DoorKind::kOpening;
  }
};

inline SweepCase run_case(ForwardView& fv, std::uint64_t seed, const sim::RandomSceneOptions& opt,
                          const ForwardParams& params = ForwardParams{}) {
  SweepCase c;
  c.seed = seed;
  const sim::RandomScene rs = sim::draw_scene(seed, opt);
  std::vector<float> xyz;
  sim::SceneTruth truth;
  if (sim::generate(rs.scene, rs.scanner, seed, xyz, truth) != Status::kOk) return c;
  ForwardResult r;
  (void)fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), params, r);
  c.truth_kind = truth.door_kind;
  c.found_kind = r.door.kind;
  c.spacing_m = rs.scanner.spacing_m;
  c.noise_m = rs.scanner.range_noise_m;
  c.wall_true_m2 = truth.wall_visible_area_m2;
  c.wall_m2 = r.wall.found ? static_cast<double>(r.wall.area_m2) : 0.0;
  c.door_true_m2 = truth.door_visible_area_m2;
  c.door_m2 = static_cast<double>(r.door.area_m2);
  return c;
}

}  // namespace levelscan::testing
