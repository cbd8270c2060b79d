// The rangefinder: one ray per grid cell (pan/tilt angles or a pinhole's image), first hit among
// the scene's rectangles, range noise and dropouts from counter-based draws keyed by (seed, ray
// index).
#include <algorithm>
#include <cmath>

#include "levelscan/sim/scene.hpp"
#include "scene_internal.hpp"
#include "splitmix.hpp"

namespace levelscan::sim {

namespace {
constexpr std::uint64_t kStreamDropout = 0;
constexpr std::uint64_t kStreamNoise = 2;  // uses 2 and 3
constexpr std::uint64_t kStreamJitterPan = 4, kStreamJitterTilt = 5;
constexpr std::uint64_t kStreamRandomPan = 6, kStreamRandomTilt = 7;
}  // namespace

Status generate(const SceneSpec& scene, const ScannerSpec& scanner, std::uint64_t seed,
                std::vector<float>& xyz_out, SceneTruth& truth_out,
                std::vector<SurfaceKind>* labels_out) {
  xyz_out.clear();
  if (labels_out != nullptr) labels_out->clear();
  LEVELSCAN_TRY(compute_truth(scene, scanner, truth_out));
  std::vector<Surface> surfaces;
  LEVELSCAN_TRY(build_surfaces(scene, surfaces));

  const Eigen::Matrix3d r = room_from_sensor(scanner);
  const Eigen::Vector3d s = scanner.position_m;
  const detail::RayGrid grid = detail::ray_grid(scene, scanner);
  const bool pinhole = scanner.projection == Projection::kPinhole;
  // The first column's and row's pan and tilt (radians), or their u = y/x and v = z/x.
  const double pan0 = pinhole ? std::tan(scanner.pan_min_deg * detail::kDegToRad)
                              : scanner.pan_min_deg * detail::kDegToRad;
  const double tilt0 = pinhole ? std::tan(scanner.tilt_min_deg * detail::kDegToRad)
                               : scanner.tilt_min_deg * detail::kDegToRad;

  // Per column: the pan's cos and sin, or the pinhole's u.
  std::vector<double> cos_pan(pinhole ? 0 : grid.columns);
  std::vector<double> sin_pan(pinhole ? 0 : grid.columns);
  std::vector<double> col_u(pinhole ? grid.columns : 0);
  for (std::size_t c = 0; c < grid.columns; ++c) {
    const double pan = pan0 + static_cast<double>(c) * grid.pan_step;
    if (pinhole) {
      col_u[c] = pan;
    } else {
      cos_pan[c] = std::cos(pan);
      sin_pan[c] = std::sin(pan);
    }
  }
  xyz_out.reserve(3 * grid.columns * grid.rows);
  if (labels_out != nullptr) labels_out->reserve(grid.columns * grid.rows);

  const bool noisy = scanner.range_noise_m > 0.0;
  const bool drops = scanner.dropout_probability > 0.0;
  const bool jitters = scanner.angle_jitter > 0.0 && !scanner.random_directions;
  // Random directions: over the field of view, the outermost rays' pan (or u) and sine of tilt
  // (or v), as the truth clips to it.
  const double pan_lo = pan0;
  const double pan_span = static_cast<double>(grid.columns - 1) * grid.pan_step;
  const double tilt_hi = tilt0 + static_cast<double>(grid.rows - 1) * grid.tilt_step;
  const double sin_tilt_lo = pinhole ? tilt0 : std::sin(tilt0);
  const double sin_span = pinhole ? tilt_hi - tilt0 : std::sin(tilt_hi) - std::sin(tilt0);
  std::size_t points = 0;
  std::size_t dropouts = 0;
  std::size_t misses = 0;
  for (std::size_t row = 0; row < grid.rows; ++row) {
    const double tilt = tilt0 + static_cast<double>(row) * grid.tilt_step;
    const double ct = std::cos(tilt);
    const double st = std::sin(tilt);
    for (std::size_t col = 0; col < grid.columns; ++col) {
      const std::uint64_t index = row * grid.columns + col;
      if (drops && detail::unit_from_bits(detail::keyed_bits(seed, index, kStreamDropout)) <=
                       scanner.dropout_probability) {
        ++dropouts;
        continue;
      }
      Eigen::Vector3d ds = pinhole ? Eigen::Vector3d(1.0, col_u[col], tilt).normalized()
                                   : Eigen::Vector3d(ct * cos_pan[col], ct * sin_pan[col], st);
      if (scanner.random_directions) {
        const double pan = pan_lo + pan_span * detail::unit_from_bits(detail::keyed_bits(seed, index, kStreamRandomPan));
        const double st_r = sin_tilt_lo + sin_span * detail::unit_from_bits(detail::keyed_bits(seed, index, kStreamRandomTilt));
        const double ct_r = std::sqrt(std::max(0.0, 1.0 - st_r * st_r));
        ds = pinhole ? Eigen::Vector3d(1.0, pan, st_r).normalized()
                     : Eigen::Vector3d(ct_r * std::cos(pan), ct_r * std::sin(pan), st_r);
      } else if (jitters) {
        auto draw = [&](std::uint64_t stream) {
          return scanner.angle_jitter * (2.0 * detail::unit_from_bits(detail::keyed_bits(seed, index, stream)) - 1.0);
        };
        const double pan =
            pan0 + (static_cast<double>(col) + draw(kStreamJitterPan)) * grid.pan_step;
        const double jt = tilt + draw(kStreamJitterTilt) * grid.tilt_step;
        ds = pinhole ? Eigen::Vector3d(1.0, pan, jt).normalized()
                     : Eigen::Vector3d(std::cos(jt) * std::cos(pan), std::cos(jt) * std::sin(pan),
                                       std::sin(jt));
      }
      const Eigen::Vector3d dw = r * ds;
      std::size_t hit = 0;
      const double t = detail::first_hit(surfaces, s, dw, 0.0, scanner.max_range_m, &hit);
      if (t < 0.0) {
        ++misses;
        continue;
      }
      double range = t;
      if (noisy) range += scanner.range_noise_m * detail::keyed_normal(seed, index, kStreamNoise);
      const Eigen::Vector3d p = ds * range;
      xyz_out.push_back(static_cast<float>(p.x()));
      xyz_out.push_back(static_cast<float>(p.y()));
      xyz_out.push_back(static_cast<float>(p.z()));
      if (labels_out != nullptr) labels_out->push_back(surfaces[hit].kind);
      ++points;
    }
  }
  truth_out.points = points;
  truth_out.dropouts = dropouts;
  truth_out.misses = misses;
  return Status::kOk;
}

}  // namespace levelscan::sim
