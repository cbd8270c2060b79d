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

/// Scene `seed` drawn with `opt`, generated and analysed: the generator's status (the analysis's
/// goes to `analysed` when given).
inline Status analyse_scene(ForwardView& fv, std::uint64_t seed, const sim::RandomSceneOptions& opt,
                            const ForwardParams& params, sim::RandomScene& rs, sim::SceneTruth& truth,
                            ForwardResult& r, Status* analysed = nullptr) {
  rs = sim::draw_scene(seed, opt);
  std::vector<float> xyz;
  if (const Status g = sim::generate(rs.scene, rs.scanner, seed, xyz, truth); g != Status::kOk) return g;
  const Status a = fv.analyse(CloudView::interleaved(xyz.data(), xyz.size() / 3), params, r);
  if (analysed != nullptr) *analysed = a;
  return Status::kOk;
}

/// Scene `seed`'s truth against what the forward view found in it.
inline SweepCase case_of(std::uint64_t seed, const sim::RandomScene& rs, const sim::SceneTruth& truth,
                         const ForwardResult& r) {
  SweepCase c;
  c.seed = seed;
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

inline SweepCase run_case(ForwardView& fv, std::uint64_t seed, const sim::RandomSceneOptions& opt,
                          const ForwardParams& params = ForwardParams{}) {
  sim::RandomScene rs;
  sim::SceneTruth truth;
  ForwardResult r;
  if (analyse_scene(fv, seed, opt, params, rs, truth, r) != Status::kOk) {
    SweepCase none;
    none.seed = seed;
    return none;
  }
  return case_of(seed, rs, truth, r);
}

}  // namespace levelscan::testing
