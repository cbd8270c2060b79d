// Plain XYZ / CSV text: one point per line, separated by blanks, ',' or ';' (with ';' a decimal
// comma is accepted: "1,5;2;3"). '#' starts a comment. An optional first line of column names
// picks x, y, z by name; otherwise the first three columns. Extra columns are ignored.
#include <string>
#include <vector>

#include "reader_core.hpp"

namespace levelscan::sim::detail {
namespace {

char delimiter_of(std::string_view line) {
  if (line.find(';') != std::string_view::npos) return ';';
  if (line.find(',') != std::string_view::npos) return ',';
  return ' ';
}

void split_fields(std::string_view line, std::vector<std::string_view>* out) {
  const char d = delimiter_of(line);
  if (d == ' ') {
    split_blanks(line, out);
  } else {
    split_delimited(line, d, out);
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

std::string_view strip_comment(std::string_view line) {
  const std::size_t hash = line.find('#');
  return trim(hash == std::string_view::npos ? line : line.substr(0, hash));
}

// With ';' between fields a ',' inside one is a decimal comma.
std::string_view decimal_point(std::string_view tok, char delim, std::string* scratch) {
  if (delim != ';' || tok.find(',') == std::string_view::npos) return tok;
  scratch->assign(tok.data(), tok.size());
  for (char& c : *scratch) {
    if (c == ',') c = '.';
  }
  return *scratch;
}

}  // namespace

void read_text(const Input& in, ReadResult* r) {
  LineReader lines(in.data, in.size, 0, 1);
  std::string_view line;
  std::vector<std::string_view> tok;
  std::size_t col[3] = {0, 1, 2};
  std::size_t need = 3;
  bool seen_data = false;
  std::string scratch[3];
  PointSink sink(r, in.metres_per_unit);
  sink.reserve(in.size / 6 + 1);  // "0 0 0\n" is the shortest point line
  while (lines.next(&line)) {
    const std::string where = at_line(lines.line_number());
    const std::size_t bin = find_binary_byte(line);
    if (bin != std::string_view::npos) {
      fail(r, in, Status::kInvalidArgument, at_byte(lines.line_start() + bin),
           "binary byte in a text point file");
      return;
    }
    const std::string_view t = strip_comment(line);
    if (t.empty()) continue;
    split_fields(t, &tok);
    const bool first = !seen_data;
    seen_data = true;
    const char delim = delimiter_of(t);
    if (first && !is_number(decimal_point(tok[0], delim, &scratch[0]))) {
      // A header of column names.
      int found[3] = {-1, -1, -1};
      for (std::size_t i = 0; i < tok.size(); ++i) {
        const int a = axis_of_name(tok[i]);
        if (a >= 0 && found[a] < 0) found[a] = static_cast<int>(i);
      }
      const int named = (found[0] >= 0) + (found[1] >= 0) + (found[2] >= 0);
      if (named != 0 && named != 3) {
        fail(r, in, Status::kInvalidArgument, where, "header names some but not all of x, y, z");
        return;
      }
      if (named == 3) {
        need = 0;
        for (int a = 0; a < 3; ++a) {
          col[a] = static_cast<std::size_t>(found[a]);
          if (col[a] + 1 > need) need = col[a] + 1;
        }
      } else if (tok.size() < 3) {
        fail(r, in, Status::kInvalidArgument, where,
             "bad number '" + std::string(excerpt(tok[0])) + "'");
        return;
      }
      continue;
    }
    if (tok.size() < need) {
      fail(r, in, Status::kInvalidArgument, where,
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
      fail(r, in, Status::kInvalidArgument, where,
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
