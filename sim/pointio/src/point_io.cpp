// Entry points: units, format sniffing, reading a file whole, and the no-throw boundary.
#include "levelscan/sim/point_io.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <exception>
#include <memory>
#include <new>
#include <string>

#include "file_names.hpp"
#include "reader_core.hpp"

namespace levelscan::sim {

bool parse_units(std::string_view text, Units* out) {
  if (text == "m") {
    *out = Units::kMetres;
  } else if (text == "cm") {
    *out = Units::kCentimetres;
  } else if (text == "mm") {
    *out = Units::kMillimetres;
  } else {
    return false;
  }
  return true;
}

const char* to_string(Units units) {
  switch (units) {
    case Units::kMetres:
      return "m";
    case Units::kCentimetres:
      return "cm";
    case Units::kMillimetres:
      return "mm";
  }
  return "?";
}

double metres_per_unit(Units units) {
  switch (units) {
    case Units::kMetres:
      return 1.0;
    case Units::kCentimetres:
      return 0.01;
    case Units::kMillimetres:
      return 0.001;
  }
  return 1.0;
}

bool to_sensor_frame(const Viewpoint& viewpoint, PointCloud& cloud) {
  const double w = viewpoint.q_wxyz[0], x = viewpoint.q_wxyz[1], y = viewpoint.q_wxyz[2],
               z = viewpoint.q_wxyz[3];
  // R(q) of the unit quaternion; its columns are the sensor's axes in the file's frame, so the
  // sensor's coordinates of d = p - origin are the columns dotted with d (R^T d).
  const double r[3][3] = {{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
                          {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
                          {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}};
  const double* const o = viewpoint.origin_m;
  // Checked first, so that a failure leaves the cloud as it was.
  auto moved = [&](std::size_t i, int axis) {
    const float* p = cloud.xyz.data() + 3 * i;
    double s = 0;
    for (int k = 0; k < 3; ++k) s += r[k][axis] * (static_cast<double>(p[k]) - o[k]);
    return s;
  };
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(static_cast<float>(moved(i, a)))) return false;
    }
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double m[3] = {moved(i, 0), moved(i, 1), moved(i, 2)};
    for (int a = 0; a < 3; ++a) cloud.xyz[3 * i + static_cast<std::size_t>(a)] = static_cast<float>(m[a]);
  }
  return true;
}

const char* to_string(PointFormat format) {
  switch (format) {
    case PointFormat::kAuto:
      return "auto";
    case PointFormat::kPcd:
      return "pcd";
    case PointFormat::kPly:
      return "ply";
    case PointFormat::kXyz:
      return "xyz";
    case PointFormat::kCsv:
      return "csv";
  }
  return "?";
}

namespace {

bool starts_with(std::string_view s, std::string_view prefix) {
  return s.substr(0, prefix.size()) == prefix;
}

// Content first ("ply" magic; "# .PCD" or a PCD keyword as the first non-comment line), then the
// name's extension; anything else is read as text.
PointFormat sniff(const std::uint8_t* data, std::size_t size, const std::string& name) {
  detail::LineReader lines(data, size < 4096 ? size : 4096, 0, 1);
  std::string_view line;
  bool first = true;
  while (lines.next(&line)) {
    const std::string_view t = detail::trim(line);
    if (first && t == "ply") return PointFormat::kPly;
    first = false;
    if (starts_with(t, "# .PCD")) return PointFormat::kPcd;
    if (t.empty() || t[0] == '#') continue;
    const std::string_view key = t.substr(0, t.find_first_of(" \t"));
    if (key == "VERSION" || key == "FIELDS" || key == "COLUMNS") return PointFormat::kPcd;
    break;
  }
  const std::string ext = detail::lower_extension(name);
  if (ext == "pcd") return PointFormat::kPcd;
  if (ext == "ply") return PointFormat::kPly;
  return ext == "csv" ? PointFormat::kCsv : PointFormat::kXyz;
}

ReadResult parse(const std::uint8_t* data, std::size_t size, PointFormat format, Units units,
                 const std::string& name) {
  ReadResult r;
  detail::Input in;
  in.data = data;
  in.size = size;
  in.name = &name;
  in.metres_per_unit = metres_per_unit(units);
  if (size == 0) {
    detail::fail(&r, in, Status::kInvalidArgument, "", "empty file");
    return r;
  }
  if (format == PointFormat::kAuto) format = sniff(data, size, name);
  switch (format) {
    case PointFormat::kPcd:
      detail::read_pcd(in, &r);
      break;
    case PointFormat::kPly:
      detail::read_ply(in, &r);
      break;
    case PointFormat::kAuto:
    case PointFormat::kXyz:
    case PointFormat::kCsv:
      detail::read_text(in, &r);
      break;
  }
  return r;
}

ReadResult failure(Status status, const std::string& name, const std::string& what) {
  ReadResult r;
  r.status = status;
  r.error = name + ": " + what;
  return r;
}

}  // namespace

ReadResult read_points_from_memory(const std::uint8_t* data, std::size_t size, PointFormat format,
                                   Units units, const std::string& name) {
  try {
    if (data == nullptr && size != 0) {
      return failure(Status::kInvalidArgument, name, "null data");
    }
    return parse(data, size, format, units, name);
  } catch (const std::bad_alloc&) {
    return failure(Status::kResourceExhausted, name, "out of memory");
  } catch (const std::exception& e) {
    return failure(Status::kInvalidArgument, name, e.what());
  }
}

ReadResult read_points(const std::string& path, Units units, PointFormat format) {
  try {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
      return failure(Status::kNotFound, path, std::string("cannot open: ") + std::strerror(errno));
    }
    struct FdCloser {
      int fd;
      ~FdCloser() { ::close(fd); }
    } closer{fd};
    struct stat st {};
    if (::fstat(fd, &st) != 0) {
      return failure(Status::kNotFound, path, std::string("cannot stat: ") + std::strerror(errno));
    }
    if (S_ISDIR(st.st_mode)) return failure(Status::kInvalidArgument, path, "is a directory");
    // Regular files are read in one go; pipes and devices grow the buffer as they go.
    std::size_t cap = S_ISREG(st.st_mode) ? static_cast<std::size_t>(st.st_size) : 1u << 16;
    std::unique_ptr<std::uint8_t[]> buf(new std::uint8_t[cap + 1]);
    std::size_t size = 0;
    for (;;) {
      if (size == cap + 1) {
        const std::size_t bigger = 2 * (cap + 1);
        std::unique_ptr<std::uint8_t[]> grown(new std::uint8_t[bigger]);
        std::memcpy(grown.get(), buf.get(), size);
        buf = std::move(grown);
        cap = bigger - 1;
      }
      const ssize_t got = ::read(fd, buf.get() + size, cap + 1 - size);
      if (got < 0) {
        if (errno == EINTR) continue;
        return failure(Status::kDataLoss, path,
                       "byte " + std::to_string(size) + ": read error: " + std::strerror(errno));
      }
      if (got == 0) break;
      size += static_cast<std::size_t>(got);
    }
    return parse(buf.get(), size, format, units, path);
  } catch (const std::bad_alloc&) {
    return failure(Status::kResourceExhausted, path, "out of memory");
  } catch (const std::exception& e) {
    return failure(Status::kInvalidArgument, path, e.what());
  }
}

}  // namespace levelscan::sim
