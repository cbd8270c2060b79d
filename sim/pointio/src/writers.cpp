// Writers: the whole file is built in memory, then written with one fwrite and checked fclose.
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <exception>
#include <limits>
#include <new>
#include <string>
#include <utility>
#include <vector>

#include "file_names.hpp"
#include "levelscan/sim/lzf.hpp"
#include "levelscan/sim/point_io.hpp"

namespace levelscan::sim {
namespace {

WriteResult failure(Status status, const std::string& path, const std::string& what) {
  WriteResult w;
  w.status = status;
  w.error = path + ": " + what;
  return w;
}

WriteResult write_file(const std::string& path, const std::string& bytes) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    const int err = errno;
    return failure(err == ENOENT || err == ENOTDIR ? Status::kNotFound : Status::kUnavailable, path,
                   std::string("cannot create: ") + std::strerror(err));
  }
  const std::size_t put = bytes.empty() ? 0 : std::fwrite(bytes.data(), 1, bytes.size(), f);
  const int write_err = put == bytes.size() ? 0 : errno;
  const bool closed = std::fclose(f) == 0;
  if (write_err != 0 || !closed) {
    return failure(Status::kUnavailable, path,
                   "byte " + std::to_string(put) +
                       ": write failed: " + std::strerror(write_err != 0 ? write_err : errno));
  }
  return WriteResult{};
}

// Shortest text that reads back as the same float.
void append_float(std::string* out, float v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out->append(buf, res.ptr);
}

void append_points_text(std::string* out, const CloudView& p, char sep) {
  for (std::size_t i = 0; i < p.size(); ++i) {
    append_float(out, p.x(i));
    out->push_back(sep);
    append_float(out, p.y(i));
    out->push_back(sep);
    append_float(out, p.z(i));
    out->push_back('\n');
  }
}

void append_raw(std::string* out, float v, bool big_endian) {
  char b[4];
  std::memcpy(b, &v, 4);
  bool host_big = false;
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__)
  host_big = __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
#endif
  if (big_endian != host_big) {
    std::swap(b[0], b[3]);
    std::swap(b[1], b[2]);
  }
  out->append(b, 4);
}

void append_u32_le(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xffu));
}

template <typename F>
WriteResult guarded(const std::string& path, F&& body) {
  try {
    return body();
  } catch (const std::bad_alloc&) {
    return failure(Status::kResourceExhausted, path, "out of memory");
  } catch (const std::exception& e) {
    return failure(Status::kUnavailable, path, e.what());
  }
}

}  // namespace

WriteResult write_pcd(const std::string& path, const CloudView& points, PcdEncoding enc) {
  return guarded(path, [&]() -> WriteResult {
    const std::size_t n = points.size();
    if (enc == PcdEncoding::kBinaryCompressed &&
        n > std::numeric_limits<std::uint32_t>::max() / 12u) {
      return failure(Status::kOutOfRange, path, "too many points for binary_compressed");
    }
    const char* data = enc == PcdEncoding::kAscii    ? "ascii"
                       : enc == PcdEncoding::kBinary ? "binary"
                                                     : "binary_compressed";
    std::string out;
    out.reserve(256 + n * (enc == PcdEncoding::kAscii ? 40 : 13));
    out +=
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z\n"
        "SIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH ";
    out += std::to_string(n);
    out += "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS ";
    out += std::to_string(n);
    out += "\nDATA ";
    out += data;
    out += '\n';
    if (enc == PcdEncoding::kAscii) {
      append_points_text(&out, points, ' ');
    } else if (enc == PcdEncoding::kBinary) {
      for (std::size_t i = 0; i < n; ++i) {
        append_raw(&out, points.x(i), false);
        append_raw(&out, points.y(i), false);
        append_raw(&out, points.z(i), false);
      }
    } else {
      // Fields one after another: every x, then every y, then every z (PCL's layout).
      std::vector<std::uint8_t> soa(n * 12);
      for (std::size_t i = 0; i < n; ++i) {
        const float v[3] = {points.x(i), points.y(i), points.z(i)};
        for (std::size_t a = 0; a < 3; ++a) std::memcpy(soa.data() + (a * n + i) * 4, &v[a], 4);
      }
      const std::vector<std::uint8_t> packed = lzf::compress(soa.data(), soa.size());
      append_u32_le(&out, static_cast<std::uint32_t>(packed.size()));
      append_u32_le(&out, static_cast<std::uint32_t>(soa.size()));
      out.append(reinterpret_cast<const char*>(packed.data()), packed.size());
    }
    return write_file(path, out);
  });
}

WriteResult write_ply(const std::string& path, const CloudView& points, PlyEncoding enc) {
  return guarded(path, [&]() -> WriteResult {
    const std::size_t n = points.size();
    const char* format = enc == PlyEncoding::kAscii                ? "ascii"
                         : enc == PlyEncoding::kBinaryLittleEndian ? "binary_little_endian"
                                                                   : "binary_big_endian";
    std::string out;
    out.reserve(256 + n * (enc == PlyEncoding::kAscii ? 40 : 12));
    out += "ply\nformat ";
    out += format;
    out += " 1.0\ncomment written by levelscan\nelement vertex ";
    out += std::to_string(n);
    out += "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    if (enc == PlyEncoding::kAscii) {
      append_points_text(&out, points, ' ');
    } else {
      const bool big = enc == PlyEncoding::kBinaryBigEndian;
      for (std::size_t i = 0; i < n; ++i) {
        append_raw(&out, points.x(i), big);
        append_raw(&out, points.y(i), big);
        append_raw(&out, points.z(i), big);
      }
    }
    return write_file(path, out);
  });
}

WriteResult write_xyz(const std::string& path, const CloudView& points) {
  return guarded(path, [&]() -> WriteResult {
    std::string out;
    out.reserve(points.size() * 40);
    append_points_text(&out, points, ' ');
    return write_file(path, out);
  });
}

WriteResult write_points(const std::string& path, const CloudView& points) {
  const std::string ext = detail::lower_extension(path);
  if (ext == "pcd") return write_pcd(path, points);
  if (ext == "ply") return write_ply(path, points);
  if (ext == "xyz" || ext == "txt") return write_xyz(path, points);
  if (ext == "csv") {
    return guarded(path, [&]() -> WriteResult {
      std::string out = "x,y,z\n";
      out.reserve(points.size() * 40 + 8);
      append_points_text(&out, points, ',');
      return write_file(path, out);
    });
  }
  return failure(Status::kInvalidArgument, path,
                 "unknown extension '" + ext + "' (use .pcd, .ply, .xyz, .csv or .txt)");
}

}  // namespace levelscan::sim
