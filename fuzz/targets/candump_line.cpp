// Bytes as candump -l text: the whole input as one line through parse_line (a record that parses
// must format and parse back to the same record), then as a file through LogReader (every line is
// a record, a counted bad line or a counted skipped line).
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <string_view>

#include "../fuzz_check.hpp"
#include "levelscan/sim/candump.hpp"

namespace {

using levelscan::Status;
using levelscan::sim::LogRecord;

bool same_frame(const levelscan::bus::CanFrame& a, const levelscan::bus::CanFrame& b) {
  if (a.id != b.id || a.len != b.len || a.extended != b.extended || a.fd != b.fd ||
      a.brs != b.brs || a.esi != b.esi || a.remote != b.remote || a.error != b.error) {
    return false;
  }
  if (a.remote) return true;  // a remote frame's len is its DLC, no payload
  for (std::uint8_t i = 0; i < a.len; ++i) {
    if (a.data[i] != b.data[i]) return false;
  }
  return true;
}

void check_line(std::string_view line) {
  const levelscan::sim::ParsedLine p = levelscan::sim::parse_line(line);
  FUZZ_CHECK(p.status == Status::kOk || p.status == Status::kDataLoss, "documented status");
  if (p.status != Status::kOk) {
    FUZZ_CHECK(p.error != nullptr && p.error[0] != '\0', "a bad line says why");
    return;
  }
  if (p.skipped) return;
  char buf[levelscan::sim::kMaxLineLen];
  std::size_t len = 0;
  const Status f = levelscan::sim::format_line(p.record, buf, sizeof(buf), len);
  FUZZ_CHECK(f == Status::kOk, "every parsed record formats");
  FUZZ_CHECK(len < sizeof(buf) && buf[len] == '\0', "formatted line is terminated");
  const levelscan::sim::ParsedLine q = levelscan::sim::parse_line(std::string_view(buf, len));
  FUZZ_CHECK(q.status == Status::kOk && !q.skipped, "formatted line parses");
  FUZZ_CHECK(q.record.t_us == p.record.t_us, "timestamp round trip");
  FUZZ_CHECK(q.record.interface_name() == p.record.interface_name(), "interface round trip");
  FUZZ_CHECK(q.record.direction == p.record.direction, "direction round trip");
  FUZZ_CHECK(same_frame(q.record.frame, p.record.frame), "frame round trip");
}

void check_reader(const std::uint8_t* data, std::size_t size) {
  // The reader takes a path: an anonymous memory file under /proc/self/fd stands in for one.
  static const int fd = memfd_create("candump_fuzz", 0);
  if (fd < 0) return;
  if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != static_cast<ssize_t>(size)) return;
  char path[64];
  std::snprintf(path, sizeof(path), "/proc/self/fd/%d", fd);
  levelscan::sim::LogReader reader;
  FUZZ_CHECK(reader.open(path) == Status::kOk, "memfd opens");
  LogRecord rec;
  for (;;) {
    const Status s = reader.next(rec);
    if (s == Status::kOutOfRange) break;
    FUZZ_CHECK(s == Status::kOk || s == Status::kDataLoss, "documented status");
    if (s == Status::kDataLoss) FUZZ_CHECK(reader.error()[0] != '\0', "a bad line says why");
  }
  FUZZ_CHECK(reader.records() + reader.bad_lines() + reader.skipped_lines() ==
                 reader.line_number(),
             "every line is a record, a bad line or a skipped line");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  check_line(text);
  // Each line on its own too: that is how logs are read.
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    if (end == std::string_view::npos) end = text.size();
    check_line(text.substr(begin, end - begin));
    begin = end + 1;
  }
  check_reader(data, size);
  return 0;
}
