#pragma once
/// The orientation R(h; v) a plane was found at (paper 2.4, Eq. 11); 0;0 for a plain scan.

namespace levelscan::tools {

struct RotationDeg {
  float h_deg = 0, v_deg = 0;
};

}  // namespace levelscan::tools
