#pragma once
// The decomposition parameters and capacities for the paper-like cloud (paper_cloud.hpp), shared
// by the decomposition tests and bench/bench_decompose (no GoogleTest here, so a benchmark can use
// them).
#include <cstddef>
#include <cstdint>

#include "levelscan/core/decompose.hpp"

namespace levelscan::testing {

/// The paper-like cloud loaded with --units cm: lvlS 3 cm (noise 0.6 cm plus up to 2.5 degrees
/// of misalignment over a metre), qD 4 cm (samples 2.7 cm apart), kernels of one pixel.
inline DecomposeParams paper_params(float step_deg = 5.0f) {
  DecomposeParams p;
  p.step_h_deg = step_deg;
  p.step_v_deg = step_deg;
  p.scan.lvlS_m = 0.03f;
  p.scan.qD_m = 0.04f;
  p.scan.close_px = 1;
  p.scan.open_px = 1;
  p.scan.min_area_m2 = 0.02f;
  p.scan.min_points = 20;
  return p;
}

/// Capacities for a cloud of `points`: images up to 2048 pixels a side (1 Mpixel), 8192 levels
/// and 1024 planes per scan.
inline DecomposeCapacities caps_for(std::size_t points) {
  DecomposeCapacities c;
  c.scan.max_points = static_cast<std::uint32_t>(points);
  c.scan.max_image_pixels = 1u << 20;
  c.scan.max_image_side = 2048;
  c.scan.max_levels = 8192;
  c.scan.max_planes = 1024;
  return c;
}

}  // namespace levelscan::testing
