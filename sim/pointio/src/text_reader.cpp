// Plain XYZ / CSV text: one point per line, separated by blanks, ',' or ';' (with ';' a decimal
// comma is accepted: "1,5;2;3"). '#' starts a comment. An optional first line of column names
// picks x, y, z by name; otherwise the first three columns. Extra columns are ignored.
#include <algorithm>
#include <string>
#include <vector>

#include "reader_core.hpp"

namespace levelscan::sim::detail {
namespace {

// One pass over a line: where a binary byte or a comment is, and which delimiter it uses.
struct LineShape {
  std::size_t binary = std::string_view::npos;
  std::string_view content;  // before any '#', trimmed
  char delim = ' ';          // ';' if any, else ',' if any, else blanks
};

LineShape shape_of(std::string_view line) {
  LineShape s;
  bool semicolon = false;
  bool comma = false;
  std::size_t end = line.size();
  for (std::size_t i = 0; i < line.size(); ++i) {
    const auto c = static_cast<unsigned char>(line[i]);
    if (c == '#') {
      end = i;
      break;
    }
    if (c == ';') semicolon = true;
    if (c == ',') comma = true;
    if ((c < 0x20 && !is_space(line[i])) || c == 0x7f) {
      s.binary = i;
      return s;
    }
  }
  // Past a '#' only binary bytes matter.
  const std::size_t bin = find_binary_byte(line.substr(end));
  if (bin != std::string_view::npos) s.binary = end + bin;
  s.content = trim(line.substr(0, end));
  s.delim = semicolon ? ';' : comma ? ',' : ' ';
  return s;
}

void split_fields(std::string_view line, char delim, std::vector<std::string_view>* out) {
  if (delim == ' ') {
    split_blanks(line, out);
  } else {
    split_delimited(line, delim, out);
  }
}

// "x", "X", "//X", "\"x\"", "x_m", "x[mm]", "x (m)" name the x column; so for y and z.
int axis_of_name(std::string_view name) {
  while (!name.empty() && (name.front() == '/' || name.front() == '"' || name.front() == '\'')) {
    name.remove_prefix(1);
  }
  while (!name.empty() && (name.back() == '"' || name.back() == '\'')) name.remove_suffix(1);
  if (name.empty()) return -1;
  char c = name[0];
  if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  if (c != 'x' && c != 'y' && c != 'z') return -1;
  if (name.size() > 1) {
    const char n = name[1];
    const bool alnum = (n >= 'a' && n <= 'z') || (n >= 'A' && n <= 'Z') || (n >= '0' && n <= '9');
    if (alnum) return -1;
  }
  return c - 'x';
}

// With ';' between fields a ',' inside one is a decimal comma.
std::string_view decimal_point(std::string_view tok, char delim, std::string* scratch) {
  if (delim != ';' || tok.find(',') == std::string_view::npos) return tok;
  scratch->assign(tok.data(), tok.size());
  std::replace(scratch->begin(), scratch->end(), ',', '.');
  return *scratch;
}

}  // namespace

void read_text(const Input& in, ReadResult* r) {
  // A UTF-8 byte order mark (spreadsheet exports) is not part of the first value.
  const bool bom = in.size >= 3 && in.data[0] == 0xEF && in.data[1] == 0xBB && in.data[2] == 0xBF;
  LineReader lines(in.data, in.size, bom ? 3 : 0, 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::size_t col[3] = {0, 1, 2};
  std::size_t need = 3;
  bool seen_data = false;
  std::string scratch[3];
  PointSink sink(r, in.metres_per_unit);
  sink.reserve(in.size / 24 + 1);  // a guess; "0 0 0\n" lines would grow it 4 times
  while (lines.next(&line)) {
    const LineShape shape = shape_of(line);
    if (shape.binary != std::string_view::npos) {
      fail(r, in, Status::kInvalidArgument, at_byte(lines.line_start() + shape.binary),
           "binary byte in a text point file");
      return;
    }
    if (shape.content.empty()) continue;
    const char delim = shape.delim;
    split_fields(shape.content, delim, &tok);
    const bool first = !seen_data;
    seen_data = true;
    const auto where = [&lines] { return at_line(lines.line_number()); };
    if (first && !is_number(decimal_point(tok[0], delim, &scratch[0]))) {
      // A header of column names.
      int found[3] = {-1, -1, -1};
      for (std::size_t i = 0; i < tok.size(); ++i) {
        const int a = axis_of_name(tok[i]);
        if (a >= 0 && found[a] < 0) found[a] = static_cast<int>(i);
      }
      const int named = static_cast<int>(found[0] >= 0) + static_cast<int>(found[1] >= 0) +
                        static_cast<int>(found[2] >= 0);
      if (named != 0 && named != 3) {
        fail(r, in, Status::kInvalidArgument, where(), "header names some but not all of x, y, z");
        return;
      }
      if (named == 3) {
        need = 0;
        for (int a = 0; a < 3; ++a) {
          col[a] = static_cast<std::size_t>(found[a]);
          if (col[a] + 1 > need) need = col[a] + 1;
        }
      } else {
        // Names without x, y, z ("east north up"): the first three columns. A line that mixes
        // words and numbers is a bad data line, not a header.
        const auto numeric =
            std::find_if(tok.begin(), tok.end(), [](std::string_view v) { return is_number(v); });
        if (tok.size() < 3 || numeric != tok.end()) {
          fail(r, in, Status::kInvalidArgument, where(),
               "bad number '" + std::string(excerpt(tok[0])) + "'");
          return;
        }
      }
      continue;
    }
    if (tok.size() < need) {
      fail(r, in, Status::kInvalidArgument, where(),
           std::to_string(tok.size()) + " columns, need " + std::to_string(need));
      return;
    }
    const std::string_view cx = decimal_point(tok[col[0]], delim, &scratch[0]);
    const std::string_view cy = decimal_point(tok[col[1]], delim, &scratch[1]);
    const std::string_view cz = decimal_point(tok[col[2]], delim, &scratch[2]);
    int bad = 0;
    const NumberError e = sink.add_text(cx, cy, cz, &bad);
    if (e != NumberError::kNone) {
      const std::string_view c[3] = {cx, cy, cz};
      fail(r, in, Status::kInvalidArgument, where(),
           bad < 0 ? std::string("point out of float range in metres")
                   : (e == NumberError::kOutOfRange ? "number out of range '" : "bad number '") +
                         std::string(excerpt(c[bad])) + "'");
      return;
    }
  }
  if (sink.records() == 0) {
    fail(r, in, Status::kInvalidArgument, at_line(lines.line_number()),
         "no point lines in the file");
  }
}

}  // namespace levelscan::sim::detail
