#include "cloud_input.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "number_text.hpp"

namespace levelscan::tools {

bool parse_units_option(const std::string& text, sim::Units& out, std::string& error) {
  if (sim::parse_units(text, &out)) return true;
  error = "--units must be m, cm or mm (got " + text + ")";
  return false;
}

bool load_cloud(const std::string& path, sim::Units units, const Progress& progress,
                LoadedCloud& out, std::string& error) {
  progress.note("reading %s", path.c_str());
  const Stopwatch clock;
  sim::ReadResult r = sim::read_points(path, units);
  out.load_ms = clock.ms();
  if (!r.ok()) {
    error = r.error.empty() ? path + ": " + to_string(r.status) : r.error;
    return false;
  }
  out.path = path;
  out.units = units;
  out.cloud = std::move(r.cloud);
  out.stats = r.stats;
  out.viewpoint = r.viewpoint;
  out.in_sensor_frame = false;
  if (out.cloud.size() == 0) {
    error = path + ": no points" +
            (r.stats.nan_skipped > 0
                 ? " (all " + std::to_string(r.stats.nan_skipped) + " records are NaN or Inf)"
                 : std::string());
    return false;
  }
  progress.note("%zu points (%llu NaN/Inf skipped) in %.1f ms", out.cloud.size(),
                static_cast<unsigned long long>(r.stats.nan_skipped), out.load_ms);
  return true;
}

bool move_to_sensor_frame(LoadedCloud& in, const Progress& progress, std::string& error) {
  if (!in.viewpoint.given() || in.in_sensor_frame) return true;
  if (!sim::to_sensor_frame(in.viewpoint, in.cloud)) {
    error = in.path + ": VIEWPOINT moves points beyond float range";
    return false;
  }
  in.in_sensor_frame = true;
  const double* o = in.viewpoint.origin_m;
  progress.note("moved the points into the sensor's frame (VIEWPOINT origin %g;%g;%g m)", o[0], o[1], o[2]);
  return true;
}

CloudBox bounding_box(const CloudView& cloud) {
  CloudBox b;
  if (cloud.empty()) return b;
  b.min_m = b.max_m = cloud.point(0);
  for (std::size_t i = 1; i < cloud.size(); ++i) {
    const Eigen::Vector3f p = cloud.point(i);
    b.min_m = b.min_m.cwiseMin(p);
    b.max_m = b.max_m.cwiseMax(p);
  }
  return b;
}

std::string unit_hint(const LoadedCloud& in) {
  if (in.units != sim::Units::kMetres) return {};
  const CloudBox b = bounding_box(in.cloud.view());
  const float span_m = (b.max_m - b.min_m).maxCoeff();
  if (!(span_m > kUnitHintSpan_m)) return {};
  return in.path + ": the cloud spans " + num(span_m) + " m; if its unit is mm or cm, give --units";
}

namespace {

int axis_index(Axis a) { return static_cast<int>(a); }

/// Ceiling of a non-negative extent in cells, saturated to 2^40 (beyond every limit).
double cells(double extent_m, double cell_m) {
  return std::min(std::ceil(extent_m / cell_m), 1099511627776.0);
}

}  // namespace

bool within_point_limit(const LoadedCloud& in, std::string& error) {
  const std::size_t n = in.cloud.size();
  if (n <= kMaxPointsLimit) return true;
  const std::size_t k = (n + kMaxPointsLimit - 1) / kMaxPointsLimit;  // ceil(n / k) <= the limit
  error = in.path + ": " + std::to_string(n) + " points exceed the core's limit of " +
          std::to_string(kMaxPointsLimit) + " (keep every k-th point: --decimate " + std::to_string(k) + ")";
  return false;
}

void decimate_cloud(LoadedCloud& in, std::uint32_t every) {
  in.decimate = std::max<std::uint32_t>(every, 1);
  if (in.decimate == 1) return;
  std::vector<float>& xyz = in.cloud.xyz;
  const std::size_t n = in.cloud.size();
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; i += in.decimate, ++kept) {
    xyz[3 * kept] = xyz[3 * i];
    xyz[3 * kept + 1] = xyz[3 * i + 1];
    xyz[3 * kept + 2] = xyz[3 * i + 2];
  }
  xyz.resize(3 * kept);
  in.decimated_out = n - kept;
}

bool capacities_for(const LoadedCloud& in, const ScanParams& params, bool auto_qd,
                    Capacities& out, std::string& error) {
  out = Capacities{};
  if (!within_point_limit(in, error)) return false;
  const std::size_t n = in.cloud.size();
  out.max_points = static_cast<std::uint32_t>(std::max<std::size_t>(n, 1));
  out.max_planes = kMaxPlanesLimit;

  const CloudBox box = bounding_box(in.cloud.view());
  const Eigen::Vector3f ext = box.max_m - box.min_m;
  const int k = axis_index(params.axis);
  const int ua = k == 0 ? 1 : 0, va = k == 2 ? 1 : 2;

  // Each level step advances the window by at least lvlS (Eq. 8).
  const double levels = cells(static_cast<double>(ext[k]), static_cast<double>(params.lvlS_m)) + 2.0;
  if (levels > kMaxLevelsLimit) {
    error = "--lvlS " + num(params.lvlS_m) + ": " +
            std::to_string(static_cast<long long>(levels)) + " levels over the cloud's " +
            num(ext[k]) + " m exceed the core's limit of " +
            std::to_string(kMaxLevelsLimit) + "; use a larger --lvlS";
    return false;
  }
  out.max_levels = std::max(kDefaultMaxLevels, static_cast<std::uint32_t>(levels));

  if (auto_qd) {
    // The forward view picks qD from the point spacing and coarsens it to fit the image
    // capacity. It is tuned with the default capacity, kept here: a larger one gives a finer qD
    // that changes its results (office_door_flush: the flush leaf is then taken for an opening).
    return out.valid();
  }
  // A level image spans at most the cloud's in-plane extent (10 % more for the forward view's
  // projection along rays), plus the scanner's padding.
  const double qd = static_cast<double>(params.qD_m);
  const double pad = 16.0 + 2.0 * (params.close_px + params.open_px);
  const double w = cells(1.1 * static_cast<double>(ext[ua]), qd) + pad;
  const double h = cells(1.1 * static_cast<double>(ext[va]), qd) + pad;
  const double side = std::max(w, h), pixels = w * h;
  if (side > kMaxImageSideLimit || pixels > kMaxImagePixelsLimit) {
    error = "--qD " + num(params.qD_m) + ": level images up to " +
            std::to_string(static_cast<long long>(w)) + " x " +
            std::to_string(static_cast<long long>(h)) + " pixels exceed the core's limit (" +
            std::to_string(kMaxImageSideLimit) + " a side, " +
            std::to_string(kMaxImagePixelsLimit) + " in all); use a larger --qD";
    return false;
  }
  out.max_image_side = static_cast<std::uint32_t>(std::max(side, double{kDefaultMaxImageSide}));
  out.max_image_pixels =
      static_cast<std::uint32_t>(std::max(pixels, double{kDefaultMaxImagePixels}));
  if (!out.valid()) {
    error = in.path + ": no valid workspace for this cloud and these parameters";
    return false;
  }
  return true;
}

}  // namespace levelscan::tools
