#pragma once
/// Numbers in the commands' messages ("--qD must be a number > 0 (got -1)"), as %g prints them.
#include <cstdio>
#include <string>

namespace levelscan::tools {

/// `v` as printf's %g writes it.
inline std::string num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}
/// Options and parameters are floats: printed without an implicit promotion (-Wdouble-promotion).
inline std::string num(float v) { return num(static_cast<double>(v)); }

}  // namespace levelscan::tools
