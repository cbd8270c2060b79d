// PLY 1.0 (Stanford): "ply", "format ...", element/property lines, "end_header", then the
// elements in header order, ascii (one element per line) or binary in either byte order.
#include <string>
#include <vector>

#include "reader_core.hpp"

namespace levelscan::sim::detail {
namespace {

enum class PlyData : std::uint8_t { kAscii, kLittle, kBig };

enum class PlyType : std::uint8_t {
  kInt8,
  kUint8,
  kInt16,
  kUint16,
  kInt32,
  kUint32,
  kFloat32,
  kFloat64
};

struct PlyProperty {
  std::string_view name;
  PlyType type = PlyType::kFloat32;  // scalar type, or list item type
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // list count type
};

struct PlyElement {
  std::string_view name;
  std::uint64_t count = 0;
  std::size_t line = 0;
  std::vector<PlyProperty> props;
};

struct PlyHeader {
  PlyData data = PlyData::kAscii;
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;
  std::size_t end_line = 0;
  int vertex = -1;            // index of element vertex
  int xyz[3] = {-1, -1, -1};  // property index of x, y, z in it
};

bool parse_type(std::string_view s, PlyType* t) {
  struct Name {
    const char* name;
    PlyType type;
  };
  static const Name kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const Name& n : kNames) {
    if (s == n.name) {
      *t = n.type;
      return true;
    }
  }
  return false;
}

std::uint32_t type_size(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 1;
}

bool is_real(PlyType t) { return t == PlyType::kFloat32 || t == PlyType::kFloat64; }

bool parse_header(const Input& in, PlyHeader* h, ReadResult* r) {
  LineReader lines(in.data, in.size, 0, 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  if (!lines.next(&line) || trim(line) != "ply") {
    fail(r, in, Status::kInvalidArgument, at_line(1), "not a PLY file (no 'ply' first line)");
    return false;
  }
  bool have_format = false;
  while (lines.next(&line)) {
    const std::string where = at_line(lines.line_number());
    const std::size_t bin = find_binary_byte(line);
    if (bin != std::string_view::npos) {
      fail(r, in, Status::kInvalidArgument, at_byte(lines.line_start() + bin),
           "binary byte in the PLY header");
      return false;
    }
    split_blanks(line, &tok);
    if (tok.empty()) continue;
    const std::string_view key = tok[0];
    if (key == "comment" || key == "obj_info") continue;
    if (key == "format") {
      if (have_format || tok.size() != 3 || tok[2] != "1.0") {
        fail(r, in, Status::kInvalidArgument, where,
             have_format ? "format given twice" : "format line is not '<encoding> 1.0'");
        return false;
      }
      if (tok[1] == "ascii") {
        h->data = PlyData::kAscii;
      } else if (tok[1] == "binary_little_endian") {
        h->data = PlyData::kLittle;
      } else if (tok[1] == "binary_big_endian") {
        h->data = PlyData::kBig;
      } else {
        fail(r, in, Status::kInvalidArgument, where,
             "unknown PLY format '" + std::string(excerpt(tok[1])) + "'");
        return false;
      }
      have_format = true;
    } else if (key == "element") {
      PlyElement e;
      if (tok.size() != 3 || !parse_u64(tok[2], &e.count)) {
        fail(r, in, Status::kInvalidArgument, where,
             "element line is not 'element <name> <count>'");
        return false;
      }
      e.name = tok[1];
      e.line = lines.line_number();
      if (e.name == "vertex") {
        if (h->vertex >= 0) {
          fail(r, in, Status::kInvalidArgument, where, "element vertex given twice");
          return false;
        }
        h->vertex = static_cast<int>(h->elements.size());
      }
      h->elements.push_back(e);
    } else if (key == "property") {
      if (h->elements.empty()) {
        fail(r, in, Status::kInvalidArgument, where, "property before any element");
        return false;
      }
      PlyProperty p;
      bool good = false;
      if (tok.size() == 3) {
        good = parse_type(tok[1], &p.type);
        p.name = tok[2];
      } else if (tok.size() == 5 && tok[1] == "list") {
        good = parse_type(tok[2], &p.count_type) && parse_type(tok[3], &p.type) &&
               !is_real(p.count_type);
        p.is_list = true;
        p.name = tok[4];
      }
      if (!good) {
        fail(r, in, Status::kInvalidArgument, where,
             "property line is not 'property <type> <name>' or "
             "'property list <integer type> <type> <name>'");
        return false;
      }
      h->elements.back().props.push_back(p);
    } else if (key == "end_header") {
      if (!have_format) {
        fail(r, in, Status::kInvalidArgument, where, "PLY header has no format line");
        return false;
      }
      h->data_offset = lines.offset();
      h->end_line = lines.line_number();
      return true;
    } else {
      fail(r, in, Status::kInvalidArgument, where,
           "unknown PLY header keyword '" + std::string(excerpt(key)) + "'");
      return false;
    }
  }
  fail(r, in, Status::kDataLoss, at_line(lines.line_number() + 1),
       "PLY header ends without end_header");
  return false;
}

bool check_header(const Input& in, PlyHeader* h, ReadResult* r) {
  if (h->vertex < 0) {
    fail(r, in, Status::kInvalidArgument, at_line(h->end_line), "PLY file has no element vertex");
    return false;
  }
  const PlyElement& v = h->elements[static_cast<std::size_t>(h->vertex)];
  const char* axis_names[3] = {"x", "y", "z"};
  for (std::size_t i = 0; i < v.props.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      if (v.props[i].name != axis_names[a]) continue;
      if (h->xyz[a] >= 0 || v.props[i].is_list || !is_real(v.props[i].type)) {
        fail(r, in, Status::kInvalidArgument, at_line(v.line),
             std::string("vertex property ") + axis_names[a] +
                 (h->xyz[a] >= 0 ? " given twice" : " must be float or double"));
        return false;
      }
      h->xyz[a] = static_cast<int>(i);
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (h->xyz[a] < 0) {
      fail(r, in, Status::kInvalidArgument, at_line(v.line),
           std::string("element vertex has no property ") + axis_names[a]);
      return false;
    }
  }
  return true;
}

// Integer list count at p; false when negative.
bool load_count(const std::uint8_t* p, PlyType t, bool big, std::uint64_t* out) {
  std::int64_t v = 0;
  switch (t) {
    case PlyType::kInt8:
      v = std::int64_t{load<std::int8_t>(p, big)};
      break;
    case PlyType::kUint8:
      v = load<std::uint8_t>(p, big);
      break;
    case PlyType::kInt16:
      v = load<std::int16_t>(p, big);
      break;
    case PlyType::kUint16:
      v = load<std::uint16_t>(p, big);
      break;
    case PlyType::kInt32:
      v = load<std::int32_t>(p, big);
      break;
    case PlyType::kUint32:
      v = load<std::uint32_t>(p, big);
      break;
    default:
      return false;
  }
  if (v < 0) return false;
  *out = static_cast<std::uint64_t>(v);
  return true;
}

class BinaryElements {
 public:
  BinaryElements(const Input& in, const PlyHeader& h, ReadResult* r)
      : in_(in), h_(h), r_(r), big_(h.data == PlyData::kBig), pos_(h.data_offset) {}

  void run() {
    for (std::size_t e = 0; e < h_.elements.size(); ++e) {
      const PlyElement& el = h_.elements[e];
      bool has_list = false;
      std::uint64_t fixed = 0;
      for (const PlyProperty& p : el.props) {
        has_list = has_list || p.is_list;
        fixed += type_size(p.type);
      }
      const bool is_vertex = static_cast<int>(e) == h_.vertex;
      const bool ok = has_list ? walk(el, is_vertex) : fixed_records(el, fixed, is_vertex);
      if (!ok) return;
    }
    if (!only_padding_after(in_, pos_)) {
      fail(r_, in_, Status::kDataLoss, at_byte(pos_),
           std::to_string(in_.size - pos_) + " bytes after the last element the header declares");
    }
  }

 private:
  std::size_t remaining() const { return in_.size - pos_; }

  // `need` describes what the next read wanted, e.g. "4 bytes" or "200000 x 12 bytes".
  void truncated(const PlyElement& el, std::uint64_t index, const std::string& need) {
    fail(r_, in_, Status::kDataLoss, at_byte(in_.size),
         "file ends inside element " + std::string(excerpt(el.name)) + " " + std::to_string(index) +
             " of " + std::to_string(el.count) + " (" + need + " needed from byte " +
             std::to_string(pos_) + ", " + std::to_string(remaining()) + " left)");
  }

  static std::string bytes(std::uint64_t n) { return std::to_string(n) + " bytes"; }

  bool out_of_range(std::uint64_t index, std::size_t at) {
    fail(r_, in_, Status::kInvalidArgument, at_byte(at),
         "vertex " + std::to_string(index) + " is out of float range in metres");
    return false;
  }

  // Records of constant size: bounded against the file before anything is allocated.
  bool fixed_records(const PlyElement& el, std::uint64_t size, bool is_vertex) {
    if (size != 0 && el.count > remaining() / size) {
      truncated(el, remaining() / size, std::to_string(el.count) + " x " + bytes(size));
      return false;
    }
    const std::size_t total = static_cast<std::size_t>(el.count * size);
    if (is_vertex) {
      std::size_t off[3] = {0, 0, 0};
      std::uint32_t sz[3] = {4, 4, 4};
      offsets(el, off, sz);
      PointSink sink(r_, in_.metres_per_unit);
      sink.reserve(el.count);
      const std::uint8_t* rec = in_.data + pos_;
      for (std::uint64_t i = 0; i < el.count; ++i, rec += size) {
        if (!sink.add(load_real(rec + off[0], sz[0], big_), load_real(rec + off[1], sz[1], big_),
                      load_real(rec + off[2], sz[2], big_))) {
          return out_of_range(i, static_cast<std::size_t>(rec - in_.data));
        }
      }
    }
    pos_ += total;
    return true;
  }

  void offsets(const PlyElement& el, std::size_t off[3], std::uint32_t sz[3]) const {
    std::size_t pos = 0;
    for (std::size_t i = 0; i < el.props.size(); ++i) {
      for (int a = 0; a < 3; ++a) {
        if (h_.xyz[a] == static_cast<int>(i)) {
          off[a] = pos;
          sz[a] = type_size(el.props[i].type);
        }
      }
      pos += type_size(el.props[i].type);
    }
  }

  // Records with lists: walked one by one; every record uses at least one byte per list count,
  // so the walk is bounded by the file size.
  bool walk(const PlyElement& el, bool is_vertex) {
    std::uint64_t min_size = 0;
    for (const PlyProperty& p : el.props) min_size += type_size(p.is_list ? p.count_type : p.type);
    PointSink sink(r_, in_.metres_per_unit);
    if (is_vertex) {
      const std::uint64_t room = min_size > 0 ? remaining() / min_size : el.count;
      sink.reserve(el.count < room ? el.count : room);
    }
    for (std::uint64_t i = 0; i < el.count; ++i) {
      const std::size_t start = pos_;
      double v[3] = {0.0, 0.0, 0.0};
      for (std::size_t k = 0; k < el.props.size(); ++k) {
        const PlyProperty& p = el.props[k];
        if (!p.is_list) {
          const std::uint32_t s = type_size(p.type);
          if (s > remaining()) {
            truncated(el, i, bytes(s));
            return false;
          }
          for (int a = 0; a < 3; ++a) {
            if (is_vertex && h_.xyz[a] == static_cast<int>(k)) {
              v[a] = load_real(in_.data + pos_, s, big_);
            }
          }
          pos_ += s;
          continue;
        }
        const std::uint32_t cs = type_size(p.count_type);
        if (cs > remaining()) {
          truncated(el, i, bytes(cs));
          return false;
        }
        std::uint64_t n = 0;
        if (!load_count(in_.data + pos_, p.count_type, big_, &n)) {
          fail(r_, in_, Status::kInvalidArgument, at_byte(pos_),
               "negative list count in element " + std::string(excerpt(el.name)) + " " +
                   std::to_string(i));
          return false;
        }
        pos_ += cs;
        const std::uint32_t is = type_size(p.type);
        if (n > remaining() / is) {
          truncated(el, i, std::to_string(n) + " x " + bytes(is));
          return false;
        }
        pos_ += static_cast<std::size_t>(n * is);
      }
      if (is_vertex && !sink.add(v[0], v[1], v[2])) return out_of_range(i, start);
    }
    return true;
  }

  const Input& in_;
  const PlyHeader& h_;
  ReadResult* r_;
  bool big_;
  std::size_t pos_;
};

bool is_integer_type(PlyType t) { return !is_real(t); }

void read_ascii(const Input& in, const PlyHeader& h, ReadResult* r) {
  LineReader lines(in.data, in.size, h.data_offset, h.end_line + 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  PointSink sink(r, in.metres_per_unit);
  for (std::size_t e = 0; e < h.elements.size(); ++e) {
    const PlyElement& el = h.elements[e];
    const bool is_vertex = static_cast<int>(e) == h.vertex;
    if (is_vertex) {
      // A vertex line holds at least two bytes per property.
      const std::uint64_t room = (in.size - h.data_offset) / (2 * (el.props.size() + 1)) + 1;
      sink.reserve(el.count < room ? el.count : room);
    }
    for (std::uint64_t i = 0; i < el.count; ++i) {
      bool got = false;
      while (lines.next(&line)) {
        if (!trim(line).empty()) {
          got = true;
          break;
        }
      }
      if (!got) {
        fail(r, in, Status::kDataLoss, at_line(lines.line_number() + 1),
             "file ends after " + std::to_string(i) + " of " + std::to_string(el.count) + " " +
                 std::string(excerpt(el.name)) + " elements");
        return;
      }
      const auto where = [&lines] { return at_line(lines.line_number()); };
      split_blanks(line, &tok);
      std::size_t t = 0;
      std::string_view coord[3];
      for (std::size_t k = 0; k < el.props.size(); ++k) {
        const PlyProperty& p = el.props[k];
        std::uint64_t n = 1;
        if (p.is_list) {
          if (t >= tok.size() || !parse_u64(tok[t], &n)) {
            fail(r, in, t >= tok.size() ? Status::kDataLoss : Status::kInvalidArgument, where(),
                 t >= tok.size() ? "too few values for element " + std::string(excerpt(el.name))
                                 : "bad list count '" + std::string(excerpt(tok[t])) + "'");
            return;
          }
          ++t;
        }
        if (n > tok.size() - t) {
          fail(r, in, Status::kDataLoss, where(),
               "too few values for element " + std::string(excerpt(el.name)));
          return;
        }
        for (std::uint64_t j = 0; j < n; ++j, ++t) {
          bool coordinate = false;
          for (int a = 0; a < 3; ++a) {
            if (is_vertex && h.xyz[a] == static_cast<int>(k)) {
              coord[a] = tok[t];
              coordinate = true;
            }
          }
          std::int64_t iv = 0;
          const bool good =
              coordinate || (is_integer_type(p.type) ? parse_i64(tok[t], &iv) : is_number(tok[t]));
          if (!good) {
            fail(r, in, Status::kInvalidArgument, where(),
                 "bad number '" + std::string(excerpt(tok[t])) + "'");
            return;
          }
        }
      }
      if (t != tok.size()) {
        fail(r, in, Status::kInvalidArgument, where(),
             std::to_string(tok.size() - t) + " values more than element " +
                 std::string(excerpt(el.name)) + " has");
        return;
      }
      if (is_vertex) {
        int bad = 0;
        const NumberError err = sink.add_text(coord[0], coord[1], coord[2], &bad);
        if (err != NumberError::kNone) {
          fail(r, in, Status::kInvalidArgument, where(),
               bad < 0
                   ? std::string("vertex out of float range in metres")
                   : (err == NumberError::kOutOfRange ? "number out of range '" : "bad number '") +
                         std::string(excerpt(coord[bad])) + "'");
          return;
        }
      }
    }
  }
  while (lines.next(&line)) {
    if (!trim(line).empty()) {
      fail(r, in, Status::kDataLoss, at_line(lines.line_number()),
           "data after the last element the header declares");
      return;
    }
  }
}

}  // namespace

void read_ply(const Input& in, ReadResult* r) {
  PlyHeader h;
  if (!parse_header(in, &h, r) || !check_header(in, &h, r)) return;
  if (h.data == PlyData::kAscii) {
    read_ascii(in, h, r);
  } else {
    BinaryElements(in, h, r).run();
  }
}

}  // namespace levelscan::sim::detail
