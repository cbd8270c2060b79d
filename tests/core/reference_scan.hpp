#pragma once
// A slow, obvious implementation of one level scan, written straight from DESIGN.md: sort by
// the axis, linear window sums, a dense image per level, per-pixel morphology, BFS labelling and
// double-precision statistics. The fast engine must agree with it on every random cloud.
//
// It shares only the specification's quantisation (ticks of lvlS/4096 along the axis, pixels
// floor(c/qD) on an absolute grid) so that the two agree exactly on membership.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <vector>

#include "levelscan/core/config.hpp"
#include "levelscan/core/scan_params.hpp"

namespace levelscan::testing {

struct RefPlane {
  std::uint32_t level_index = 0;
  double level_m = 0;
  std::uint32_t points = 0, pixels = 0, boundary_edges = 0;
  double raster_area_m2 = 0, area_m2 = 0;
  double mean[3] = {0, 0, 0}, std[3] = {0, 0, 0};
  std::vector<std::uint32_t> members;  // input indices
};

inline void ref_other_axes(int k, int& u, int& v) {
  u = k == 0 ? 1 : 0;
  v = k == 2 ? 1 : 2;
}

inline std::vector<RefPlane> reference_scan(const std::vector<float>& xyz, const ScanParams& p) {
  const int k = static_cast<int>(p.axis);
  int ua = 0, va = 0;
  ref_other_axes(k, ua, va);
  const auto K = static_cast<std::size_t>(k), UA = static_cast<std::size_t>(ua),
             VA = static_cast<std::size_t>(va);
  const std::size_t n = xyz.size() / 3;
  std::vector<std::uint32_t> idx;
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = &xyz[3 * i];
    if (!std::isfinite(q[0]) || !std::isfinite(q[1]) || !std::isfinite(q[2])) continue;
    if (p.has_range && (q[K] < p.range_lo_m || q[K] > p.range_hi_m)) continue;
    idx.push_back(static_cast<std::uint32_t>(i));
    lo = std::min(lo, static_cast<double>(q[K]));
    hi = std::max(hi, static_cast<double>(q[K]));
  }
  std::vector<RefPlane> planes;
  if (idx.empty()) return planes;
  if (p.has_range) {
    lo = static_cast<double>(p.range_lo_m);
    hi = static_cast<double>(p.range_hi_m);
  }
  const double tick_m = static_cast<double>(p.lvlS_m) / kTicksPerLevelStep;
  const double inv_tick = 1.0 / tick_m;
  const auto max_tick = static_cast<std::int64_t>(std::floor((hi - lo) / tick_m));
  std::vector<std::int64_t> tick(n, 0);
  for (auto i : idx) {
    double t = std::floor((static_cast<double>(xyz[3 * i + K]) - lo) * inv_tick);
    t = std::min(std::max(t, 0.0), static_cast<double>(max_tick));
    tick[i] = static_cast<std::int64_t>(t);
  }
  const double step = kTicksPerLevelStep;
  const float inv_q = 1.0f / p.qD_m;
  const auto qd = static_cast<double>(p.qD_m);
  double drl = 0;
  std::uint32_t level_index = 0;
  while (drl <= static_cast<double>(max_tick)) {
    const auto a = static_cast<std::int64_t>(std::ceil(drl));
    const auto b = static_cast<std::int64_t>(
        std::floor(std::min(drl + static_cast<double>(p.lvlRS) * step, static_cast<double>(max_tick))));
    std::int64_t sum = 0, cnt = 0;
    for (auto i : idx) {
      if (tick[i] >= a && tick[i] <= b) {
        sum += tick[i];
        ++cnt;
      }
    }
    if (cnt == 0) {
      std::int64_t next = -1;
      for (auto i : idx) {
        if (tick[i] > b && (next < 0 || tick[i] < next)) next = tick[i];
      }
      if (next < 0) break;
      drl = static_cast<double>(next);
      continue;
    }
    const double dl = static_cast<double>(sum) / static_cast<double>(cnt);
    const auto wlo = static_cast<std::int64_t>(std::ceil(dl - step));
    const auto whi = static_cast<std::int64_t>(std::floor(dl + step));
    std::vector<std::uint32_t> lvl;
    for (auto i : idx) {
      if (tick[i] >= wlo && tick[i] <= whi) lvl.push_back(i);
    }
    if (lvl.empty()) {  // the estimation window had points, but none lie within lvlS of dL
      ++level_index;
      drl = dl + step;
      continue;
    }
    // Dense image on the absolute pixel grid, padded far beyond any kernel.
    const long pad = 2 * (p.close_px + p.open_px) + 4;
    long gx0 = 1L << 40, gy0 = 1L << 40, gx1 = -(1L << 40), gy1 = -(1L << 40);
    std::vector<long> px(lvl.size()), py(lvl.size());
    for (std::size_t j = 0; j < lvl.size(); ++j) {
      px[j] = static_cast<long>(std::floor(xyz[3 * lvl[j] + UA] * inv_q));
      py[j] = static_cast<long>(std::floor(xyz[3 * lvl[j] + VA] * inv_q));
      gx0 = std::min(gx0, px[j]);
      gy0 = std::min(gy0, py[j]);
      gx1 = std::max(gx1, px[j]);
      gy1 = std::max(gy1, py[j]);
    }
    const long ox = gx0 - pad, oy = gy0 - pad;
    const long w = gx1 - ox + 1 + pad, h = gy1 - oy + 1 + pad;
    std::vector<std::uint8_t> img(static_cast<std::size_t>(w * h), 0);
    auto at = [&](std::vector<std::uint8_t>& im, long x, long y) -> std::uint8_t& {
      return im[static_cast<std::size_t>(y * w + x)];
    };
    for (std::size_t j = 0; j < lvl.size(); ++j) at(img, px[j] - ox, py[j] - oy) = 1;
    auto morph = [&](std::vector<std::uint8_t>& im, int r, bool dil) {
      std::vector<std::uint8_t> out(im.size(), 0);
      for (long y = 0; y < h; ++y) {
        for (long x = 0; x < w; ++x) {
          bool any = false, all = true;
          for (long dy = -r; dy <= r; ++dy) {
            for (long dx = -r; dx <= r; ++dx) {
              const long xx = x + dx, yy = y + dy;
              const bool v = xx >= 0 && yy >= 0 && xx < w && yy < h && at(im, xx, yy);
              any = any || v;
              all = all && v;
            }
          }
          at(out, x, y) = (dil ? any : all) ? 1 : 0;
        }
      }
      im.swap(out);
    };
    if (p.close_px > 0) {
      morph(img, p.close_px, true);
      morph(img, p.close_px, false);
    }
    if (p.open_px > 0) {
      morph(img, p.open_px, false);
      morph(img, p.open_px, true);
    }
    if (p.fill_holes_max_m2 > 0) {  // fill enclosed background components (8-connected) up to the size
      std::vector<int> bl(img.size(), -1);
      for (long y = 0; y < h; ++y) {
        for (long x = 0; x < w; ++x) {
          if (at(img, x, y) || bl[static_cast<std::size_t>(y * w + x)] >= 0) continue;
          std::vector<std::pair<long, long>> comp{{x, y}};
          bl[static_cast<std::size_t>(y * w + x)] = 1;
          bool border = false;
          for (std::size_t q = 0; q < comp.size(); ++q) {
            auto [cx, cy] = comp[q];
            if (cx == 0 || cy == 0 || cx == w - 1 || cy == h - 1) border = true;
            for (long dy = -1; dy <= 1; ++dy) {
              for (long dx = -1; dx <= 1; ++dx) {
                const long xx = cx + dx, yy = cy + dy;
                if (xx < 0 || yy < 0 || xx >= w || yy >= h || at(img, xx, yy)) continue;
                int& m = bl[static_cast<std::size_t>(yy * w + xx)];
                if (m < 0) {
                  m = 1;
                  comp.emplace_back(xx, yy);
                }
              }
            }
          }
          const double max_px = static_cast<double>(p.fill_holes_max_m2) / (qd * qd);
          if (!border && static_cast<double>(comp.size()) <= max_px) {
            for (auto [cx, cy] : comp) at(img, cx, cy) = 1;
          }
        }
      }
    }
    // BFS labelling, labels in raster order of each component's first pixel.
    std::vector<int> lab(img.size(), -1);
    int ncomp = 0;
    std::vector<std::uint32_t> comp_pixels, comp_edges;
    for (long y = 0; y < h; ++y) {
      for (long x = 0; x < w; ++x) {
        if (!at(img, x, y) || lab[static_cast<std::size_t>(y * w + x)] >= 0) continue;
        std::deque<std::pair<long, long>> q{{x, y}};
        lab[static_cast<std::size_t>(y * w + x)] = ncomp;
        std::uint32_t pixels = 0, edges = 0;
        while (!q.empty()) {
          auto [cx, cy] = q.front();
          q.pop_front();
          ++pixels;
          const long n4[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
          for (auto& d : n4) {
            const long xx = cx + d[0], yy = cy + d[1];
            if (!(xx >= 0 && yy >= 0 && xx < w && yy < h && at(img, xx, yy))) ++edges;
          }
          for (long dy = -1; dy <= 1; ++dy) {
            for (long dx = -1; dx <= 1; ++dx) {
              const long xx = cx + dx, yy = cy + dy;
              if (xx < 0 || yy < 0 || xx >= w || yy >= h || !at(img, xx, yy)) continue;
              int& l = lab[static_cast<std::size_t>(yy * w + xx)];
              if (l < 0) {
                l = ncomp;
                q.emplace_back(xx, yy);
              }
            }
          }
        }
        comp_pixels.push_back(pixels);
        comp_edges.push_back(edges);
        ++ncomp;
      }
    }
    for (int c = 0; c < ncomp; ++c) {
      const double raster = comp_pixels[static_cast<std::size_t>(c)] * qd * qd;
      if (raster < 0.5 * static_cast<double>(p.min_area_m2)) continue;
      RefPlane rp;
      rp.level_index = level_index;
      rp.level_m = lo + (dl + 0.5) * tick_m;
      rp.pixels = comp_pixels[static_cast<std::size_t>(c)];
      rp.boundary_edges = comp_edges[static_cast<std::size_t>(c)];
      double s1[3] = {0, 0, 0}, s2[3] = {0, 0, 0};
      for (std::size_t j = 0; j < lvl.size(); ++j) {
        if (lab[static_cast<std::size_t>((py[j] - oy) * w + (px[j] - ox))] != c) continue;
        rp.members.push_back(lvl[j]);
        for (int d = 0; d < 3; ++d) {
          const double val = d == k ? lo + (static_cast<double>(tick[lvl[j]]) + 0.5) * tick_m
                                    : static_cast<double>(xyz[3 * lvl[j] + static_cast<std::size_t>(d)]);
          s1[d] += val;
          s2[d] += val * val;
        }
      }
      rp.points = static_cast<std::uint32_t>(rp.members.size());
      if (rp.points == 0) continue;
      for (int d = 0; d < 3; ++d) {
        rp.mean[d] = s1[d] / rp.points;
        rp.std[d] = std::sqrt(std::max(0.0, s2[d] / rp.points - rp.mean[d] * rp.mean[d]));
      }
      const double perim = rp.boundary_edges * qd;
      auto s = static_cast<double>(p.spacing_m);
      double area = raster;
      if (s <= 0) {
        for (int it = 0; it < 3; ++it) {
          s = std::sqrt(std::max(area, 0.0) / rp.points);
          area = raster - 0.5 * (qd - s) * perim;
        }
      }
      rp.raster_area_m2 = raster;
      rp.area_m2 = std::max(raster - 0.5 * (qd - s) * perim, 0.0);
      if (rp.area_m2 >= static_cast<double>(p.min_area_m2) && rp.points >= p.min_points &&
          rp.std[k] <= static_cast<double>(p.lvlS_m)) {
        planes.push_back(rp);
      }
    }
    ++level_index;
    drl = dl + step;
  }
  return planes;
}

}  // namespace levelscan::testing
