#include "levelscan/sim/candump.hpp"

#include <cstring>

namespace levelscan::sim {
namespace {

bool is_space(char c) { return c == ' ' || c == '\t'; }

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

constexpr char kHex[] = "0123456789ABCDEF";

/// A cursor over one line.
struct Cursor {
  std::string_view s;
  std::size_t i = 0;
  bool done() const { return i >= s.size(); }
  char peek() const { return done() ? '\0' : s[i]; }
  std::size_t skip_spaces() {
    const std::size_t start = i;
    while (!done() && is_space(s[i])) ++i;
    return i - start;
  }
  std::string_view token() {
    const std::size_t start = i;
    while (!done() && !is_space(s[i])) ++i;
    return s.substr(start, i - start);
  }
};

ParsedLine fail(const char* what) {
  ParsedLine p;
  p.status = Status::kDataLoss;
  p.error = what;
  return p;
}

/// Parses "(SECONDS.UUUUUU)".
const char* parse_timestamp(std::string_view t, std::uint64_t& t_us) {
  if (t.size() < 3 || t.front() != '(' || t.back() != ')') return "timestamp must be (SECONDS.USEC)";
  t = t.substr(1, t.size() - 2);
  const std::size_t dot = t.find('.');
  if (dot == std::string_view::npos) return "timestamp has no '.'";
  const std::string_view secs = t.substr(0, dot);
  const std::string_view frac = t.substr(dot + 1);
  if (secs.empty() || secs.size() > 12) return "timestamp seconds must be 1 to 12 digits";
  if (frac.size() != 6) return "timestamp needs exactly 6 fractional digits";
  std::uint64_t s = 0, us = 0;
  for (char c : secs) {
    if (c < '0' || c > '9') return "timestamp seconds are not decimal digits";
    s = s * 10u + static_cast<std::uint64_t>(c - '0');
  }
  for (char c : frac) {
    if (c < '0' || c > '9') return "timestamp fraction is not decimal digits";
    us = us * 10u + static_cast<std::uint64_t>(c - '0');
  }
  t_us = s * 1'000'000u + us;
  return nullptr;
}

/// Parses hex byte pairs (with optional '.' separators) into data; stops at '_' or the end.
const char* parse_data(std::string_view d, std::size_t& pos, bus::CanFrame& f, std::uint8_t max_len,
                       const char* too_long) {
  std::size_t n = 0;
  while (pos < d.size() && d[pos] != '_') {
    if (d[pos] == '.') {
      ++pos;
      continue;
    }
    const int hi = hex_value(d[pos]);
    if (hi < 0) return "bad hex digit in data";
    if (pos + 1 >= d.size()) return "odd number of hex digits in data";
    const int lo = hex_value(d[pos + 1]);
    if (lo < 0) return "bad hex digit in data";
    if (n >= max_len) return too_long;
    f.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    pos += 2;
  }
  f.len = static_cast<std::uint8_t>(n);
  return nullptr;
}

/// Parses "ID#PAYLOAD" (the can-utils "ascii frame").
const char* parse_frame(std::string_view a, bus::CanFrame& f) {
  const std::size_t hash = a.find('#');
  if (hash == std::string_view::npos) return "frame has no '#'";
  const std::string_view id_text = a.substr(0, hash);
  if (id_text.size() != 3 && id_text.size() != 8) return "id must be 3 or 8 hex digits";
  std::uint32_t id = 0;
  for (char c : id_text) {
    const int v = hex_value(c);
    if (v < 0) return "bad hex digit in id";
    id = id * 16u + static_cast<std::uint32_t>(v);
  }
  f = bus::CanFrame{};
  if (id_text.size() == 3) {
    if (id > bus::kStdIdMask) return "standard id above 7FF";
    f.id = id;
  } else if (id & kCanErrFlag) {
    if (id & ~(kCanErrFlag | bus::kExtIdMask)) return "error frame id has flags beyond CAN_ERR_FLAG";
    f.error = true;
    f.id = id & bus::kExtIdMask;
  } else {
    if (id > bus::kExtIdMask) return "id above 29 bits";
    f.id = id;
    f.extended = true;
  }
  std::string_view p = a.substr(hash + 1);
  std::size_t pos = 0;
  if (!p.empty() && (p[0] == 'R' || p[0] == 'r')) {
    if (f.error) return "error frame cannot be remote";
    f.remote = true;
    if (p.size() == 2) {
      const int dlc = hex_value(p[1]);
      if (dlc < 0 || dlc > 8) return "remote DLC must be 0 to 8";
      f.len = static_cast<std::uint8_t>(dlc);
    } else if (p.size() > 2) {
      return "trailing characters after remote frame";
    }
    return nullptr;
  }
  if (!p.empty() && p[0] == '#') {
    if (f.error) return "error frame cannot be FD";
    if (p.size() < 2) return "FD frame has no flags nibble";
    const int flags = hex_value(p[1]);
    if (flags < 0 || flags > 0x3) return "FD flags nibble must be 0 to 3 (BRS=1, ESI=2)";
    f.fd = true;
    f.brs = (flags & 1) != 0;
    f.esi = (flags & 2) != 0;
    pos = 2;
    if (const char* e = parse_data(p, pos, f, bus::kFdMaxLen, "FD frame longer than 64 bytes")) {
      return e;
    }
    if (pos != p.size()) return "'_' DLC is not allowed on FD frames";
    if (!bus::is_valid_fd_len(f.len)) return "FD payload length is not a valid FD length";
    return nullptr;
  }
  if (const char* e = parse_data(p, pos, f, bus::kClassicMaxLen, "classic frame longer than 8 bytes")) {
    return e;
  }
  if (pos < p.size()) {  // '_' raw DLC 9..F for an 8-byte frame (len8_dlc), ignored
    if (f.len != 8 || p.size() != pos + 2 || hex_value(p[pos + 1]) < 9) {
      return "'_' must follow 8 data bytes and give a DLC 9 to F";
    }
  }
  return nullptr;
}

}  // namespace

Status LogRecord::set_interface(std::string_view name) {
  if (name.empty() || name.size() > kMaxInterfaceLen) return Status::kInvalidArgument;
  for (char c : name) {
    if (is_space(c) || c == '\n' || c == '\r' || c == '\0') return Status::kInvalidArgument;
  }
  interface.fill('\0');
  std::memcpy(interface.data(), name.data(), name.size());
  return Status::kOk;
}

ParsedLine parse_line(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  Cursor c{line};
  c.skip_spaces();
  if (c.done() || c.peek() == '#') {
    ParsedLine p;
    p.skipped = true;
    return p;
  }
  ParsedLine p;
  if (const char* e = parse_timestamp(c.token(), p.record.t_us)) return fail(e);
  if (c.skip_spaces() == 0 || c.done()) return fail("missing interface name");
  const std::string_view iface = c.token();
  if (p.record.set_interface(iface) != Status::kOk) return fail("interface name longer than 15");
  if (c.skip_spaces() == 0 || c.done()) return fail("missing frame");
  if (const char* e = parse_frame(c.token(), p.record.frame)) return fail(e);
  c.skip_spaces();
  if (!c.done()) {
    const std::string_view dir = c.token();
    if (dir == "R") {
      p.record.direction = Direction::kRx;
    } else if (dir == "T") {
      p.record.direction = Direction::kTx;
    } else {
      return fail("unexpected text after the frame (only a direction flag R or T may follow)");
    }
    c.skip_spaces();
    if (!c.done()) return fail("unexpected text after the direction flag");
  }
  return p;
}

Status format_line(const LogRecord& r, char* out, std::size_t cap, std::size_t& len) {
  len = 0;
  if (cap > 0) out[0] = '\0';
  const bus::CanFrame& f = r.frame;
  const std::string_view iface = r.interface_name();
  const bool bad_len = f.fd ? (f.len > bus::kFdMaxLen || !bus::is_valid_fd_len(f.len))
                            : f.len > bus::kClassicMaxLen;
  if (iface.empty() || bad_len || (f.error && (f.fd || f.remote)) || (f.fd && f.remote) ||
      (f.extended || f.error ? f.id > bus::kExtIdMask : f.id > bus::kStdIdMask)) {
    return Status::kInvalidArgument;
  }
  char buf[kMaxLineLen];
  std::size_t n = 0;
  auto put = [&](char ch) {
    if (n < sizeof(buf)) buf[n++] = ch;
  };
  auto put_hex = [&](std::uint32_t v, int digits) {
    for (int d = digits - 1; d >= 0; --d) put(kHex[(v >> (4 * d)) & 0xFu]);
  };
  char ts[40];
  const int tn = std::snprintf(ts, sizeof(ts), "(%010llu.%06llu) ",
                               static_cast<unsigned long long>(r.t_us / 1'000'000u),
                               static_cast<unsigned long long>(r.t_us % 1'000'000u));
  for (int i = 0; i < tn; ++i) put(ts[i]);
  for (char ch : iface) put(ch);
  put(' ');
  if (f.error) {
    put_hex(kCanErrFlag | f.id, 8);
  } else {
    put_hex(f.id, f.extended ? 8 : 3);
  }
  put('#');
  if (f.remote) {
    put('R');
    if (f.len > 0) put(kHex[f.len]);
  } else {
    if (f.fd) {
      put('#');
      put(kHex[(f.brs ? 1 : 0) | (f.esi ? 2 : 0)]);
    }
    for (std::uint8_t i = 0; i < f.len; ++i) put_hex(f.data[i], 2);
  }
  if (r.direction != Direction::kNone) {
    put(' ');
    put(r.direction == Direction::kRx ? 'R' : 'T');
  }
  if (n + 1 > cap) return Status::kResourceExhausted;
  std::memcpy(out, buf, n);
  out[n] = '\0';
  len = n;
  return Status::kOk;
}

std::string format_line(const LogRecord& record) {
  char buf[kMaxLineLen];
  std::size_t len = 0;
  if (format_line(record, buf, sizeof(buf), len) != Status::kOk) return std::string();
  return std::string(buf, len);
}

LogReader::~LogReader() {
  if (file_ != nullptr) std::fclose(file_);
}

Status LogReader::open(const char* path) {
  if (file_ != nullptr) std::fclose(file_);
  file_ = std::fopen(path, "r");
  std::snprintf(path_.data(), path_.size(), "%s", path);
  line_ = bad_lines_ = skipped_lines_ = records_ = 0;
  error_[0] = '\0';
  return file_ != nullptr ? Status::kOk : Status::kNotFound;
}

Status LogReader::next(LogRecord& out) {
  if (file_ == nullptr) return Status::kUnavailable;
  while (std::fgets(line_buf_.data(), static_cast<int>(line_buf_.size()), file_) != nullptr) {
    ++line_;
    std::size_t n = std::strlen(line_buf_.data());
    const bool complete = n > 0 && line_buf_[n - 1] == '\n';
    if (!complete && !std::feof(file_)) {
      // Longer than the buffer: swallow the rest of the line and report it.
      int ch = 0;
      while ((ch = std::fgetc(file_)) != EOF && ch != '\n') {
      }
      ++bad_lines_;
      std::snprintf(error_.data(), error_.size(), "%s: line %zu: line longer than %zu characters",
                    path_.data(), line_, kMaxLineLen);
      return Status::kDataLoss;
    }
    if (std::memchr(line_buf_.data(), '\0', n) != nullptr) n = std::strlen(line_buf_.data());
    const ParsedLine p = parse_line(std::string_view(line_buf_.data(), n));
    if (p.status != Status::kOk) {
      ++bad_lines_;
      std::snprintf(error_.data(), error_.size(), "%s: line %zu: %s", path_.data(), line_,
                    p.error);
      return Status::kDataLoss;
    }
    if (p.skipped) {
      ++skipped_lines_;
      continue;
    }
    out = p.record;
    ++records_;
    return Status::kOk;
  }
  return Status::kOutOfRange;
}

LogFile read_log_file(const std::string& path) {
  LogFile log;
  LogReader reader;
  if (reader.open(path.c_str()) != Status::kOk) {
    log.status = Status::kNotFound;
    log.errors.push_back(path + ": cannot open");
    return log;
  }
  LogRecord rec;
  for (;;) {
    const Status s = reader.next(rec);
    if (s == Status::kOk) {
      log.records.push_back(rec);
    } else if (s == Status::kDataLoss) {
      log.errors.emplace_back(reader.error());
    } else {
      break;
    }
  }
  log.bad_lines = reader.bad_lines();
  log.skipped_lines = reader.skipped_lines();
  if (log.bad_lines > 0) log.status = Status::kDataLoss;
  return log;
}

LogWriter::~LogWriter() { static_cast<void>(close()); }

Status LogWriter::open(const char* path) {
  static_cast<void>(close());
  file_ = std::fopen(path, "w");
  failed_ = false;
  lines_ = 0;
  return file_ != nullptr ? Status::kOk : Status::kUnavailable;
}

Status LogWriter::write(const LogRecord& record) {
  if (file_ == nullptr) return Status::kUnavailable;
  char buf[kMaxLineLen];
  std::size_t len = 0;
  LEVELSCAN_TRY(format_line(record, buf, sizeof(buf), len));
  buf[len] = '\n';
  if (std::fwrite(buf, 1, len + 1, file_) != len + 1) {
    failed_ = true;
    return Status::kUnavailable;
  }
  ++lines_;
  return Status::kOk;
}

Status LogWriter::close() {
  if (file_ == nullptr) return failed_ ? Status::kUnavailable : Status::kOk;
  if (std::fclose(file_) != 0) failed_ = true;
  file_ = nullptr;
  return failed_ ? Status::kUnavailable : Status::kOk;
}

}  // namespace levelscan::sim
