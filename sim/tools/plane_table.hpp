#pragma once
/// The plane table as the paper's Table 1 prints it: number, area, R(h;v), Iphys, dL, mean and
/// standard deviation per axis, points. Shared by `scan` and `decompose`.
#include <cstdio>

#include "levelscan/core/results.hpp"
#include "levelscan/core/span.hpp"
#include "plane_rotation.hpp"

namespace levelscan::tools {

/// Prints a header line and one row per plane to `out`. `rotations` is empty (all 0;0) or holds
/// one entry per plane.
void print_plane_table(std::FILE* out, Span<const PlaneStats> planes,
                       Span<const RotationDeg> rotations = {});

}  // namespace levelscan::tools
