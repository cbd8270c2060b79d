// Scanners the scene tests share.
#pragma once

#include "levelscan/sim/scene.hpp"

namespace levelscan::sim::testing {

/// At (0, 0, 1), looking along +X, +-60 degrees both ways: a 4 m wall 4 m ahead fills the view.
inline ScannerSpec wide_scanner() {
  ScannerSpec s;
  s.position_m = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.pan_min_deg = -60.0;
  s.pan_max_deg = 60.0;
  s.tilt_min_deg = -60.0;
  s.tilt_max_deg = 60.0;
  return s;
}

}  // namespace levelscan::sim::testing
