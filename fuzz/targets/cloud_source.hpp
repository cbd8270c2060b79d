#pragma once
/// Turns fuzz bytes into scan parameters and a point cloud. Parameters come mostly from plausible
/// sets (so scans get far), sometimes from raw float bits (NaN, Inf, zero, negative, huge). Points
/// come as chunks: raw float triples, millimetre grid triples, or whole planar patches (so the
/// engine finds planes and reaches its statistics), plus NaN/Inf points.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <vector>

#include "levelscan/core/scan_params.hpp"

namespace levelscan::fuzz {

inline float take_float(FuzzedDataProvider& in, std::initializer_list<float> plausible) {
  const auto pick = in.ConsumeIntegral<std::uint8_t>();
  if (pick < 232) return plausible.begin()[pick % plausible.size()];
  const auto bits = in.ConsumeIntegral<std::uint32_t>();
  float f = 0;
  std::memcpy(&f, &bits, sizeof(f));
  return f;
}

inline ScanParams take_params(FuzzedDataProvider& in) {
  ScanParams p;
  p.axis = static_cast<Axis>(in.ConsumeIntegralInRange<std::uint8_t>(0, 3));  // 3: invalid
  p.lvlS_m = take_float(in, {0.03f, 0.01f, 0.05f, 0.1f, 0.2f, 1e-4f});
  p.lvlRS = take_float(in, {3.0f, 1.0f, 2.0f, 5.0f, 0.5f});
  p.qD_m = take_float(in, {0.02f, 0.05f, 0.1f, 0.01f, 0.2f});
  p.close_px = in.ConsumeIntegralInRange<int>(-1, 4);
  p.open_px = in.ConsumeIntegralInRange<int>(-1, 4);
  p.fill_holes_max_m2 = take_float(in, {0.0f, 0.01f, 0.1f});
  p.min_area_m2 = take_float(in, {0.02f, 0.0f, 0.1f, 1.0f});
  p.min_points = in.ConsumeIntegralInRange<std::uint32_t>(0, 40);
  p.has_range = in.ConsumeIntegral<std::uint8_t>() < 40;
  p.range_lo_m = take_float(in, {0.0f, -1.0f, 1.0f, 2.5f});
  p.range_hi_m = take_float(in, {5.0f, 1.0f, 0.0f, 10.0f});
  p.spacing_m = take_float(in, {0.0f, 0.01f, 0.05f});
  p.project_from_origin = in.ConsumeBool();
  p.footprint_rad = take_float(in, {0.0f, 0.0f, 0.005f, 0.01f, 0.2f, 0.3f});
  p.footprint_tilt_rad = take_float(in, {0.0f, 0.0f, 0.02f, 0.003f, 0.25f});
  // One byte for three (the corpus's later bytes keep their meaning): labels, the cell model
  // and the cells' roll (the largest valid one, and the float just beyond it).
  const auto b = in.ConsumeIntegral<std::uint8_t>();
  p.label_points = b < 200;
  p.cells = (b & 1u) != 0 ? CellModel::kPinhole : CellModel::kPanTilt;
  const float rolls[4] = {0.0f, 0.3f, -kMaxCellRoll_rad, std::nextafter(kMaxCellRoll_rad, 1.0f)};
  p.cell_roll_rad = rolls[(b >> 1) & 3u];
  return p;
}

/// Appends points to xyz (interleaved) until the bytes run out or max_points is reached.
inline void take_points(FuzzedDataProvider& in, std::size_t max_points, std::vector<float>& xyz) {
  xyz.clear();
  auto push = [&](float x, float y, float z) {
    if (xyz.size() / 3 >= max_points) return;
    xyz.push_back(x);
    xyz.push_back(y);
    xyz.push_back(z);
  };
  while (in.remaining_bytes() > 0 && xyz.size() / 3 < max_points) {
    switch (in.ConsumeIntegral<std::uint8_t>() % 5u) {
      case 0: {  // raw bits: anything a float can be
        float c[3];
        for (float& v : c) {
          const auto bits = in.ConsumeIntegral<std::uint32_t>();
          std::memcpy(&v, &bits, sizeof(v));
        }
        push(c[0], c[1], c[2]);
        break;
      }
      case 1:
      case 2: {  // millimetres in +-32 m
        const float x = static_cast<float>(in.ConsumeIntegral<std::int16_t>()) * 0.001f;
        const float y = static_cast<float>(in.ConsumeIntegral<std::int16_t>()) * 0.001f;
        const float z = static_cast<float>(in.ConsumeIntegral<std::int16_t>()) * 0.001f;
        push(x, y, z);
        break;
      }
      case 3: {  // a planar patch: a grid on the plane c_axis = level, with small jitter
        const auto axis = in.ConsumeIntegralInRange<int>(0, 2);
        const float level = static_cast<float>(in.ConsumeIntegral<std::int8_t>()) * 0.05f;
        const float u0 = static_cast<float>(in.ConsumeIntegral<std::int8_t>()) * 0.05f;
        const float v0 = static_cast<float>(in.ConsumeIntegral<std::int8_t>()) * 0.05f;
        const int nu = in.ConsumeIntegralInRange<int>(1, 40);
        const int nv = in.ConsumeIntegralInRange<int>(1, 40);
        const float step = static_cast<float>(in.ConsumeIntegralInRange<int>(1, 50)) * 0.002f;
        const auto jitter = in.ConsumeIntegral<std::uint8_t>();
        for (int i = 0; i < nu; ++i) {
          for (int j = 0; j < nv; ++j) {
            const float k = level + static_cast<float>((i * 7 + j * 13 + jitter) % 11 - 5) * 1e-3f;
            const float u = u0 + static_cast<float>(i) * step;
            const float v = v0 + static_cast<float>(j) * step;
            if (axis == 0) push(k, u, v);
            if (axis == 1) push(u, k, v);
            if (axis == 2) push(u, v, k);
          }
        }
        break;
      }
      default: {  // a non-finite point
        const float bad[] = {std::numeric_limits<float>::quiet_NaN(),
                             std::numeric_limits<float>::infinity(),
                             -std::numeric_limits<float>::infinity()};
        const auto which = in.ConsumeIntegralInRange<int>(0, 2);
        const auto where = in.ConsumeIntegralInRange<int>(0, 2);
        float c[3] = {1.0f, 0.5f, 0.5f};
        c[where] = bad[which];
        push(c[0], c[1], c[2]);
        break;
      }
    }
  }
}

}  // namespace levelscan::fuzz
