#pragma once
// Shared set-up of the decomposition tests: parameters for the paper-like cloud and capacities
// sized to a cloud (paper_params.hpp), and a field-by-field comparison of two decompositions.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "levelscan/core/decompose.hpp"
#include "paper_params.hpp"

namespace levelscan::testing {

/// Every reported field, bit for bit, and every label.
inline void expect_identical(const Decomposer& a, const Decomposer& b) {
  ASSERT_EQ(a.summary().planes, b.summary().planes);
  EXPECT_EQ(a.summary().candidates_kept, b.summary().candidates_kept);
  EXPECT_EQ(a.summary().candidates_merged, b.summary().candidates_merged);
  EXPECT_EQ(a.summary().candidates_seen, b.summary().candidates_seen);
  EXPECT_EQ(a.summary().levels, b.summary().levels);
  EXPECT_EQ(a.summary().orientations_scanned, b.summary().orientations_scanned);
  EXPECT_EQ(a.summary().points_in_planes, b.summary().points_in_planes);
  for (std::size_t i = 0; i < a.planes().size(); ++i) {
    const DecomposedPlane& p = a.planes()[i];
    const DecomposedPlane& q = b.planes()[i];
    EXPECT_EQ(p.number, q.number);
    EXPECT_EQ(p.orientation, q.orientation);
    EXPECT_EQ(p.scan_plane, q.scan_plane);
    EXPECT_EQ(p.candidates, q.candidates);
    EXPECT_EQ(p.stats.area_m2, q.stats.area_m2);
    EXPECT_EQ(p.stats.raster_area_m2, q.stats.raster_area_m2);
    EXPECT_EQ(p.stats.level_m, q.stats.level_m);
    EXPECT_EQ(p.stats.points, q.stats.points);
    EXPECT_EQ(p.stats.pixels, q.stats.pixels);
    EXPECT_EQ(p.stats.mean_m, q.stats.mean_m);
    EXPECT_EQ(p.stats.std_m, q.stats.std_m);
    EXPECT_EQ(p.stats.mode_m, q.stats.mode_m);
    EXPECT_EQ(p.stats.origin_m, q.stats.origin_m);
    EXPECT_EQ(p.normal, q.normal);
    EXPECT_EQ(p.centroid_m, q.centroid_m);
    ASSERT_EQ(p.outline_count, q.outline_count);
    for (std::uint16_t k = 0; k < p.outline_count; ++k) EXPECT_EQ(p.outline_m[k], q.outline_m[k]);
  }
  ASSERT_EQ(a.labels().size(), b.labels().size());
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.labels().size(); ++i) differ += a.labels()[i] != b.labels()[i] ? 1u : 0u;
  EXPECT_EQ(differ, 0u);
}

}  // namespace levelscan::testing
