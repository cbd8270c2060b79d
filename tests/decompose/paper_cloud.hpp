#pragma once
// A cloud like the paper's decomposition example (section 3, Fig. 7, Table 1), in centimetres:
// nine planes, about 12,500 points -- a floor plate, four box tops at 59, 59, 90 and 137 cm, and
// four planes tilted 73-79 degrees around it facing +x, +y, -x and -y (the inner faces of a tray
// with walls leaning outwards), with their areas close to Table 1's. Each plane is a rectangle
// sampled on a jittered grid (spacing ~2.7 cm) with Gaussian noise along its normal. The tilted
// planes stand 10 cm clear of the floor so that no plane's points lie in another's level.
#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace levelscan::testing {

struct TruthPlane {
  const char* name;
  Eigen::Vector3d corner_cm, axis_a, axis_b;  // rectangle corner + A * axis_a + B * axis_b
  double a_cm, b_cm;
  Eigen::Vector3d normal() const { return axis_a.cross(axis_b).normalized(); }
  double area_m2() const { return a_cm * b_cm * 1e-4; }
  Eigen::Vector3d centre_cm() const { return corner_cm + 0.5 * a_cm * axis_a + 0.5 * b_cm * axis_b; }
};

struct PaperCloud {
  std::vector<float> xyz_cm;      // interleaved x y z
  std::vector<int> truth_index;   // per point: index into planes
  std::vector<TruthPlane> planes;
  std::size_t size() const { return xyz_cm.size() / 3; }
};

class SplitMix {
 public:
  explicit SplitMix(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double gauss() {  // Box-Muller
    const double u1 = std::max(uniform(), 1e-300), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  std::uint64_t s_;
};

inline std::vector<TruthPlane> paper_planes() {
  const double d2r = 3.14159265358979323846 / 180.0;
  const Eigen::Vector3d ex(1, 0, 0), ey(0, 1, 0);
  auto tilted = [&](double tilt_deg, double facing_deg) {
    // Inner face of a tray wall: its normal leans tilt_deg from +z towards the facing direction;
    // axis a runs up the slant (away from the facing direction), axis b along the wall.
    const double t = tilt_deg * d2r, f = facing_deg * d2r;
    const Eigen::Vector3d face(std::cos(f), std::sin(f), 0);
    const Eigen::Vector3d a = -std::cos(t) * face + Eigen::Vector3d(0, 0, std::sin(t));
    const Eigen::Vector3d b = face.cross(Eigen::Vector3d(0, 0, 1));  // a x b = normal
    return std::make_pair(a, b);
  };
  std::vector<TruthPlane> p;
  p.push_back({"floor", {10, 19, 20}, ex, ey, 260, 196});
  p.push_back({"box top A (59 cm)", {35, 96, 59}, ex, ey, 41, 41});
  p.push_back({"box top B (137 cm)", {122, 111, 137}, ex, ey, 57, 57});
  auto w4 = tilted(79, 0);
  p.push_back({"tilted 79 facing +x", {0, 36 + 143, 25}, w4.first, w4.second, 65, 143});
  auto w5 = tilted(73, 90);
  p.push_back({"tilted 73 facing +y", {65, 9, 25}, w5.first, w5.second, 37.9, 130});
  auto w6 = tilted(78, 180);
  p.push_back({"tilted 78 facing -x", {280, 30, 25}, w6.first, w6.second, 64.9, 150});
  auto w7 = tilted(73, 270);
  p.push_back({"tilted 73 facing -y", {70 + 130, 225, 25}, w7.first, w7.second, 36.85, 130});
  p.push_back({"box top C (59 cm)", {40, 30, 59}, ex, ey, 42.5, 42.5});
  p.push_back({"box top D (90 cm)", {200, 150, 90}, ex, ey, 48.5, 48.5});
  return p;
}

/// spacing_cm: sample spacing; noise_cm: std of the offset along the normal.
inline PaperCloud make_paper_cloud(std::uint64_t seed = 1, double spacing_cm = 2.67,
                                   double noise_cm = 0.6) {
  PaperCloud c;
  c.planes = paper_planes();
  SplitMix rng(seed);
  for (std::size_t k = 0; k < c.planes.size(); ++k) {
    const TruthPlane& t = c.planes[k];
    const Eigen::Vector3d n = t.normal();
    const int na = std::max(1, static_cast<int>(std::lround(t.a_cm / spacing_cm)));
    const int nb = std::max(1, static_cast<int>(std::lround(t.b_cm / spacing_cm)));
    const double sa = t.a_cm / na, sb = t.b_cm / nb;
    for (int i = 0; i < na; ++i) {
      for (int j = 0; j < nb; ++j) {
        const double u = (i + 0.5 + 0.4 * (rng.uniform() - 0.5)) * sa;
        const double v = (j + 0.5 + 0.4 * (rng.uniform() - 0.5)) * sb;
        const Eigen::Vector3d p = t.corner_cm + u * t.axis_a + v * t.axis_b + noise_cm * rng.gauss() * n;
        c.xyz_cm.push_back(static_cast<float>(p.x()));
        c.xyz_cm.push_back(static_cast<float>(p.y()));
        c.xyz_cm.push_back(static_cast<float>(p.z()));
        c.truth_index.push_back(static_cast<int>(k));
      }
    }
  }
  return c;
}

/// The cloud in metres, as `--units cm` hands it to the engine.
inline std::vector<float> to_metres(const std::vector<float>& cm) {
  std::vector<float> m(cm.size());
  for (std::size_t i = 0; i < cm.size(); ++i) m[i] = cm[i] * 0.01f;
  return m;
}

}  // namespace levelscan::testing
