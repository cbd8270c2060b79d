#pragma once
/// What every format reader shares: the input bytes, the sink that scales, filters and counts
/// points, one-line error messages, and little/big-endian loads.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "levelscan/sim/point_io.hpp"
#include "text_scan.hpp"

namespace levelscan::sim::detail {

/// The bytes of one file, its name for messages, and the scale to metres.
struct Input {
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
  const std::string* name = nullptr;
  double metres_per_unit = 1.0;
};

/// Sets a failed result: status and "<file>: <where>: <what>", and drops any points.
inline void fail(ReadResult* r, const Input& in, Status status, const std::string& where,
                 std::string_view what) {
  r->status = status;
  r->error = *in.name;
  r->error += ": ";
  if (!where.empty()) {
    r->error += where;
    r->error += ": ";
  }
  r->error += what;
  r->cloud.xyz.clear();
  r->cloud.xyz.shrink_to_fit();
  r->stats = ReadStats{};
  r->viewpoint = Viewpoint{};
}

inline std::string at_line(std::size_t line) { return "line " + std::to_string(line); }
inline std::string at_byte(std::size_t offset) { return "byte " + std::to_string(offset); }

/// Receives point records in file units, keeps the finite ones in metres, counts the others.
class PointSink {
 public:
  PointSink(ReadResult* r, double metres_per_unit)
      : xyz_(&r->cloud.xyz), stats_(&r->stats), scale_(metres_per_unit) {}

  /// Reserves for `points` records; callers bound it by what the file's size can hold.
  void reserve(std::uint64_t points) { xyz_->reserve(static_cast<std::size_t>(points) * 3); }

  /// Adds one record; false when a finite coordinate does not fit a float once in metres.
  bool add(double x, double y, double z) {
    ++stats_->points_read;
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
      ++stats_->nan_skipped;
      return true;
    }
    const auto fx = static_cast<float>(x * scale_);
    const auto fy = static_cast<float>(y * scale_);
    const auto fz = static_cast<float>(z * scale_);
    if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz)) return false;
    xyz_->push_back(fx);
    xyz_->push_back(fy);
    xyz_->push_back(fz);
    return true;
  }

  /// Parses three coordinate tokens and adds them. In metres the float is rounded straight from
  /// the text; other units go through double. On failure *bad is the offending token's index.
  NumberError add_text(std::string_view tx, std::string_view ty, std::string_view tz, int* bad) {
    const std::string_view toks[3] = {tx, ty, tz};
    double v[3];
    for (int i = 0; i < 3; ++i) {
      NumberError e;
      if (scale_ == 1.0) {
        float f = 0.0f;
        e = parse_float(toks[i], &f);
        v[i] = static_cast<double>(f);
      } else {
        e = parse_double(toks[i], &v[i]);
      }
      if (e != NumberError::kNone) {
        *bad = i;
        return e;
      }
    }
    if (!add(v[0], v[1], v[2])) {
      *bad = -1;
      return NumberError::kOutOfRange;
    }
    return NumberError::kNone;
  }

  std::uint64_t records() const { return stats_->points_read; }

 private:
  std::vector<float>* xyz_;
  ReadStats* stats_;
  double scale_;
};

inline bool host_is_big_endian() {
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__)
  return __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
#else
  const std::uint16_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  return first == 0;
#endif
}

/// Loads an n-byte value (n <= 8) stored in the given byte order into host order.
template <typename T>
T load(const std::uint8_t* p, bool big_endian) {
  static_assert(sizeof(T) <= 8, "scalar too large");
  std::uint8_t bytes[sizeof(T)];
  std::memcpy(bytes, p, sizeof(T));
  if (big_endian != host_is_big_endian()) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) {
      const std::uint8_t t = bytes[i];
      bytes[i] = bytes[sizeof(T) - 1 - i];
      bytes[sizeof(T) - 1 - i] = t;
    }
  }
  T v;
  std::memcpy(&v, bytes, sizeof(T));
  return v;
}

/// A float (4 bytes) or double (8 bytes) coordinate, as double.
inline double load_real(const std::uint8_t* p, std::uint32_t size, bool big_endian) {
  return size == 8 ? load<double>(p, big_endian) : static_cast<double>(load<float>(p, big_endian));
}

/// True when every byte in [from, size) is NUL or blank: padding some writers leave (old PCL pads
/// binary_compressed files with zeros).
inline bool only_padding_after(const Input& in, std::size_t from) {
  for (std::size_t i = from; i < in.size; ++i) {
    const std::uint8_t c = in.data[i];
    if (c != 0 && c != ' ' && c != '\n' && c != '\r' && c != '\t') return false;
  }
  return true;
}

/// Readers per format; each fills r (cloud and stats) or fails it via fail().
void read_pcd(const Input& in, ReadResult* r);
void read_ply(const Input& in, ReadResult* r);
void read_text(const Input& in, ReadResult* r);

}  // namespace levelscan::sim::detail
