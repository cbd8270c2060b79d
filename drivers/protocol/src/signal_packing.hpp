#pragma once
// Private: little-endian (Intel, DBC "@1") signal packing shared by every message codec.
// A signal is `length` bits starting at bit `start` (bit = byte * 8 + bit-in-byte), raw value
// scaled by `factor` to physical units, exactly as a DBC signal with offset 0.
#include <cmath>
#include <cstdint>

namespace levelscan::protocol::detail {

struct SignalSpec {
  std::uint16_t start;
  std::uint8_t length;
  bool is_signed;
  double factor;

  constexpr std::int64_t raw_min() const {
    return is_signed ? -(std::int64_t{1} << (length - 1)) : 0;
  }
  constexpr std::int64_t raw_max() const {
    return is_signed ? (std::int64_t{1} << (length - 1)) - 1 : (std::int64_t{1} << length) - 1;
  }
};

inline void put_raw(std::uint8_t* data, const SignalSpec& s, std::uint64_t raw) {
  for (unsigned i = 0; i < s.length; ++i) {
    const unsigned bit = s.start + i;
    const auto mask = static_cast<std::uint8_t>(1u << (bit % 8));
    if ((raw >> i) & 1u) {
      data[bit / 8] = static_cast<std::uint8_t>(data[bit / 8] | mask);
    } else {
      data[bit / 8] = static_cast<std::uint8_t>(data[bit / 8] & ~mask);
    }
  }
}

inline std::uint64_t get_raw(const std::uint8_t* data, const SignalSpec& s) {
  std::uint64_t raw = 0;
  for (unsigned i = 0; i < s.length; ++i) {
    const unsigned bit = s.start + i;
    if ((data[bit / 8] >> (bit % 8)) & 1u) raw |= std::uint64_t{1} << i;
  }
  return raw;
}

/// The raw value as a signed or unsigned integer (two's complement sign extension).
inline std::int64_t get_int(const std::uint8_t* data, const SignalSpec& s) {
  const std::uint64_t raw = get_raw(data, s);
  if (s.is_signed && ((raw >> (s.length - 1)) & 1u)) {
    return static_cast<std::int64_t>(raw) - (std::int64_t{1} << s.length);
  }
  return static_cast<std::int64_t>(raw);
}

/// Writes an integer, saturated to the signal's range.
inline void put_int(std::uint8_t* data, const SignalSpec& s, std::int64_t value) {
  if (value < s.raw_min()) value = s.raw_min();
  if (value > s.raw_max()) value = s.raw_max();
  const std::uint64_t mask =
      s.length >= 64 ? ~std::uint64_t{0} : ((std::uint64_t{1} << s.length) - 1u);
  put_raw(data, s, static_cast<std::uint64_t>(value) & mask);
}

/// Rounds physical / factor to the nearest raw value, saturated; NaN gives 0.
inline std::int64_t to_raw(const SignalSpec& s, double physical) {
  if (std::isnan(physical)) return 0;
  const double scaled = physical / s.factor;
  if (scaled <= static_cast<double>(s.raw_min())) return s.raw_min();
  if (scaled >= static_cast<double>(s.raw_max())) return s.raw_max();
  return static_cast<std::int64_t>(std::llround(scaled));
}

inline void put_phys(std::uint8_t* data, const SignalSpec& s, float physical) {
  put_int(data, s, to_raw(s, static_cast<double>(physical)));
}

inline float get_phys(const std::uint8_t* data, const SignalSpec& s) {
  return static_cast<float>(static_cast<double>(get_int(data, s)) * s.factor);
}

}  // namespace levelscan::protocol::detail
