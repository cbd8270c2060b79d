// A project outside the tree that finds levelscan with find_package and scans one plane.
#include <cstdio>
#include <vector>

#include "levelscan/core/level_scanner.hpp"

int main() {
  std::vector<float> xyz;
  for (int i = 0; i < 50; ++i) {
    for (int j = 0; j < 50; ++j) xyz.insert(xyz.end(), {2.0f, 0.01f * static_cast<float>(i), 0.01f * static_cast<float>(j)});
  }
  levelscan::LevelScanner scanner;
  levelscan::ScanParams p;
  p.qD_m = 0.01f;
  p.min_area_m2 = 0.01f;
  if (scanner.scan(levelscan::CloudView::interleaved(xyz.data(), xyz.size() / 3), p) != levelscan::Status::kOk) return 1;
  if (scanner.planes().size() != 1) return 2;
  std::printf("consumer: 1 plane, %.3f m^2\n", static_cast<double>(scanner.planes()[0].area_m2));
  return 0;
}
