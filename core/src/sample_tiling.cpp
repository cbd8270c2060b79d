#include "sample_tiling.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sample_cells.hpp"

namespace levelscan::detail {

TilingProbe::TilingProbe()
    : u_(kMaxPoints),
      v_(kMaxPoints),
      count_(std::size_t{kSide_px} * kSide_px),
      bucket_first_(std::size_t{kBuckets} * kBuckets + 1),
      bucket_points_(kMaxPoints) {
  begin(0, 0, 0, 0, 0);
}

void TilingProbe::begin(float u0_m, float v0_m, float side_m, float margin_m, float depth_m) {
  n_ = 0;
  active_ = side_m > 0 && margin_m >= 0 && depth_m > 0 && std::isfinite(u0_m) && std::isfinite(v0_m) &&
            std::isfinite(side_m) && std::isfinite(margin_m) && std::isfinite(depth_m);
  u0_ = u0_m;
  v0_ = v0_m;
  side_ = side_m;
  margin_ = margin_m;
  depth_ = depth_m;
  set_window();
}

void TilingProbe::set_window() {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  lo_u_ = active_ ? u0_ - margin_ : nan;
  hi_u_ = active_ ? u0_ + side_ + margin_ : nan;
  lo_v_ = active_ ? v0_ - margin_ : nan;
  hi_v_ = active_ ? v0_ + side_ + margin_ : nan;
}

// A side 0.8 times as long (the points in it about 0.64 of those kept), about the same centre,
// until some room is left: the points outside go. Points that fill the probe however small the
// patch (all in one spot: no scan's) end the measure.
void TilingProbe::shrink() {
  for (int round = 0; round < kMaxShrinks && n_ == kMaxPoints; ++round) {
    const float cut = 0.1f * side_;
    u0_ += cut;
    v0_ += cut;
    side_ -= 2.0f * cut;
    set_window();
    std::size_t kept = 0;
    for (std::size_t i = 0; i < n_; ++i) {
      if (u_[i] >= lo_u_ && u_[i] < hi_u_ && v_[i] >= lo_v_ && v_[i] < hi_v_) {
        u_[kept] = u_[i];
        v_[kept] = v_[i];
        ++kept;
      }
    }
    n_ = kept;
  }
  if (n_ == kMaxPoints) {
    active_ = false;
    set_window();
  }
}

float TilingProbe::share(float half_u_rad, float half_v_rad, CellModel model, float roll_rad) {
  if (!active_ || !(half_u_rad > 0) || !(half_v_rad > 0) || !(std::fabs(roll_rad) <= kMaxCellRoll_rad)) return 0;
  std::fill(count_.begin(), count_.end(), std::uint8_t{0});
  const float inv_px = static_cast<float>(kSide_px) / side_;
  const auto side_px = static_cast<std::int32_t>(kSide_px);
  const CellRoll roll(roll_rad);
  std::uint32_t inside = 0;
  float k[kCellChunk], hu[kCellChunk], hv[kCellChunk];
  std::fill(k, k + kCellChunk, depth_);
  auto count = [&](std::uint32_t y, std::uint32_t x0, std::uint32_t x1) {
    std::uint8_t* const row = count_.data() + static_cast<std::size_t>(y) * kSide_px;
    for (std::uint32_t x = x0; x <= x1; ++x) row[x] = static_cast<std::uint8_t>(std::min(row[x] + 1, 255));
  };
  for (std::size_t c0 = 0; c0 < n_; c0 += kCellChunk) {
    const auto m = static_cast<std::uint32_t>(std::min<std::size_t>(kCellChunk, n_ - c0));
    const float* pu = u_.data() + c0;
    const float* pv = v_.data() + c0;
    rolled_cell_half_sides(model, roll, pu, pv, k, half_u_rad, half_v_rad, m, hu, hv);
    for (std::uint32_t i = 0; i < m; ++i) {
      const float u = (u_[c0 + i] - u0_) * inv_px, v = (v_[c0 + i] - v0_) * inv_px;
      if (u >= 0 && u < static_cast<float>(kSide_px) && v >= 0 && v < static_cast<float>(kSide_px)) ++inside;
      if (roll.turned()) {
        turned_cell_rows(roll, u - 0.5f, v - 0.5f, hu[i] * inv_px, hv[i] * inv_px, side_px - 1, side_px - 1, count);
        continue;
      }
      // The pixels whose centres the cell holds (cells that abut share none).
      const float au = hu[i] * inv_px, av = hv[i] * inv_px;
      const auto x0 = static_cast<std::int32_t>(std::max(0.0f, std::ceil(u - au - 0.5f)));
      const auto x1 = static_cast<std::int32_t>(std::min(static_cast<float>(side_px), std::ceil(u + au - 0.5f)));
      const auto y0 = static_cast<std::int32_t>(std::max(0.0f, std::ceil(v - av - 0.5f)));
      const auto y1 = static_cast<std::int32_t>(std::min(static_cast<float>(side_px), std::ceil(v + av - 0.5f)));
      for (std::int32_t y = y0; y < y1; ++y) {
        std::uint8_t* const row = count_.data() + static_cast<std::size_t>(y) * kSide_px;
        for (std::int32_t x = x0; x < x1; ++x) row[x] = static_cast<std::uint8_t>(std::min(row[x] + 1, 255));
      }
    }
  }
  if (inside < kMinPoints) return 0;
  std::uint64_t covered = 0, cells = 0;
  for (const std::uint8_t c : count_) {
    covered += c > 0 ? 1u : 0u;
    cells += c;
  }
  return cells > 0 ? static_cast<float>(static_cast<double>(covered) / static_cast<double>(cells)) : 0.0f;
}

float TilingProbe::grid_roll(float spacing_m, float& strength) {
  strength = 0;
  if (!active_ || n_ < kMinPoints || !(spacing_m > 0) || !std::isfinite(spacing_m)) return 0;
  // Buckets two spacings wide or more: a point's nearest neighbour lies in its own or the next
  // ones, even where the spacing from the wall's area is short.
  const float extent = side_ + 2.0f * margin_;
  const float bucket_m = std::max(2.0f * spacing_m, extent / static_cast<float>(kBuckets));
  // A spacing that leaves the patch under kMinBuckets buckets a side is not its samples' (and
  // would make every point search all the others).
  if (!std::isfinite(extent) || !std::isfinite(bucket_m) || extent < kMinBuckets * bucket_m) return 0;
  const auto nb = static_cast<std::uint32_t>(std::clamp(std::ceil(extent / bucket_m), 1.0f, static_cast<float>(kBuckets)));
  auto bucket = [&](float a, float lo) {
    return static_cast<std::uint32_t>(std::clamp((a - lo) / bucket_m, 0.0f, static_cast<float>(nb - 1)));
  };
  const float lo_u = u0_ - margin_, lo_v = v0_ - margin_;
  const auto buckets = static_cast<std::ptrdiff_t>(nb) * static_cast<std::ptrdiff_t>(nb);
  std::fill(bucket_first_.begin(), bucket_first_.begin() + buckets + 1, std::uint16_t{0});
  for (std::size_t i = 0; i < n_; ++i) ++bucket_first_[bucket(v_[i], lo_v) * nb + bucket(u_[i], lo_u) + 1];
  for (std::uint32_t b = 0; b < nb * nb; ++b) bucket_first_[b + 1] = static_cast<std::uint16_t>(bucket_first_[b + 1] + bucket_first_[b]);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::uint32_t b = bucket(v_[i], lo_v) * nb + bucket(u_[i], lo_u);
    bucket_points_[bucket_first_[b]++] = static_cast<std::uint16_t>(i);
  }
  for (std::uint32_t b = nb * nb; b > 0; --b) bucket_first_[b] = bucket_first_[b - 1];  // (back to the firsts)
  bucket_first_[0] = 0;
  // Neighbours closer than a quarter spacing are the same ray twice (or two returns of one).
  const float min2 = 0.0625f * spacing_m * spacing_m;
  double sum_c = 0, sum_s = 0;
  std::uint32_t used = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    const std::uint32_t bu = bucket(u_[i], lo_u), bv = bucket(v_[i], lo_v);
    float best = std::numeric_limits<float>::infinity(), du = 0, dv = 0;
    for (std::uint32_t y = bv > 0 ? bv - 1 : 0; y <= std::min(bv + 1, nb - 1); ++y) {
      for (std::uint32_t x = bu > 0 ? bu - 1 : 0; x <= std::min(bu + 1, nb - 1); ++x) {
        for (std::uint32_t k = bucket_first_[y * nb + x]; k < bucket_first_[y * nb + x + 1]; ++k) {
          const std::uint32_t j = bucket_points_[k];
          const float eu = u_[j] - u_[i], ev = v_[j] - v_[i], d2 = eu * eu + ev * ev;
          if (d2 >= min2 && d2 < best) {
            best = d2;
            du = eu;
            dv = ev;
          }
        }
      }
    }
    if (!(best <= bucket_m * bucket_m)) continue;
    const double a = 4.0 * std::atan2(static_cast<double>(dv), static_cast<double>(du));  // modulo a right angle
    sum_c += std::cos(a);
    sum_s += std::sin(a);
    ++used;
  }
  if (used < kMinPoints) return 0;
  strength = static_cast<float>(std::hypot(sum_c, sum_s) / used);
  return static_cast<float>(0.25 * std::atan2(sum_s, sum_c));
}

std::size_t TilingProbe::bytes() const {
  return (u_.capacity() + v_.capacity()) * sizeof(float) + count_.capacity() +
         (bucket_first_.capacity() + bucket_points_.capacity()) * sizeof(std::uint16_t) + sizeof(*this);
}

float cell_scale_for_share(float share) {
  if (!(share > 0) || share >= kGridShare) return 1.0f;
  const float t = kGridShare - share;
  return std::min(1.0f + t * (kScaleSlope + t * kScaleCurve), kMaxCellScale);
}

}  // namespace levelscan::detail
