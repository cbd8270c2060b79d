#pragma once
// Hand-built and random test clouds with known planes.
#include <cstdint>
#include <random>
#include <vector>

namespace levelscan::testing {

/// Points of an axis-aligned rectangle at x = x0 on a regular (y, z) grid of `step` metres, the
/// first sample half a step in from the corner so that the rectangle's area is exactly
/// ny * nz * step^2.
inline void add_wall_x(std::vector<float>& xyz, float x0, float y0, float z0, float width,
                       float height, float step, float noise_m = 0, std::uint32_t seed = 1) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd(0.0f, noise_m > 0 ? noise_m : 1.0f);
  const int ny = static_cast<int>(width / step + 0.5f), nz = static_cast<int>(height / step + 0.5f);
  for (int j = 0; j < nz; ++j) {
    for (int i = 0; i < ny; ++i) {
      xyz.push_back(x0 + (noise_m > 0 ? nd(rng) : 0.0f));
      xyz.push_back(y0 + (static_cast<float>(i) + 0.5f) * step);
      xyz.push_back(z0 + (static_cast<float>(j) + 0.5f) * step);
    }
  }
}

/// A random cloud: a few axis-aligned rectangles facing X, Y or Z plus uniform clutter.
inline std::vector<float> random_cloud(std::uint32_t seed, std::size_t clutter = 200) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> pos(-2.0f, 2.0f), size(0.2f, 1.2f), stepd(0.015f, 0.04f);
  std::uniform_int_distribution<int> nplanes(1, 5), axis(0, 2);
  std::normal_distribution<float> noise(0.0f, 0.004f);
  std::vector<float> xyz;
  const int np = nplanes(rng);
  for (int p = 0; p < np; ++p) {
    const int a = axis(rng);
    const float c0 = pos(rng), o1 = pos(rng), o2 = pos(rng), w = size(rng), h = size(rng);
    const float st = stepd(rng);
    for (float s = 0; s < w; s += st) {
      for (float t = 0; t < h; t += st) {
        float q[3];
        q[a] = c0 + noise(rng);
        q[(a + 1) % 3] = o1 + s;
        q[(a + 2) % 3] = o2 + t;
        xyz.insert(xyz.end(), q, q + 3);
      }
    }
  }
  std::uniform_real_distribution<float> box(-3.0f, 3.0f);
  for (std::size_t i = 0; i < clutter; ++i) {
    xyz.push_back(box(rng));
    xyz.push_back(box(rng));
    xyz.push_back(box(rng));
  }
  return xyz;
}

}  // namespace levelscan::testing
