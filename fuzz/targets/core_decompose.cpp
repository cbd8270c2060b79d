// Bytes -> DecomposeParams (coarse grids, so one input stays fast) and points -> Decomposer::run
// on a small workspace. Invariants: a known status, planes <= capacity, labels in range,
// finite plane poses and statistics, counters consistent, the same planes from a fresh
// decomposer as from the static one.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <vector>

#include "cloud_source.hpp"
#include "core_checks.hpp"
#include "levelscan/core/decompose.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace levelscan;
  FuzzedDataProvider in(data, size);
  static const DecomposeCapacities caps = [] {
    DecomposeCapacities c;
    c.scan = Capacities{1024, 1u << 15, 256, 16, 64, 64};
    c.max_candidates = 128;
    c.max_planes = 16;
    c.max_mask_words = 1u << 12;
    return c;
  }();
  static Decomposer dec(caps);
  static std::vector<float> xyz;
  DecomposeParams p;
  p.step_h_deg = fuzz::take_float(in, {45.0f, 90.0f, 60.0f, 120.0f, 0.0f, 400.0f});
  p.step_v_deg = fuzz::take_float(in, {45.0f, 90.0f, 30.0f, 180.0f, 0.0f});
  p.scan = fuzz::take_params(in);
  p.merge_angle_deg = fuzz::take_float(in, {10.0f, 0.0f, 45.0f, 90.0f, 91.0f});
  p.merge_overlap = fuzz::take_float(in, {0.5f, 1.0f, 0.1f, 0.0f});
  p.merge_slab_m = fuzz::take_float(in, {0.0f, 0.05f, -1.0f});
  // Keep one input under a second: grids finer than 30 degrees are refused here, not in the API.
  if (std::isfinite(p.step_h_deg) && p.step_h_deg > 0 && p.step_h_deg < 30.0f) p.step_h_deg = 30.0f;
  if (std::isfinite(p.step_v_deg) && p.step_v_deg > 0 && p.step_v_deg < 30.0f) p.step_v_deg = 30.0f;
  // Never a null data(): CloudView::interleaved(nullptr, 0) is its own finding (see
  // tests/robustness/core_robustness_test.cpp); here the fuzzer looks past it.
  xyz.reserve(3 * 1100);
  fuzz::take_points(in, 1100, xyz);
  const std::size_t n = xyz.size() / 3;
  const Status s = dec.run(CloudView::interleaved(xyz.data(), n), p);
  FUZZ_CHECK(fuzz::known_status(s), "status is a known value");
  if (validate(p) != Status::kOk) FUZZ_CHECK(s == Status::kInvalidArgument, "bad params refused");
  if (s != Status::kOk && s != Status::kResourceExhausted) return 0;
  const DecomposeSummary& m = dec.summary();
  const Span<const DecomposedPlane> planes = dec.planes();
  FUZZ_CHECK(planes.size() == m.planes && planes.size() <= dec.capacities().max_planes,
             "planes <= capacity");
  FUZZ_CHECK(m.points_in == n, "points_in counts every point");
  FUZZ_CHECK(std::uint64_t{m.points_rejected} + m.points_over_capacity <= m.points_in,
             "drops never exceed the input");
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const DecomposedPlane& pl = planes[i];
    FUZZ_CHECK(pl.number == i + 1, "planes numbered 1..n");
    FUZZ_CHECK(pl.rotation.allFinite() && pl.normal.allFinite() && pl.centroid_m.allFinite() &&
                   std::isfinite(pl.rms_m),
               "finite pose");
    FUZZ_CHECK(std::isfinite(pl.stats.area_m2) && pl.stats.mean_m.allFinite() &&
                   pl.stats.std_m.allFinite() && pl.stats.bbox_min_m.allFinite() &&
                   pl.stats.bbox_max_m.allFinite(),
               "finite statistics");
    FUZZ_CHECK(pl.outline_count <= kMaxOutlinePoints, "outline within its array");
    for (std::uint16_t k = 0; k < pl.outline_count; ++k) {
      FUZZ_CHECK(pl.outline_m[k].allFinite(), "finite outline");
    }
  }
  std::uint32_t labelled = 0;
  for (std::int16_t l : dec.labels()) {
    FUZZ_CHECK(l == kNoLabel || (l >= 0 && static_cast<std::size_t>(l) < planes.size()),
               "labels in range");
    labelled += l != kNoLabel ? 1u : 0u;
  }
  FUZZ_CHECK(labelled == m.points_in_planes, "points_in_planes counts the labels");
  // A fresh decomposer gives the same planes: nothing carries over from the inputs before.
  Decomposer fresh(caps);
  FUZZ_CHECK(fresh.run(CloudView::interleaved(xyz.data(), n), p) == s, "a fresh decomposer gives the same status");
  FUZZ_CHECK(fresh.planes().size() == planes.size(), "a fresh decomposer gives as many planes");
  for (std::size_t i = 0; i < planes.size() && i < fresh.planes().size(); ++i) {
    const DecomposedPlane& a = planes[i];
    const DecomposedPlane& b = fresh.planes()[i];
    FUZZ_CHECK(a.stats.area_m2 == b.stats.area_m2 && a.stats.points == b.stats.points && a.normal == b.normal,
               "a fresh decomposer gives the same planes");
  }
  return 0;
}
