#pragma once
/// The orientation R(h; v) a plane was found at (paper 2.4, Eq. 11); 0;0 for a plain scan. The
/// forward view's self-alignment can also roll the cloud about the wall's normal afterwards:
/// the full rotation is then Rx(roll) R(h; v).

namespace levelscan::tools {

struct RotationDeg {
  float h_deg = 0, v_deg = 0;
  float roll_deg = 0;
};

}  // namespace levelscan::tools
