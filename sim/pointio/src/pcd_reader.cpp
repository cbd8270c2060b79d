// PCD v0.5-v0.7 (PCL's format): a text header of KEY values lines ending with DATA, then ascii
// lines, binary records (array of structs) or an LZF block holding the fields one after another.
#include <cmath>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "levelscan/sim/lzf.hpp"
#include "reader_core.hpp"

namespace levelscan::sim::detail {
namespace {

enum class PcdData : std::uint8_t { kAscii, kBinary, kBinaryCompressed };

struct PcdField {
  std::string_view name;
  std::uint32_t size = 4;
  char type = 'F';
  std::uint64_t count = 1;
};

struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0, height = 1, points = 0;
  bool has_width = false, has_points = false, has_size = false, has_type = false;
  PcdData data = PcdData::kBinary;
  std::size_t data_offset = 0;  // first byte after the DATA line
  std::size_t data_line = 0;    // line number of the DATA line
  std::size_t fields_line = 0, points_line = 0;
  // Derived.
  std::uint64_t point_step = 0;    // bytes per binary record
  std::uint64_t point_tokens = 0;  // values per ascii line
  int xyz[3] = {-1, -1, -1};       // field index of x, y, z
};

constexpr std::uint64_t kMaxFieldCount = 1u << 20;
constexpr std::uint64_t kMaxPointStep = 1u << 24;

bool is_pcd_keyword(std::string_view k) {
  return k == "VERSION" || k == "FIELDS" || k == "COLUMNS" || k == "SIZE" || k == "TYPE" ||
         k == "COUNT" || k == "WIDTH" || k == "HEIGHT" || k == "VIEWPOINT" || k == "POINTS" ||
         k == "DATA";
}

bool lower_equals(std::string_view s, std::string_view lower) {
  if (s.size() != lower.size()) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    char c = s[i];
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    if (c != lower[i]) return false;
  }
  return true;
}

// VIEWPOINT's tokens (key first) as a pose, the origin scaled to metres and the quaternion to
// unit length; false for anything else.
bool parse_viewpoint(const std::vector<std::string_view>& tok, double metres_per_unit, Viewpoint* out) {
  if (tok.size() != 8) return false;
  double v[7];
  for (std::size_t i = 0; i < 7; ++i) {
    if (parse_double(tok[i + 1], &v[i]) != NumberError::kNone || !std::isfinite(v[i])) return false;
  }
  const double norm = std::sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (!(norm > 1e-9)) return false;
  for (int k = 0; k < 3; ++k) out->origin_m[k] = v[k] * metres_per_unit;
  // An exactly unit quaternion stays as written, so "1 0 0 0" stays the identity.
  for (int k = 0; k < 4; ++k) out->q_wxyz[k] = norm == 1.0 ? v[3 + k] : v[3 + k] / norm;
  return true;
}

// Parses the header into h; false (with r failed) on any problem.
bool parse_header(const Input& in, PcdHeader* h, ReadResult* r) {
  LineReader lines(in.data, in.size, 0, 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  bool first = true;
  while (lines.next(&line)) {
    const std::string where = at_line(lines.line_number());
    const std::size_t bin = find_binary_byte(line);
    if (bin != std::string_view::npos) {
      fail(r, in, Status::kInvalidArgument, at_byte(lines.line_start() + bin),
           "binary byte in the PCD header");
      return false;
    }
    const std::string_view t = trim(line);
    if (t.empty() || t[0] == '#') continue;
    split_blanks(t, &tok);
    const std::string_view key = tok[0];
    if (!is_pcd_keyword(key)) {
      fail(r, in, Status::kInvalidArgument, where,
           first ? "not a PCD header (expected VERSION, FIELDS, ... DATA)"
                 : "unknown PCD header keyword '" + std::string(excerpt(key)) + "'");
      return false;
    }
    first = false;
    const std::size_t nvals = tok.size() - 1;
    auto need_per_field = [&](const char* what) {
      if (h->fields.empty()) {
        fail(r, in, Status::kInvalidArgument, where, std::string(what) + " before FIELDS");
        return false;
      }
      if (nvals != h->fields.size()) {
        fail(r, in, Status::kInvalidArgument, where,
             std::string(what) + " has " + std::to_string(nvals) + " values for " +
                 std::to_string(h->fields.size()) + " fields");
        return false;
      }
      return true;
    };
    auto one_u64 = [&](std::uint64_t* out) {
      if (nvals != 1 || !parse_u64(tok[1], out)) {
        fail(r, in, Status::kInvalidArgument, where,
             std::string(key) + " needs one non-negative integer");
        return false;
      }
      return true;
    };
    if (key == "VERSION") {
      const std::string_view v = nvals == 1 ? tok[1] : std::string_view();
      if (v != "0.7" && v != ".7" && v != "0.6" && v != ".6" && v != "0.5" && v != ".5") {
        fail(r, in, Status::kInvalidArgument, where,
             "unsupported PCD VERSION '" + std::string(excerpt(v)) + "' (0.5, 0.6, 0.7)");
        return false;
      }
    } else if (key == "FIELDS" || key == "COLUMNS") {
      if (!h->fields.empty() || nvals == 0) {
        fail(r, in, Status::kInvalidArgument, where,
             h->fields.empty() ? "FIELDS without names" : "FIELDS given twice");
        return false;
      }
      h->fields_line = lines.line_number();
      for (std::size_t i = 1; i < tok.size(); ++i) h->fields.push_back(PcdField{tok[i]});
    } else if (key == "SIZE") {
      if (!need_per_field("SIZE")) return false;
      for (std::size_t i = 0; i < nvals; ++i) {
        std::uint64_t s = 0;
        if (!parse_u64(tok[i + 1], &s) || (s != 1 && s != 2 && s != 4 && s != 8)) {
          fail(r, in, Status::kInvalidArgument, where,
               "SIZE '" + std::string(excerpt(tok[i + 1])) + "' is not 1, 2, 4 or 8");
          return false;
        }
        h->fields[i].size = static_cast<std::uint32_t>(s);
      }
      h->has_size = true;
    } else if (key == "TYPE") {
      if (!need_per_field("TYPE")) return false;
      for (std::size_t i = 0; i < nvals; ++i) {
        const std::string_view ty = tok[i + 1];
        if (ty != "F" && ty != "I" && ty != "U") {
          fail(r, in, Status::kInvalidArgument, where,
               "TYPE '" + std::string(excerpt(ty)) + "' is not F, I or U");
          return false;
        }
        h->fields[i].type = ty[0];
      }
      h->has_type = true;
    } else if (key == "COUNT") {
      if (!need_per_field("COUNT")) return false;
      for (std::size_t i = 0; i < nvals; ++i) {
        std::uint64_t c = 0;
        if (!parse_u64(tok[i + 1], &c) || c == 0 || c > kMaxFieldCount) {
          fail(r, in, Status::kInvalidArgument, where,
               "COUNT '" + std::string(excerpt(tok[i + 1])) + "' is not in 1.." +
                   std::to_string(kMaxFieldCount));
          return false;
        }
        h->fields[i].count = c;
      }
    } else if (key == "WIDTH") {
      if (!one_u64(&h->width)) return false;
      h->has_width = true;
    } else if (key == "HEIGHT") {
      if (!one_u64(&h->height)) return false;
    } else if (key == "POINTS") {
      if (!one_u64(&h->points)) return false;
      h->has_points = true;
      h->points_line = lines.line_number();
    } else if (key == "VIEWPOINT") {
      // The sensor pose; PCL does not apply it to the points on load, nor do we (see
      // to_sensor_frame). A pose that is no pose is a lying header, not a default.
      if (!parse_viewpoint(tok, in.metres_per_unit, &r->viewpoint)) {
        fail(r, in, Status::kInvalidArgument, where,
             "VIEWPOINT needs 7 finite numbers, tx ty tz qw qx qy qz, with a nonzero quaternion");
        return false;
      }
    } else {  // DATA
      const std::string_view d = nvals == 1 ? tok[1] : std::string_view();
      if (lower_equals(d, "ascii")) {
        h->data = PcdData::kAscii;
      } else if (lower_equals(d, "binary")) {
        h->data = PcdData::kBinary;
      } else if (lower_equals(d, "binary_compressed")) {
        h->data = PcdData::kBinaryCompressed;
      } else {
        fail(r, in, Status::kInvalidArgument, where,
             "DATA '" + std::string(excerpt(d)) + "' is not ascii, binary or binary_compressed");
        return false;
      }
      h->data_offset = lines.offset();
      h->data_line = lines.line_number();
      return true;
    }
  }
  fail(r, in, first ? Status::kInvalidArgument : Status::kDataLoss,
       at_line(lines.line_number() + 1),
       first ? "no PCD header" : "PCD header ends without a DATA line");
  return false;
}

// Checks the fields and counts, derives the layout; false (with r failed) when unusable.
bool check_header(const Input& in, PcdHeader* h, ReadResult* r) {
  const std::string fields_at = at_line(h->fields_line != 0 ? h->fields_line : h->data_line);
  if (h->fields.empty()) {
    fail(r, in, Status::kInvalidArgument, at_line(h->data_line), "PCD header has no FIELDS");
    return false;
  }
  for (std::size_t i = 0; i < h->fields.size(); ++i) {
    PcdField& f = h->fields[i];
    if (f.type == 'F' && f.size != 4 && f.size != 8) {
      fail(r, in, Status::kInvalidArgument, fields_at,
           "field '" + std::string(excerpt(f.name)) + "' is F" + std::to_string(f.size) +
               "; floats are F4 or F8");
      return false;
    }
    const char* axis_names[3] = {"x", "y", "z"};
    for (int a = 0; a < 3; ++a) {
      if (f.name != axis_names[a]) continue;
      if (h->xyz[a] >= 0) {
        fail(r, in, Status::kInvalidArgument, fields_at,
             std::string("field '") + axis_names[a] + "' given twice");
        return false;
      }
      if (f.type != 'F' || f.count != 1) {
        fail(r, in, Status::kInvalidArgument, fields_at,
             std::string("field '") + axis_names[a] + "' is " + f.type + std::to_string(f.size) +
                 " COUNT " + std::to_string(f.count) + "; x, y, z must be F4 or F8, COUNT 1");
        return false;
      }
      h->xyz[a] = static_cast<int>(i);
    }
    h->point_step += f.count * f.size;  // each term <= 2^23, sums stay far below 2^64
    h->point_tokens += f.count;
    if (h->point_step > kMaxPointStep) {
      fail(r, in, Status::kInvalidArgument, fields_at, "a point record over 16 MiB");
      return false;
    }
  }
  if (h->xyz[0] < 0 || h->xyz[1] < 0 || h->xyz[2] < 0) {
    fail(r, in, Status::kInvalidArgument, fields_at, "PCD FIELDS lack one of x, y, z");
    return false;
  }
  if (!h->has_width) {
    if (!h->has_points) {
      fail(r, in, Status::kInvalidArgument, at_line(h->data_line), "PCD header has no WIDTH");
      return false;
    }
    h->width = h->points;
    h->height = 1;
  }
  const std::uint64_t kLimit = std::uint64_t{1} << 62;
  if (h->height != 0 && h->width > kLimit / h->height) {
    fail(r, in, Status::kInvalidArgument, at_line(h->data_line), "WIDTH * HEIGHT overflows");
    return false;
  }
  const std::uint64_t wh = h->width * h->height;
  if (!h->has_points) {
    h->points = wh;
  } else if (h->points != wh) {
    fail(r, in, Status::kInvalidArgument, at_line(h->points_line),
         "POINTS " + std::to_string(h->points) + " is not WIDTH * HEIGHT = " + std::to_string(wh));
    return false;
  }
  return true;
}

// Offsets of x, y, z inside a record (array of structs).
void record_offsets(const PcdHeader& h, std::uint64_t off[3]) {
  std::uint64_t pos = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (h.xyz[a] == static_cast<int>(i)) off[a] = pos;
    }
    pos += h.fields[i].count * h.fields[i].size;
  }
}

std::string trailing_message(const PcdHeader& h, std::size_t extra) {
  return std::to_string(extra) + " bytes of data after the " + std::to_string(h.points) +
         " points the header promises";
}

void read_binary(const Input& in, const PcdHeader& h, ReadResult* r) {
  const std::size_t avail = in.size - h.data_offset;
  if (h.points > avail / h.point_step) {
    fail(r, in, Status::kDataLoss, at_byte(in.size),
         "header promises " + std::to_string(h.points) + " points of " +
             std::to_string(h.point_step) + " bytes but only " + std::to_string(avail) +
             " bytes of data follow");
    return;
  }
  const std::size_t n = static_cast<std::size_t>(h.points);
  const std::size_t step = static_cast<std::size_t>(h.point_step);
  const std::size_t end = h.data_offset + n * step;
  if (!only_padding_after(in, end)) {
    fail(r, in, Status::kDataLoss, at_byte(end), trailing_message(h, in.size - end));
    return;
  }
  std::uint64_t off[3] = {0, 0, 0};
  record_offsets(h, off);
  const std::uint32_t sx = h.fields[static_cast<std::size_t>(h.xyz[0])].size;
  const std::uint32_t sy = h.fields[static_cast<std::size_t>(h.xyz[1])].size;
  const std::uint32_t sz = h.fields[static_cast<std::size_t>(h.xyz[2])].size;
  PointSink sink(r, in.metres_per_unit);
  sink.reserve(n);
  const std::uint8_t* rec = in.data + h.data_offset;
  for (std::size_t i = 0; i < n; ++i, rec += step) {
    if (!sink.add(load_real(rec + off[0], sx, false), load_real(rec + off[1], sy, false),
                  load_real(rec + off[2], sz, false))) {
      fail(r, in, Status::kInvalidArgument, at_byte(h.data_offset + i * step),
           "point " + std::to_string(i) + " is out of float range in metres");
      return;
    }
  }
}

void read_compressed(const Input& in, const PcdHeader& h, ReadResult* r) {
  const std::size_t avail = in.size - h.data_offset;
  if (avail < 8) {
    fail(r, in, Status::kDataLoss, at_byte(in.size),
         "binary_compressed data needs 8 bytes of sizes, " + std::to_string(avail) + " follow");
    return;
  }
  const std::uint8_t* p = in.data + h.data_offset;
  const std::uint32_t packed = load<std::uint32_t>(p, false);
  const std::uint32_t unpacked = load<std::uint32_t>(p + 4, false);
  const std::string sizes_at = at_byte(h.data_offset);
  if (h.point_step != 0 && h.points > std::uint64_t{unpacked} / h.point_step) {
    fail(r, in, Status::kDataLoss, sizes_at,
         "header promises " + std::to_string(h.points) + " points of " +
             std::to_string(h.point_step) + " bytes but the compressed block holds " +
             std::to_string(unpacked) + " bytes");
    return;
  }
  if (std::uint64_t{unpacked} != h.points * h.point_step) {
    fail(r, in, Status::kDataLoss, sizes_at,
         "compressed block holds " + std::to_string(unpacked) + " bytes, not the " +
             std::to_string(h.points * h.point_step) + " of " + std::to_string(h.points) +
             " points");
    return;
  }
  if (packed > avail - 8) {
    fail(r, in, Status::kDataLoss, at_byte(in.size),
         "compressed block of " + std::to_string(packed) + " bytes, only " +
             std::to_string(avail - 8) + " follow");
    return;
  }
  if (std::uint64_t{unpacked} > std::uint64_t{packed} * lzf::kMaxExpansion) {
    fail(r, in, Status::kDataLoss, sizes_at,
         std::to_string(packed) + " LZF bytes cannot hold " + std::to_string(unpacked) + " bytes");
    return;
  }
  const std::size_t end = h.data_offset + 8 + packed;
  if (!only_padding_after(in, end)) {
    fail(r, in, Status::kDataLoss, at_byte(end),
         std::to_string(in.size - end) + " bytes after the compressed block");
    return;
  }
  const std::size_t n = static_cast<std::size_t>(h.points);
  std::unique_ptr<std::uint8_t[]> soa(new std::uint8_t[unpacked > 0 ? unpacked : 1]);
  const lzf::DecodeResult d = lzf::decompress(p + 8, packed, soa.get(), unpacked);
  if (d.error != lzf::Error::kNone) {
    fail(r, in, Status::kDataLoss, at_byte(h.data_offset + 8 + d.in_offset),
         std::string("bad LZF stream: ") + lzf::to_string(d.error));
    return;
  }
  // Fields one after another: all points' field 0, then all points' field 1, ...
  std::size_t base[3] = {0, 0, 0};
  std::uint32_t size[3] = {4, 4, 4};
  std::size_t pos = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (h.xyz[a] == static_cast<int>(i)) {
        base[a] = pos;
        size[a] = h.fields[i].size;
      }
    }
    pos += static_cast<std::size_t>(h.fields[i].count * h.fields[i].size) * n;
  }
  PointSink sink(r, in.metres_per_unit);
  sink.reserve(n);
  const std::uint8_t* q = soa.get();
  for (std::size_t i = 0; i < n; ++i) {
    if (!sink.add(load_real(q + base[0] + i * size[0], size[0], false),
                  load_real(q + base[1] + i * size[1], size[1], false),
                  load_real(q + base[2] + i * size[2], size[2], false))) {
      fail(r, in, Status::kInvalidArgument, sizes_at,
           "point " + std::to_string(i) + " is out of float range in metres");
      return;
    }
  }
}

void read_ascii(const Input& in, const PcdHeader& h, ReadResult* r) {
  std::size_t tok_index[3] = {0, 0, 0};
  std::size_t pos = 0;
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (h.xyz[a] == static_cast<int>(i)) tok_index[a] = pos;
    }
    pos += static_cast<std::size_t>(h.fields[i].count);
  }
  // A point line holds at least one byte per value plus a separator each.
  const std::uint64_t room = (in.size - h.data_offset) / (2 * h.point_tokens) + 1;
  PointSink sink(r, in.metres_per_unit);
  sink.reserve(h.points < room ? h.points : room);
  LineReader lines(in.data, in.size, h.data_offset, h.data_line + 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  while (lines.next(&line)) {
    const auto where = [&lines] { return at_line(lines.line_number()); };
    const std::string_view t = trim(line);
    if (t.empty()) continue;
    if (sink.records() == h.points) {
      fail(r, in, Status::kDataLoss, where(),
           "more point lines than the header's " + std::to_string(h.points) + " points");
      return;
    }
    split_blanks(t, &tok);
    if (tok.size() != h.point_tokens) {
      fail(r, in, tok.size() < h.point_tokens ? Status::kDataLoss : Status::kInvalidArgument,
           where(),
           std::to_string(tok.size()) + " values, the fields need " +
               std::to_string(h.point_tokens));
      return;
    }
    for (std::size_t i = 0; i < tok.size(); ++i) {
      if (i == tok_index[0] || i == tok_index[1] || i == tok_index[2]) continue;
      if (!is_number(tok[i])) {
        fail(r, in, Status::kInvalidArgument, where(),
             "bad number '" + std::string(excerpt(tok[i])) + "'");
        return;
      }
    }
    int bad = 0;
    const NumberError e =
        sink.add_text(tok[tok_index[0]], tok[tok_index[1]], tok[tok_index[2]], &bad);
    if (e != NumberError::kNone) {
      const std::string what =
          bad < 0 ? std::string("point out of float range in metres")
                  : (e == NumberError::kOutOfRange ? "number out of range '" : "bad number '") +
                        std::string(excerpt(tok[tok_index[bad]])) + "'";
      fail(r, in, Status::kInvalidArgument, where(), what);
      return;
    }
  }
  if (sink.records() != h.points) {
    fail(r, in, Status::kDataLoss, at_line(lines.line_number() + 1),
         "header promises " + std::to_string(h.points) + " points, the data ends after " +
             std::to_string(sink.records()));
  }
}

}  // namespace

void read_pcd(const Input& in, ReadResult* r) {
  PcdHeader h;
  if (!parse_header(in, &h, r) || !check_header(in, &h, r)) return;
  switch (h.data) {
    case PcdData::kAscii:
      read_ascii(in, h, r);
      return;
    case PcdData::kBinary:
      read_binary(in, h, r);
      return;
    case PcdData::kBinaryCompressed:
      read_compressed(in, h, r);
      return;
  }
}

}  // namespace levelscan::sim::detail
