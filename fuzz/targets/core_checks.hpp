#pragma once
/// Invariants of a level scan's outputs, shared by the core targets.
#include <cmath>
#include <cstdint>

#include "../fuzz_check.hpp"
#include "levelscan/core/level_scanner.hpp"

namespace levelscan::fuzz {

inline bool known_status(Status s) {
  return static_cast<std::uint8_t>(s) <= static_cast<std::uint8_t>(Status::kNotFound);
}

template <int N>
bool finite(const Eigen::Matrix<float, N, 1>& v) {
  return v.allFinite();
}

inline void check_plane(const PlaneStats& p, std::uint16_t index, const ScanParams& params) {
  FUZZ_CHECK(p.id == index, "plane ids are table indices");
  FUZZ_CHECK(p.axis == params.axis, "planes are along the scan axis");
  FUZZ_CHECK(std::isfinite(p.level_m) && std::isfinite(p.area_m2) &&
                 std::isfinite(p.raster_area_m2) && std::isfinite(p.perimeter_m) &&
                 std::isfinite(p.spacing_m),
             "finite plane scalars");
  FUZZ_CHECK(finite(p.mean_m) && finite(p.var_m2) && finite(p.std_m) && finite(p.mode_m) &&
                 finite(p.bbox_min_m) && finite(p.bbox_max_m) && finite(p.origin_m),
             "finite plane vectors");
  FUZZ_CHECK(p.area_m2 >= 0 && p.raster_area_m2 >= 0, "areas are not negative");
  FUZZ_CHECK((p.var_m2.array() >= 0).all(), "variances are not negative");
  FUZZ_CHECK((p.bbox_min_m.array() <= p.bbox_max_m.array()).all(), "bbox min <= max");
  FUZZ_CHECK(p.points >= 1 && p.points >= params.min_points, "accepted planes have points");
  FUZZ_CHECK(p.pixels >= 1, "accepted planes have pixels");
  FUZZ_CHECK(p.px_min_u <= p.px_max_u && p.px_min_v <= p.px_max_v, "pixel box ordered");
  FUZZ_CHECK(p.px_max_u < p.image_width && p.px_max_v < p.image_height, "pixel box in image");
}

/// What LevelScanner::scan promises, whatever it was fed.
inline void check_scan(const LevelScanner& s, Status status, std::size_t n_in,
                       const ScanParams& params, bool finite_params) {
  FUZZ_CHECK(known_status(status), "status is a known value");
  FUZZ_CHECK(status == s.summary().status, "summary carries the status");
  if (!finite_params) FUZZ_CHECK(status == Status::kInvalidArgument, "bad params refused");
  if (validate(params) != Status::kOk) {
    FUZZ_CHECK(status == Status::kInvalidArgument, "invalid params give kInvalidArgument");
  }
  const ScanSummary& m = s.summary();
  const Span<const PlaneStats> planes = s.planes();
  FUZZ_CHECK(planes.size() == m.planes, "planes() is the summary's count");
  FUZZ_CHECK(planes.size() <= s.capacities().max_planes, "planes <= capacity");
  if (status != Status::kOk && status != Status::kResourceExhausted) {
    FUZZ_CHECK(planes.size() == 0, "no planes on errors");
    return;
  }
  FUZZ_CHECK(m.points_in == n_in, "points_in counts every point");
  FUZZ_CHECK(std::uint64_t{m.points_rejected} + m.points_over_capacity + m.points_outside_range <=
                 m.points_in,
             "drops never exceed the input");
  if (n_in > s.capacities().max_points) {
    FUZZ_CHECK(m.points_over_capacity == n_in - s.capacities().max_points, "overflow counted");
    FUZZ_CHECK(status == Status::kResourceExhausted, "overflow reported");
  }
  for (std::uint16_t i = 0; i < planes.size(); ++i) check_plane(planes[i], i, params);
  if (params.label_points) {
    const Span<const std::int16_t> labels = s.labels();
    FUZZ_CHECK(labels.size() == (n_in < s.capacities().max_points ? n_in : s.capacities().max_points),
               "one label per point within capacity");
    std::uint32_t labelled = 0;
    for (std::int16_t l : labels) {
      FUZZ_CHECK(l == kNoLabel || (l >= 0 && static_cast<std::size_t>(l) < planes.size()),
                 "labels in range");
      labelled += l != kNoLabel ? 1u : 0u;
    }
    FUZZ_CHECK(labelled == m.points_in_planes, "points_in_planes counts the labels");
  }
}

}  // namespace levelscan::fuzz
