#pragma once
/// Lexing shared by the text parts of every reader: lines with their numbers, whitespace or
/// delimiter tokens, and numbers via std::from_chars (no iostreams, no locale).
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string_view>
#include <system_error>
#include <vector>

namespace levelscan::sim::detail {

/// Walks '\n'-terminated lines of a byte range; strips a trailing '\r'. Lines count from 1.
class LineReader {
 public:
  LineReader(const std::uint8_t* data, std::size_t size, std::size_t offset, std::size_t line_no)
      : data_(data), size_(size), offset_(offset), next_line_(line_no) {}

  /// The next line (without its end), false at the end of the data.
  bool next(std::string_view* line) {
    if (offset_ >= size_) return false;
    const std::size_t start = offset_;
    std::size_t end = start;
    while (end < size_ && data_[end] != '\n') ++end;
    offset_ = end < size_ ? end + 1 : end;
    std::size_t len = end - start;
    if (len > 0 && data_[start + len - 1] == '\r') --len;
    *line = std::string_view(reinterpret_cast<const char*>(data_ + start), len);
    line_start_ = start;
    line_no_ = next_line_++;
    return true;
  }
  /// Number of the line last returned.
  std::size_t line_number() const { return line_no_; }
  /// Byte offset of the start of the line last returned.
  std::size_t line_start() const { return line_start_; }
  /// Byte offset just past the line last returned (and its '\n').
  std::size_t offset() const { return offset_; }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t offset_;
  std::size_t next_line_;
  std::size_t line_no_ = 0;
  std::size_t line_start_ = 0;
};

inline bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

inline std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Position of the first byte that cannot be in a text file (NUL or a control other than
/// tab/CR/LF/VT/FF), or npos.
inline std::size_t find_binary_byte(std::string_view s) {
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto c = static_cast<unsigned char>(s[i]);
    if ((c < 0x20 && !is_space(s[i]) && c != '\n') || c == 0x7f) return i;
  }
  return std::string_view::npos;
}

/// Splits on runs of blanks into *out (cleared first).
inline void split_blanks(std::string_view line, std::vector<std::string_view>* out) {
  out->clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    if (i >= line.size()) break;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    out->push_back(line.substr(start, i - start));
  }
}

/// Splits on every `delim`, trimming blanks around each field (empty fields are kept).
inline void split_delimited(std::string_view line, char delim, std::vector<std::string_view>* out) {
  out->clear();
  std::size_t start = 0;
  for (;;) {
    const std::size_t pos = line.find(delim, start);
    if (pos == std::string_view::npos) {
      out->push_back(trim(line.substr(start)));
      return;
    }
    out->push_back(trim(line.substr(start, pos - start)));
    start = pos + 1;
  }
}

/// from_chars rejects a leading '+'; numbers written by people have them.
inline std::string_view strip_plus(std::string_view tok) {
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  return tok;
}

/// Why a token is not a usable number.
enum class NumberError : std::uint8_t { kNone, kNotANumber, kOutOfRange };

namespace internal {
inline bool is_tiny_exponent(std::string_view tok) {
  return tok.find("e-") != std::string_view::npos || tok.find("E-") != std::string_view::npos;
}
template <typename T>
NumberError parse_real(std::string_view tok, T* out) {
  tok = strip_plus(tok);
  if (tok.empty()) return NumberError::kNotANumber;
  const char* first = tok.data();
  const char* last = first + tok.size();
  const auto res = std::from_chars(first, last, *out);
  if (res.ptr != last) return NumberError::kNotANumber;
  if (res.ec == std::errc::result_out_of_range) {
    if (!is_tiny_exponent(tok)) return NumberError::kOutOfRange;
    *out = tok[0] == '-' ? -T(0) : T(0);  // underflow: strtod's answer
    return NumberError::kNone;
  }
  return res.ec == std::errc() ? NumberError::kNone : NumberError::kNotANumber;
}
}  // namespace internal

/// The whole token as a double ("nan", "inf" accepted); magnitudes beyond double are kOutOfRange,
/// tiny ones become 0.
inline NumberError parse_double(std::string_view tok, double* out) {
  return internal::parse_real(tok, out);
}

/// The whole token as a float, correctly rounded from the decimal text (not via double).
inline NumberError parse_float(std::string_view tok, float* out) {
  return internal::parse_real(tok, out);
}

/// True when the token is any number at all (even one too large for a double).
inline bool is_number(std::string_view tok) {
  double d = 0.0;
  return parse_double(tok, &d) != NumberError::kNotANumber;
}

/// A whole token as an unsigned decimal integer that fits uint64.
inline bool parse_u64(std::string_view tok, std::uint64_t* out) {
  tok = strip_plus(tok);
  if (tok.empty()) return false;
  const char* last = tok.data() + tok.size();
  const auto res = std::from_chars(tok.data(), last, *out);
  return res.ec == std::errc() && res.ptr == last;
}

/// A whole token as a signed decimal integer that fits int64.
inline bool parse_i64(std::string_view tok, std::int64_t* out) {
  tok = strip_plus(tok);
  if (tok.empty()) return false;
  const char* last = tok.data() + tok.size();
  const auto res = std::from_chars(tok.data(), last, *out);
  return res.ec == std::errc() && res.ptr == last;
}

/// The token, shortened for an error message.
inline std::string_view excerpt(std::string_view tok) {
  return tok.size() > 32 ? tok.substr(0, 32) : tok;
}

}  // namespace levelscan::sim::detail
